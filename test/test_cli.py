"""The command line: ``python -m headland_turns plan`` and ``algorithm1``."""

import csv
import json
import math
import os
import subprocess
import sys

import pytest

from headland_turns.cli import main
from headland_turns.report import CSV_COLUMNS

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
