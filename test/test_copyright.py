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

"""
Licence headers, the ament_copyright way.

ament_python packages run ament_copyright as a test: every source file
carries a copyright line and the header of the licence that package.xml
names.  No registry here serves ament_copyright, so this test checks the
same rule for the one licence the package uses, Apache-2.0.
"""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: Where the package's own sources live (the venv, builds and logs are not ours).
SOURCES = ('headland_turns', 'test', 'bench', 'launch', 'tools', 'setup.py')
COPYRIGHT = re.compile(r'^# Copyright (\d{4})(-\d{4})? headland_turns developers$')
APACHE_HEADER = """\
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
"""


def sources():
    """Every Python source of the package, generated ones excluded."""
    for name in SOURCES:
        path = ROOT / name
        files = [path] if path.is_file() else sorted(path.rglob('*.py'))
        yield from (f for f in files if '__pycache__' not in f.parts)


def header_problem(text: str) -> str:
    """Say what is wrong with a file's licence header, or return '' when it is right."""
    lines = text.splitlines(keepends=True)
    if lines and lines[0].startswith('#!'):
        lines = lines[1:]  # a script's shebang comes first
    if not lines or not COPYRIGHT.match(lines[0].rstrip('\n')):
        return 'the first line is not "# Copyright YYYY headland_turns developers"'
    if ''.join(lines[1:1 + APACHE_HEADER.count('\n')]) != APACHE_HEADER:
        return 'the Apache-2.0 header does not follow the copyright line'
    return ''


def test_every_source_file_carries_the_copyright_and_the_licence_header():
    files = list(sources())
    assert len(files) > 40  # the walk found the package, not an empty folder
    problems = [f'{f.relative_to(ROOT)}: {p}' for f in files
                if (p := header_problem(f.read_text(encoding='utf-8')))]
    assert not problems, '\n'.join(problems)


@pytest.mark.parametrize('text, problem', [
    ('"""No header."""\n', 'first line'),
    ('# Copyright 2026 somebody else\n' + APACHE_HEADER, 'first line'),
    ('# Copyright 2026 headland_turns developers\n# MIT\n', 'Apache-2.0'),
])
def test_a_missing_or_wrong_header_is_named(text, problem):
    assert problem in header_problem(text)


def test_a_script_may_start_with_its_shebang():
    text = '#!/usr/bin/env python3\n# Copyright 2026 headland_turns developers\n' + APACHE_HEADER
    assert header_problem(text) == ''


def test_the_licence_file_package_xml_and_setup_py_name_the_same_licence():
    assert 'Apache License' in (ROOT / 'LICENSE').read_text(encoding='utf-8')
    assert 'Version 2.0, January 2004' in (ROOT / 'LICENSE').read_text(encoding='utf-8')
    assert '<license>Apache-2.0</license>' in (ROOT / 'package.xml').read_text(encoding='utf-8')
    assert "license='Apache-2.0'" in (ROOT / 'setup.py').read_text(encoding='utf-8')
