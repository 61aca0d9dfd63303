"""Static types, as ament_mypy checks them: the whole package, with setup.cfg's settings."""

import pathlib

from mypy import api
import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.linter
def test_mypy():
    out, err, status = api.run(['--config-file', str(ROOT / 'setup.cfg'),
                                str(ROOT / 'headland_turns')])
    assert status == 0, f'mypy found type errors:\n{out}{err}'
    assert 'no issues found' in out  # it read the package: "in N source files"
