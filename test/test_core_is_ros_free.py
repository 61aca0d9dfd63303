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

"""The core imports no ROS module: numpy, scipy, shapely and (lazily, geodesy) pyproj only."""

import ast
import pathlib
import subprocess
import sys

CORE = pathlib.Path(__file__).resolve().parents[1] / 'headland_turns' / 'core'
ALLOWED_THIRD_PARTY = {'numpy', 'scipy', 'shapely', 'pyproj'}


def _imported_top_level_names(path):
    tree = ast.parse(path.read_text(encoding='utf-8'))
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (alias.name.split('.')[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            yield node.module.split('.')[0]


def test_core_sources_import_only_stdlib_numpy_scipy_and_itself():
    stdlib = set(sys.stdlib_module_names)
    files = sorted(CORE.glob('*.py'))
    assert len(files) >= 8
    for path in files:
        for name in _imported_top_level_names(path):
            assert name in stdlib | ALLOWED_THIRD_PARTY | {'headland_turns'}, (
                f'{path.name} imports {name!r}: the core may use numpy and scipy only')
            assert name != 'rclpy' and not name.endswith('_msgs')


def test_importing_the_core_loads_no_ros_module():
    code = ('import sys, headland_turns.core as c; import headland_turns.core.analysis; '
            'bad = [m for m in sys.modules if m.startswith(("rclpy", "rosidl")) '
            'or m.split(".")[0].endswith("_msgs")]; print(bad); sys.exit(1 if bad else 0)')
    res = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         cwd=str(CORE.parents[1]), timeout=60)
    assert res.returncode == 0, res.stdout + res.stderr


def test_the_check_would_catch_a_ros_import(tmp_path):
    bad = tmp_path / 'bad.py'
    bad.write_text('from nav_msgs.msg import Path\nimport rclpy.node\n', encoding='utf-8')
    assert list(_imported_top_level_names(bad)) == ['nav_msgs', 'rclpy']
