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
The field demo (``make run``), as users run it: planner and simulator as processes.

Its options become the two nodes' parameters; its table, worst line and picture
say what the field did.  In a file of its own (from ``test_field_sim``) so that
the CI's workers share its minute of processes with the simulator's tests.
"""

import math
import os
import pathlib
import re
import subprocess
import sys

import pytest

from headland_turns.ros.interface import MissedPass, Miss, SimTurn
from headland_turns.tools import field_demo

ROOT = pathlib.Path(__file__).resolve().parents[1]


# -- the runner (make run) ---------------------------------------------------

def _demo(tmp_path, *args):
    cmd = [sys.executable, '-m', 'headland_turns.tools.field_demo', '--out',
           str(tmp_path / 'field.png'), '--namespace', f'/demo{os.getpid()}'] + list(args)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    # From elsewhere than the source tree, as an installed runner would be.
    return subprocess.run(cmd, capture_output=True, text=True, timeout=150, cwd=tmp_path,
                          env=env)


@pytest.mark.ros
def test_the_demo_works_a_field_prints_its_table_and_draws_it(tmp_path):
    res = _demo(tmp_path, '--passes', '3', '--pass-length', '6')
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout
    assert re.search(r'turn 1/2: auto:\S+ to the left', out)
    assert re.search(r'turn 2/2: auto:\S+ to the right', out)
    rows = re.findall(r'^\s+(\d)\s+(auto:\S+)\s+(left|right)\s+16\.00\s+[\d.]+\s+'
                      r'([-+][\d.]+)\s+([-+][\d.]+)$', out, re.M)
    assert [r[0] for r in rows] == ['1', '2']
    worst = re.search(r'^worst closing error: ([\d.]+) m, ([\d.]+) deg$', out, re.M)
    assert worst, out
    assert float(worst.group(1)) < 0.05 and float(worst.group(2)) < 0.5
    assert float(worst.group(1)) * 1e3 == pytest.approx(max(abs(float(r[3])) for r in rows),
                                                        abs=1e-3)
    png = (tmp_path / 'field.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 20000
    assert (tmp_path / 'field_demo_planner.log').read_text().count('ready: model II') == 1
    assert 'Traceback' not in out + res.stderr


@pytest.mark.ros
def test_the_demo_fails_with_the_planners_reason(tmp_path):
    res = _demo(tmp_path, '--turn', 'u', '--width', '8', '--timeout', '60')
    assert res.returncode == 1
    assert 'the planner exited with status 2' in res.stderr
    assert '11.9338' in res.stderr


@pytest.mark.ros
def test_the_demo_compares_time_and_odometry_indexed_setpoints_side_by_side(tmp_path):
    res = _demo(tmp_path, '--compare', '--passes', '2', '--pass-length', '3', '--width', '8',
                '--speed-scale', '0.7', '--lag', '0.2', '--compensate')
    assert res.returncode == 0, res.stdout + res.stderr
    out = res.stdout
    time_part, odom_part = out.split('odometry-indexed stream:')
    assert 'time-indexed stream:' in time_part
    worst = [re.search(r'^worst closing error: ([\d.]+) m, ([\d.]+) deg$', part, re.M)
             for part in (time_part, odom_part)]
    assert all(worst), out
    (time_lat, time_head), (odom_lat, odom_head) = (map(float, w.groups()) for w in worst)
    # At 70 % of the planned speed the time-indexed turn comes up short by metres.
    assert time_lat > 1.0 and time_head > 20.0
    assert odom_lat < 1e-3 and odom_head < 0.01
    assert '70 % of the planned speed' in out
    png = (tmp_path / 'field.png').read_bytes()
    assert png[:8] == b'\x89PNG\r\n\x1a\n' and len(png) > 20000
    for mode in ('time', 'odometry'):
        assert (tmp_path / f'field_demo_{mode}_planner.log').is_file()
    planner_log = (tmp_path / 'field_demo_odometry_planner.log').read_text()
    assert 'Traceback' not in out + res.stderr + planner_log


def test_a_turn_that_never_reaches_the_next_pass_is_reported_not_hidden():
    missed = MissedPass(turn_number=2, turn='u', side='right', width=16.0, duration=11.69,
                        miss=Miss(along=-3.0, lateral=1.25, heading=-0.5),
                        pass_end=(0.0, 0.0, 0.0), next_pass_start=(0.0, 16.0, math.pi))
    line = field_demo.missed_line(missed)
    assert line.split()[:5] == ['2', 'u', 'right', '16.00', '11.69']
    assert 'never reached the next pass' in line and '+1.250 m' in line and '-28.65 deg' in line
    assert field_demo.worst_line([], missed) == (
        'worst closing error: none, turn 2 missed the next pass')
    run = field_demo.FieldRun('time-indexed', missed=missed)
    assert run.closing() == [(2, 1.25, -0.5, False)]
    assert field_demo.missed_line(None) == ''


def test_demo_options_become_typed_parameters():
    args = field_demo.parse_args(['--width', '8', '--passes', '4', '--model', 'I',
                                  '--lag', '0', '--real-time'])
    planner, sim = field_demo.commands(args, ROOT / 'config')
    assert 'turn.width:=8.0' in planner and 'use_sim_time:=false' in planner
    assert 'field.passes:=4' in sim and 'actuator.time_constant:=0.0' in sim
    assert 'vehicle.model:=I' in planner and 'vehicle.model:=I' in sim
    assert 'sim.publish_clock:=false' in sim
    # The simulator reads the planner's file first, for the vehicle and the control rate.
    files = [sim[i + 1] for i, a in enumerate(sim) if a == '--params-file']
    assert [pathlib.Path(f).name for f in files] == ['planner.yaml', 'field_sim.yaml']
    with pytest.raises(SystemExit):
        field_demo.parse_args(['--pass-length', 'nan'])
    assert not any('follow.' in a or 'steering_lag' in a for a in planner)


def test_the_demo_puts_an_rtk_receiver_between_the_truth_and_odom():
    args = field_demo.parse_args(['--gnss', '--seed', '5'])
    planner, sim = field_demo.commands(args, ROOT / 'config')
    for item in ('sensor.position_sigma:=0.02', 'sensor.rate:=10.0', 'sensor.latency:=0.1',
                 'sensor.seed:=5'):
        assert item in sim
    assert not any('sensor.' in a for a in planner)
    assert not any('sensor.' in a for a in field_demo.commands(
        field_demo.parse_args([]), ROOT / 'config')[1])


def test_follow_compensate_and_disturbances_reach_the_right_node():
    args = field_demo.parse_args(['--follow', '--lag', '0.2', '--compensate',
                                  '--speed-scale', '1.3', '--slip', '0.05',
                                  '--start-offset', '-0.3'])
    planner, sim = field_demo.commands(args, ROOT / 'config')
    assert 'follow.odometry:=true' in planner and 'vehicle.steering_lag:=0.2' in planner
    assert {'disturbance.speed_scale:=1.3', 'disturbance.slip:=0.05',
            'disturbance.start_offset:=-0.3', 'actuator.time_constant:=0.2'} <= set(sim)
    time_planner, _ = field_demo.commands(args, ROOT / 'config', follow=False)
    assert 'follow.odometry:=true' not in time_planner
    assert 'vehicle.steering_lag:=0.2' in time_planner
    for bad in (['--compare', '--follow'], ['--speed-scale', '-1'], ['--speed-scale', '0'],
                ['--start-offset', 'inf']):
        with pytest.raises(SystemExit):
            field_demo.parse_args(bad)


def test_the_table_and_the_worst_line():
    def turn(number, side, lateral, heading):
        return SimTurn(turn_number=number, turn='u', side=side, width=16.0, length=45.0,
                       duration=11.69, lateral_error=lateral, heading_error=heading,
                       time_error=0.0, start_offset=0.0, setpoints=585, missed_setpoints=0,
                       max_setpoint_gap=0.02, pass_end=(0.0, 0.0, 0.0),
                       next_pass_start=(0.0, 16.0, math.pi))

    results = [turn(1, 'left', -4.2e-5, 1e-7), turn(2, 'right', 0.0123, -0.002)]
    table = field_demo.format_table(results).splitlines()
    assert table[0].split() == ['turn', 'type', 'side', 'width', 'duration', 'lateral',
                                'heading']
    assert table[3].split() == ['2', 'u', 'right', '16.00', '11.69', '+12.300', '-0.11459']
    assert field_demo.worst_line(results) == 'worst closing error: 0.012300 m, 0.11459 deg'
