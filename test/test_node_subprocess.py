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

"""The planner as users run it: a separate process, configured by the parameter file."""

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from headland_turns.ros.interface import TurnCompleted
from ros_harness import Probe

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
PARAMS = ROOT / 'config' / 'planner.yaml'


def start_planner(cmd, namespace, env=None):
    """Start ``cmd`` with the parameter file in ``namespace``; return the process."""
    args = cmd + ['--ros-args', '--params-file', str(PARAMS), '-r', f'__ns:={namespace}',
                  '-p', 'turn.speed:=8.0']
    return subprocess.Popen(args, env=env or os.environ.copy(), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, preexec_fn=_default_sigint)


def _default_sigint():
    # A shell starts background jobs with SIGINT ignored, and Python keeps an
    # ignored SIGINT ignored: give the planner the Ctrl-C a terminal would.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def stop(proc, signum=signal.SIGINT):
    """Stop the planner with Ctrl-C (or ``signum``); return its exit status and output."""
    proc.send_signal(signum)
    try:
        out, _ = proc.communicate(timeout=20)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, _ = proc.communicate()
    return proc.returncode, out


def answers_a_pass_end(ros, namespace):
    """Send a pass end to the planner in ``namespace``; return the path received."""
    probe = ros.add(Probe(ros.context, namespace=namespace, name='subprocess_probe'))
    try:
        assert probe.wait_for_subscriber(timeout=30), 'planner never subscribed to pass_end'
        probe.send_pass_end(3.0, 4.0, 0.5)
        paths = probe.wait_for(lambda: probe.messages('turn_path'), timeout=15)
        assert probe.wait_for_event(TurnCompleted, timeout=20)
        return paths[-1]
    finally:
        ros.remove(probe)


def test_subprocess_planner_answers_and_exits_cleanly_on_ctrl_c(ros):
    proc = start_planner([sys.executable, '-m', 'headland_turns.ros.planner'], '/sub')
    try:
        path = answers_a_pass_end(ros, '/sub')
        assert path.header.frame_id == 'map' and len(path.poses) > 100
    finally:
        rc, out = stop(proc)
    assert rc == 0, out
    assert 'ready: model II, auto turns of 16 m' in out
    assert 'Traceback' not in out


def test_without_ackermann_msgs_the_planner_says_so_once_and_works(ros):
    env = os.environ.copy()
    for var in ('PYTHONPATH', 'LD_LIBRARY_PATH', 'AMENT_PREFIX_PATH'):
        env[var] = os.pathsep.join(p for p in env.get(var, '').split(os.pathsep)
                                   if p and 'ackermann' not in p)
    env['PYTHONPATH'] = os.pathsep.join([str(ROOT)] + [env['PYTHONPATH']])
    proc = start_planner([sys.executable, '-m', 'headland_turns.ros.planner'], '/noack', env)
    try:
        answers_a_pass_end(ros, '/noack')
    finally:
        rc, out = stop(proc)
    assert rc == 0, out
    assert out.count('ackermann_msgs is not installed') == 1


def test_sigterm_stops_the_planner_cleanly_and_sigusr1_shows_its_stacks(ros):
    proc = start_planner([sys.executable, '-m', 'headland_turns.ros.planner'], '/term')
    try:
        answers_a_pass_end(ros, '/term')
        proc.send_signal(signal.SIGUSR1)
        time.sleep(0.5)
        assert proc.poll() is None, 'SIGUSR1 must not stop the planner'
    finally:
        rc, out = stop(proc, signal.SIGTERM)
    assert rc == 0, out
    assert 'most recent call first' in out and 'spin_node' in out
    assert 'Traceback' not in out


def test_invalid_parameter_file_value_exits_2_with_the_reason(tmp_path):
    bad = tmp_path / 'bad.yaml'
    bad.write_text(PARAMS.read_text().replace('width: 16.0', 'width: 8.0')
                   .replace('type: "auto"', 'type: "u"'))
    res = subprocess.run([sys.executable, '-m', 'headland_turns.ros.planner', '--ros-args',
                          '--params-file', str(bad), '-r', '__ns:=/bad'],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert '11.9338' in res.stdout + res.stderr
    time.sleep(0.1)
