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
Ctrl-C stops the planner and the simulator within seconds, every time.

Both run as users run them, as processes, driving a field in sim time (the
simulator as fast as the planner answers, so that a callback is running when
the signal comes).  Each pair gets SIGINT at the same instant, at a different
moment of the drive, six times; each process must exit within ``DEADLINE``,
with no traceback: 0, or 1 from the watchdog of a teardown stuck in DDS
(``_dds_teardown_hang``).
"""

import os
import pathlib
import signal
import subprocess
import sys
import time

import pytest

from headland_turns.ros.entry import TEARDOWN_DEADLINE

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'config'
#: Longest a process may take to exit after SIGINT, s.
DEADLINE = 5.0
#: Six pairs, 12 stops, 0.38 s apart over the same spread of moments (on the
#: pass, at its end, in the turn): each round costs a planner's and a
#: simulator's start (some 4 s of CPU, 9 s of a loaded CI worker), and twelve
#: made this one test a quarter of the suite's longest worker.
ROUNDS = 6
#: m: a pass the simulator drives in about 0.3 s of wall time, so that the
#: signals come on the pass, at its end and through the turn that follows.
PASS_LENGTH = 3.0


def _default_sigint():
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(module, namespace, params, log):
    cmd = [sys.executable, '-m', module, '--ros-args', '-r', f'__ns:={namespace}'] + params
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    return subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env,
                            preexec_fn=_default_sigint)


def _wait_for_text(path, text, timeout):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if text in path.read_text():
            return True
        time.sleep(0.02)
    return False


def _exit_within(proc, since, deadline):
    """Return (status, seconds after ``since``), or (None, ...) if it did not exit in time."""
    try:
        proc.wait(timeout=max(0.0, since + deadline - time.monotonic()))
        return proc.returncode, time.monotonic() - since
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGUSR1)   # its stacks, into its log, for the report
        time.sleep(1.0)
        proc.kill()
        proc.wait()
        return None, time.monotonic() - since


def _one_round(tmp_path, number, delay):
    ns = f'/stop{os.getpid()}_{number}'
    planner_log, sim_log = (tmp_path / f'{name}{number}.log' for name in ('planner', 'sim'))
    files = ['--params-file', str(CONFIG / 'planner.yaml')]
    with open(planner_log, 'w') as plog, open(sim_log, 'w') as slog:
        procs = {
            'planner': _start('headland_turns.ros.planner', ns,
                              files + ['-p', 'use_sim_time:=true'], plog),
            'sim': _start('headland_turns.ros.field_sim', ns,
                          files + ['--params-file', str(CONFIG / 'field_sim.yaml'),
                                   '-p', f'field.pass_length:={PASS_LENGTH}'], slog),
        }
        try:
            assert _wait_for_text(sim_log, 'driving pass 1', 60), sim_log.read_text()
            time.sleep(delay)
        finally:
            sent = time.monotonic()
            for proc in procs.values():
                proc.send_signal(signal.SIGINT)
            outcome = {name: _exit_within(proc, sent, DEADLINE) for name, proc in procs.items()}
    logs = {'planner': planner_log.read_text(), 'sim': sim_log.read_text()}
    return outcome, logs


def _dds_teardown_hang(status, log) -> bool:
    """
    Tell whether a process was ended by its teardown watchdog inside rclpy's DDS teardown.

    Two participants leaving at the same instant can deadlock Fast DDS while
    one is destroyed (entry._teardown; the field demo stops its processes one
    at a time for this).  The node then ends itself TEARDOWN_DEADLINE (3 s)
    into its teardown, status 1, its stacks on stderr: the documented exit
    (README, "The planner node"): seen once in 38 CI runs here (over a
    thousand processes stopped), the simulator stuck in Node.destroy_node.
    """
    # faulthandler's header for dump_traceback_later(TEARDOWN_DEADLINE).
    header = f'Timeout (0:00:{round(TEARDOWN_DEADLINE):02d})!'
    dump = log[log.rfind(header):] if header in log else ''
    return status == 1 and 'in _teardown' in dump and any(
        f'in {name}' in dump for name in ('destroy_node', 'try_shutdown'))


def test_ctrl_c_stops_the_planner_and_the_simulator_within_5_s_every_time(tmp_path):
    slowest, hangs = 0.0, []
    for number in range(ROUNDS):
        # Different moments: on a pass, at a pass end, in a turn.
        outcome, logs = _one_round(tmp_path, number, delay=0.05 + 1.9 * number / (ROUNDS - 1))
        for name, (status, seconds) in outcome.items():
            # Exited within DEADLINE (None: it did not), cleanly, or by the
            # watchdog of a teardown stuck in DDS; never by a traceback.
            if _dds_teardown_hang(status, logs[name]):
                hangs.append(f'round {number}, the {name}, {seconds:.2f} s')
            else:
                assert status == 0, (f'round {number}: the {name} exited with {status} '
                                     f'{seconds:.2f} s after SIGINT:\n{logs[name][-3000:]}')
            assert 'Traceback' not in logs[name], logs[name][-3000:]
            slowest = max(slowest, seconds)
    print(f'slowest exit after SIGINT: {slowest:.2f} s; ended by the teardown watchdog '
          f'(a DDS deadlock): {hangs or "none"}')
