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
The launch file is written to the Jazzy launch_ros API.

launch and launch_ros are not on PyPI, so it cannot run here; this checks its
shape statically: it compiles, defines generate_launch_description, and
starts this package's installed ``planner`` with the parameter file.
"""

import ast
import pathlib

LAUNCH = pathlib.Path(__file__).resolve().parents[1] / 'launch' / 'planner.launch.py'


def _calls(tree, name):
    return [n for n in ast.walk(tree) if isinstance(n, ast.Call)
            and getattr(n.func, 'id', getattr(n.func, 'attr', None)) == name]


def test_launch_file_starts_the_installed_planner_with_the_parameter_file():
    source = LAUNCH.read_text(encoding='utf-8')
    tree = ast.parse(source)
    compile(source, str(LAUNCH), 'exec')
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    imports = {(n.module, a.name) for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)
               for a in n.names}
    assert ('launch_ros.actions', 'Node') in imports
    assert ('launch', 'LaunchDescription') in imports
    (node,) = _calls(tree, 'Node')
    kwargs = {k.arg: k.value for k in node.keywords}
    assert ast.literal_eval(kwargs['package']) == 'headland_turns'
    assert ast.literal_eval(kwargs['executable']) == 'planner'
    args = {ast.literal_eval(c.args[0]) for c in _calls(tree, 'DeclareLaunchArgument')}
    assert args == {'namespace', 'params_file', 'use_sim_time'}
    assert "'config', 'planner.yaml'" in source
