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

"""The command line: ``python -m headland_turns plan`` and ``algorithm1``."""

import csv
import json
import math
import os
import subprocess
import sys

import pytest

from headland_turns.tools.cli import main
from headland_turns.tools.report import CSV_COLUMNS

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _json(capsys, *argv):
    assert main(list(argv)) == 0
    return json.loads(capsys.readouterr().out)


def test_plan_u_turn_json_has_the_documented_schema(capsys):
    data = _json(capsys, 'plan', '--turn', 'u', '--width', '16', '--json')
    for key in ('turn', 'length', 'duration', 'headland_depth', 'end_pose', 'points', 'l3',
                'peaks'):
        assert key in data
    assert data['turn'] == 'u'
    assert round(data['l3'], 3) == 2.033
    assert data['end_pose'] == pytest.approx([0.0, 16.0, math.pi], abs=1e-9)
    assert set(data['points']) >= {'P0', 'P1', 'P2', 'H', 'E'}
    assert data['peaks']['kappa'] == pytest.approx(1 / 3.25)
    assert set(data['peaks']['wheels']) == {'fl', 'fr', 'rl', 'rr'}
    for wheel in data['peaks']['wheels'].values():
        assert set(wheel) == {'angle_deg', 'rate_deg_s'}
    assert data['peaks']['wheels']['fl']['angle_deg'] == pytest.approx(
        math.degrees(math.atan(0.65 / (3.25 - 0.825))), rel=1e-9)


def test_plan_omega_json_reports_theta(capsys):
    data = _json(capsys, 'plan', '--turn', 'omega', '--width', '2', '--json')
    assert data['theta_deg'] == pytest.approx(15.6484, abs=1e-4)
    assert data['theta_rad'] == pytest.approx(math.radians(data['theta_deg']))
    assert data['end_pose'] == pytest.approx([0.0, -2.0, -math.pi], abs=1e-9)


def test_side_left_mirrors_the_omega_turn(capsys):
    data = _json(capsys, 'plan', '--turn', 'omega', '--side', 'left', '--json')
    assert data['end_pose'][1] == pytest.approx(2.0, abs=1e-9)


def test_model_i_has_no_rear_angles(capsys):
    data = _json(capsys, 'plan', '--model', 'I', '--json')
    assert data['peaks']['wheels']['rl'] == {'angle_deg': 0.0, 'rate_deg_s': 0.0}


def test_csv_has_the_documented_columns_and_ends_on_the_next_pass(tmp_path, capsys):
    path = tmp_path / 'u.csv'
    assert main(['plan', '--csv', str(path), '--dt', '0.05']) == 0
    with open(path, encoding='utf-8') as f:
        rows = list(csv.reader(f))
    assert tuple(rows[0]) == CSV_COLUMNS
    assert rows[0][:13] == 't,s,x,y,heading,kappa,dkappa_ds,vx,vy,ax,ay,jx,jy'.split(',')
    last = dict(zip(rows[0], map(float, rows[-1])))
    assert last['y'] == pytest.approx(16.0, abs=1e-9)
    assert float(rows[2][0]) == pytest.approx(0.05)


def test_csv_in_the_world_frame_with_a_pass_end_pose(tmp_path, capsys):
    path = tmp_path / 'w.csv'
    assert main(['plan', '--csv', str(path), '--pose', '10', '5', str(math.pi / 2)]) == 0
    with open(path, encoding='utf-8') as f:
        rows = list(csv.reader(f))
    last = dict(zip(rows[0], map(float, rows[-1])))
    # Rotated by 90 deg: the next pass is 16 m to the pass's left, i.e. at x = 10 - 16.
    assert (last['x'], last['y']) == pytest.approx((-6.0, 5.0), abs=1e-9)
    assert last['heading'] == pytest.approx(1.5 * math.pi, abs=1e-9)


def test_plot_writes_a_png(tmp_path, capsys):
    path = tmp_path / 'omega.png'
    assert main(['plan', '--turn', 'omega', '--plot', str(path)]) == 0
    assert path.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_config_file_supplies_the_vehicle(capsys):
    cfg = os.path.join(ROOT, 'config', 'planner_front_steer.yaml')
    data = _json(capsys, 'plan', '--config', cfg, '--json')
    assert data['inputs']['model'] == 'I' and data['inputs']['rmin'] == 4.5
    assert data['end_pose'][1] == pytest.approx(18.0, abs=1e-9)


def test_algorithm1_json(capsys):
    data = _json(capsys, 'algorithm1', '--theta-init', '15.5', '--dtheta', '0.025', '--json')
    assert data['iterations'] == 6
    assert round(data['theta_deg'], 3) == 15.65
    assert round(data['width'], 3) == 1.999


def test_infeasible_width_is_a_clear_error_not_a_traceback(capsys):
    assert main(['plan', '--turn', 'u', '--width', '8']) == 2
    err = capsys.readouterr().err
    assert 'error:' in err and '11.9338' in err and 'Traceback' not in err


def test_module_entry_point_runs():
    out = subprocess.run([sys.executable, '-m', 'headland_turns', 'algorithm1'],
                         capture_output=True, text=True, cwd=ROOT, check=True, timeout=60)
    assert '7 iterations' in out.stdout and '16.000 deg' in out.stdout


def test_the_default_limits_are_the_nodes(capsys):
    # Issue 10: the CLI planned without limits by default (24.49 m at W = 16 m),
    # the node within 0.6 rad and 1.0 rad/s (20.80 m); both now plan the latter.
    data = _json(capsys, 'plan', '--turn', 'auto', '--json')
    assert (data['inputs']['max_angle'], data['inputs']['max_rate']) == (0.6, 1.0)
    assert data['length'] == pytest.approx(20.8268, abs=1e-4)  # 0.8 of the rate (issue 11)
    free = _json(capsys, 'plan', '--turn', 'auto', '--no-limits', '--json')
    assert free['inputs']['max_angle'] is None
    assert free['length'] == pytest.approx(24.487, abs=1e-3)


def test_the_classical_turns_need_no_limits(capsys):
    assert main(['plan', '--turn', 'classic-u']) == 2
    assert 'infinite steering rate' in capsys.readouterr().err
    assert _json(capsys, 'plan', '--turn', 'classic-u', '--no-limits', '--json')['turn'] == (
        'classic-u')


def test_no_limits_and_a_limit_together_are_refused(capsys):
    assert main(['plan', '--no-limits', '--max-rate', '2']) == 2
    assert 'not both' in capsys.readouterr().err


def test_a_config_file_margin_plans_the_nodes_turn(tmp_path, capsys):
    cfg = tmp_path / 'margin.yaml'
    cfg.write_text('/**:\n  ros__parameters:\n    turn:\n      curvature_margin: 0.2\n',
                   encoding='utf-8')
    data = _json(capsys, 'plan', '--config', str(cfg), '--json')
    # The node's default auto turn with the margin (issue 10: 21.43 m, 4.46 m deep;
    # issue 11: 21.52 m, 4.51 m at the design fraction 0.8 of the rate).
    assert data['turn'].startswith('auto')
    assert (data['length'], data['headland_depth']) == pytest.approx((21.5179, 4.5116),
                                                                     abs=1e-4)
    assert data['inputs']['curvature_margin'] == 0.2 and data['inputs']['rmin'] == 3.25
    rows = _json(capsys, 'sweep', '--config', str(cfg), '--widths', '16:16:1', '--kinds',
                 'auto', '--json')['rows']
    assert rows[0]['length'] == pytest.approx(data['length'], abs=1e-9)


def test_a_config_file_for_another_node_is_refused(tmp_path, capsys):
    cfg = tmp_path / 'sim.yaml'
    cfg.write_text('field_sim:\n  ros__parameters:\n    sim:\n      rate: 100.0\n',
                   encoding='utf-8')
    assert main(['plan', '--config', str(cfg)]) == 2
    assert 'no section for /headland_planner' in capsys.readouterr().err


def test_a_value_the_node_would_refuse_is_refused(tmp_path, capsys):
    cfg = tmp_path / 'int.yaml'
    cfg.write_text('/**:\n  ros__parameters:\n    turn:\n      width: 16\n', encoding='utf-8')
    assert main(['plan', '--config', str(cfg)]) == 2
    assert 'turn.width must be a floating-point number' in capsys.readouterr().err
