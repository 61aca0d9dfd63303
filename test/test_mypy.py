# Copyright 2026 headland_turns developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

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
