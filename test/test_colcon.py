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

"""colcon builds the package as a Jazzy machine would, and the installed planner runs."""

import os
import pathlib
import shutil
import subprocess
import sys

import pytest

from ros_harness import RosFixture
from test_node_subprocess import answers_a_pass_end, start_planner, stop

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.fixture(scope='module')
def installed(tmp_path_factory):
    beside = pathlib.Path(sys.executable).parent / 'colcon'
    colcon = str(beside) if beside.exists() else shutil.which('colcon')
    assert colcon, 'colcon-core is a test dependency (requirements-dev.txt)'
    ws = tmp_path_factory.mktemp('ws')
    res = subprocess.run(
        [colcon, '--log-base', str(ws / 'log'), 'build', '--paths', str(ROOT),
         '--build-base', str(ws / 'build'), '--install-base', str(ws / 'install')],
        cwd=ws, capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    return ws / 'install'


def test_colcon_installs_the_planner_script_and_the_ament_index_marker(installed):
    pkg = installed / 'headland_turns'
    assert (pkg / 'lib' / 'headland_turns' / 'planner').is_file()
    assert os.access(pkg / 'lib' / 'headland_turns' / 'planner', os.X_OK)
    assert (pkg / 'share' / 'ament_index' / 'resource_index' / 'packages'
            / 'headland_turns').is_file()
    assert (pkg / 'share' / 'headland_turns' / 'package.xml').is_file()
    assert (pkg / 'share' / 'headland_turns' / 'config' / 'planner.yaml').is_file()
    assert (pkg / 'share' / 'headland_turns' / 'config' / 'fields'
            / 'lublin_oblique.geojson').is_file()
    assert (pkg / 'share' / 'headland_turns' / 'launch' / 'planner.launch.py').is_file()


def test_installed_planner_answers_a_pass_end_with_a_path(installed):
    pkg = installed / 'headland_turns'
    env = os.environ.copy()
    # What `source install/setup.bash` adds for this package.
    site = next((pkg / 'lib').glob('python3*/site-packages'))
    env['PYTHONPATH'] = os.pathsep.join([str(site)] + [
        p for p in env.get('PYTHONPATH', '').split(os.pathsep)
        if p and pathlib.Path(p).resolve() != ROOT])
    env['AMENT_PREFIX_PATH'] = os.pathsep.join([str(pkg), env.get('AMENT_PREFIX_PATH', '')])
    proc = start_planner([str(pkg / 'lib' / 'headland_turns' / 'planner')], '/colcon', env)
    ros = RosFixture()
    try:
        path = answers_a_pass_end(ros, '/colcon')
        assert path.header.frame_id == 'map'
    finally:
        ros.close()
        rc, out = stop(proc)
    assert rc == 0, out
    # With that environment the package is the installed copy, not the source tree.
    origin = subprocess.run(
        [sys.executable, '-c', 'import headland_turns; print(headland_turns.__file__)'],
        env=env, cwd=installed, capture_output=True, text=True, timeout=60).stdout
    assert origin.startswith(str(site))
