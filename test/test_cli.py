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

from headland_turns.core.config import request, settings_from, with_defaults
from headland_turns.core.limits import curvature_bounds
from headland_turns.core.plan import plan_turn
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


# Issue 11: honest figures for turns whose curvature jumps, and the input bounds.

#: The rear-left wheel's angle on an arc of Rmin = 3.25 m, deg.
RL_ARC_DEG = math.degrees(math.atan(0.8 / (3.25 - 0.4)))


def _strict_json(text):
    """Parse JSON refusing Infinity and NaN, which are not JSON."""
    def refuse(name):
        raise AssertionError(f'{name} in the JSON output')
    return json.loads(text, parse_constant=refuse)


def _run(capsys, *argv):
    """Return (status, stdout, stderr) of main(argv)."""
    status = main(list(argv))
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def test_classical_turns_report_infinite_rates_and_every_jump(capsys):
    # Before: 0.000 deg/s and dkappa/dt 0 while the wheels step.
    status, out, err = _run(capsys, 'plan', '--turn', 'classic-u', '--no-limits', '--json')
    data = _strict_json(out)
    pk = data['peaks']
    assert pk['dkappa_dt'] is None and pk['jerk'] is None
    assert pk['curvature_jump'] == pytest.approx(1 / 3.25)
    assert all(w['rate_deg_s'] is None for w in pk['wheels'].values())
    jumps = data['jumps']
    assert [k for j in jumps for k in (j['kappa_before'], j['kappa_after'])] == (
        pytest.approx([0, 1 / 3.25, 1 / 3.25, 0, 0, 1 / 3.25, 1 / 3.25, 0]))
    assert (jumps[0]['s'], jumps[0]['t']) == (0.0, 0.0)
    assert jumps[-1]['t'] == pytest.approx(data['duration'])
    assert jumps[0]['wheel_steps_deg']['rl'] == pytest.approx(-RL_ARC_DEG)
    omega = _strict_json(_run(capsys, 'plan', '--turn', 'classic-omega', '--no-limits',
                              '--json')[1])
    # It swings out to the left, loops right and swings back: the rear wheels step by
    # their inner plus their outer angle where the curvature reverses.
    assert [j['kappa_after'] - j['kappa_before'] for j in omega['jumps']] == (
        pytest.approx([1 / 3.25, -2 / 3.25, 2 / 3.25, -1 / 3.25]))
    assert omega['jumps'][1]['wheel_steps_deg']['rl'] == pytest.approx(
        RL_ARC_DEG + math.degrees(math.atan(0.8 / (3.25 + 0.4))))


def test_smooth_turns_have_finite_rates_and_no_jumps(capsys):
    for kind in ('u', 'auto'):
        data = _strict_json(_run(capsys, 'plan', '--turn', kind, '--json')[1])
        assert data['jumps'] == [] and data['peaks']['curvature_jump'] == 0.0
        assert 0 < max(w['rate_deg_s'] for w in data['peaks']['wheels'].values()) < 57.3


def test_the_summary_says_infinite_and_by_how_much(capsys):
    status, out, _ = _run(capsys, 'plan', '--turn', 'classic-u', '--no-limits')
    assert status == 0
    assert 'dkappa/dt infinite (curvature jumps by 0.3077 1/m)' in out
    assert f'rl: angle  15.680 deg, rate infinite (steps by {RL_ARC_DEG:.3f} deg)' in out
    assert out.count('kappa 0.0000 -> 0.3077 1/m') == 2
    assert '0.000 deg/s' not in out


def _csv_rows(path):
    with open(path, encoding='utf-8') as f:
        rows = list(csv.reader(f))
    return [dict(zip(rows[0], map(float, r))) for r in rows[1:]]


def test_the_csv_samples_the_step_off_and_onto_the_passes(tmp_path, capsys):
    # Before: the CSV started at kappa = 1/Rmin at t = 0.
    path = tmp_path / 'cu.csv'
    assert main(['plan', '--turn', 'classic-u', '--no-limits', '--csv', str(path),
                 '--dt', '0.05']) == 0
    rows = _csv_rows(path)
    before, first, last, after = rows[0], rows[1], rows[-2], rows[-1]
    assert before['t'] == pytest.approx(-0.05) and first['t'] == 0.0
    assert (before['kappa'], before['delta_rl']) == (0.0, 0.0)
    assert first['kappa'] == pytest.approx(1 / 3.25)
    assert math.degrees(first['delta_rl'] - before['delta_rl']) == pytest.approx(-RL_ARC_DEG)
    assert (last['kappa'], after['kappa'], after['delta_rl']) == pytest.approx(
        (1 / 3.25, 0.0, 0.0))
    assert (after['x'], after['y']) == pytest.approx((-0.05 * 2 * math.pi / 3, 16.0))
    # A smooth turn's CSV is the turn alone, from t = 0 to its end.
    assert main(['plan', '--turn', 'u', '--csv', str(path), '--dt', '0.05']) == 0
    rows = _csv_rows(path)
    assert rows[0]['t'] == 0.0 and rows[-1]['y'] == pytest.approx(16.0)


def test_without_limits_a_turn_beyond_the_default_machine_is_warned_of(capsys):
    status, out, err = _run(capsys, 'plan', '--turn', 'classic-u', '--no-limits')
    assert status == 0
    assert 'warning: without limits this turn needs an infinite wheel steering rate' in err
    assert 'jumps by 0.3077 1/m' in err and '57.3 deg/s' in err
    # The paper's Omega-turn near 2 Rmin: before, 200 deg/s and no word.
    status, out, err = _run(capsys, 'plan', '--turn', 'omega', '--width', '6.4',
                            '--no-limits', '--json')
    peak = max(w['rate_deg_s'] for w in _strict_json(out)['peaks']['wheels'].values())
    said = float(err.split('peak wheel steering rate of ')[1].split(' deg/s')[0])
    assert said == pytest.approx(peak, rel=1e-3) and said > 190.0
    assert '(wheel rl)' in err and 'default machine limit of 57.3 deg/s' in err
    # A turn within the default machine's limits draws no warning.
    assert _run(capsys, 'plan', '--turn', 'u', '--no-limits')[2] == ''
    assert 'angle' in _run(capsys, 'plan', '--turn', 'u', '--no-limits', '--rmin', '1.2',
                           '--width', '6')[2]


KINDS_AND_LIMITS = [(kind, width, limits)
                    for kind in ('u', 'omega', 'classic-u', 'classic-omega', 'auto')
                    for width in (2.0, 5.0, 9.0, 16.0)
                    for limits in (('--max-rate-deg', '5'), ('--max-angle-deg', '12'),
                                   ('--max-rate-deg', '20', '--max-angle-deg', '14'),
                                   ('--max-rate-deg', '120', '--max-angle-deg', '30'),
                                   ('--max-depth', '4'), ('--max-depth', '12'))]


@pytest.mark.parametrize('kind,width,limits', KINDS_AND_LIMITS)
def test_every_kind_is_refused_or_within_the_given_limits(capsys, kind, width, limits):
    status, out, err = _run(capsys, 'plan', '--turn', kind, '--width', str(width),
                            '--json', *limits)
    if status == 2:
        assert 'error:' in err and 'Traceback' not in err and out == ''
        return
    assert status == 0
    data = _strict_json(out)
    given = dict(zip(limits[::2], map(float, limits[1::2])))
    wheels = data['peaks']['wheels'].values()
    rate = max(w['rate_deg_s'] for w in wheels)  # None (a jump) would raise here
    assert rate <= given.get('--max-rate-deg', 57.2958) * (1 + 1e-6)
    assert max(w['angle_deg'] for w in wheels) <= given.get('--max-angle-deg', 34.38) * (
        1 + 1e-6)
    assert data['headland_depth'] <= given.get('--max-depth', math.inf) * (1 + 1e-9)


@pytest.mark.parametrize('kind,width', [('u', '16'), ('omega', '2'), ('classic-u', '16'),
                                        ('classic-omega', '2'), ('auto', '16')])
def test_a_turn_breaking_a_given_limit_is_refused_naming_it(capsys, kind, width):
    tight = {('--max-rate-deg', '5'): 'max steering rate',
             ('--max-angle-deg', '12'): 'max steering angle',
             ('--max-depth', '3'): 'max headland depth'}
    for limits, name in tight.items():
        status, out, err = _run(capsys, 'plan', '--turn', kind, '--width', width, *limits)
        if kind == 'auto' and name != 'max headland depth':
            assert status == 0, err  # auto plans within the angle and rate limits
        else:
            assert status == 2 and out == '' and name in err, err
    # Limits the paper's smooth turns keep: planned; the classical turns' jumps never are.
    status, out, err = _run(capsys, 'plan', '--turn', kind, '--width', width,
                            '--max-rate-deg', '120', '--max-angle-deg', '30')
    assert status == (2 if kind.startswith('classic') else 0), err
    if status == 2:
        assert 'infinite steering rate' in err


def test_the_cli_refuses_a_planned_turn_that_breaks_a_limit(capsys, monkeypatch):
    # Whatever a planner returns is checked: here auto "returns" a classical U-turn.
    from headland_turns.core import manoeuvres
    import headland_turns.tools.cli as cli
    monkeypatch.setattr(cli, 'plan_turn',
                        lambda r: manoeuvres.classical_u_turn(r.rmin, r.span, r.speed))
    status, out, err = _run(capsys, 'plan', '--turn', 'auto', '--width', '16')
    assert status == 2 and out == ''
    assert 'breaks max steering rate' in err and 'infinite' in err


@pytest.mark.parametrize('argv,message', [
    (('--width', '170'), '50 Rmin = 162.5 m'),
    (('--turn', 'auto', '--width', '2000', '--skip', '500'), 'got 1e+06 m'),
    (('--turn', 'auto', '--width', '60', '--rmin', '1'), '50 Rmin = 50 m'),
    (('--dt', '1e-9', '--csv', 'never.csv'), '--dt (sample period) must be within'),
    (('--dt', '0', '--csv', 'never.csv'), '[0.0001, 1] s, got 0.0 s'),
    (('--dt', '1.5'), 'got 1.5 s'),
    (('--dt', 'nan'), 'must be finite'),
    (('--turn', 'auto', '--speed', '0.001', '--dt', '0.001', '--csv', 'never.csv'),
     'over 1,000,000'),
])
def test_out_of_range_inputs_exit_2_before_any_output(capsys, tmp_path, monkeypatch,
                                                      argv, message):
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(capsys, 'plan', *argv)
    assert status == 2 and out == '' and message in err, err
    assert not (tmp_path / 'never.csv').exists()


def test_the_bounds_themselves_are_allowed(tmp_path, capsys):
    path = tmp_path / 'edge.csv'
    assert main(['plan', '--turn', 'auto', '--width', '162.5', '--json']) == 0
    for dt in ('1e-4', '1'):
        assert main(['plan', '--csv', str(path), '--dt', dt]) == 0
    assert float(_csv_rows(path)[1]['t']) == 1.0


def test_a_tiny_dt_is_a_message_not_a_memory_error():
    # Before: a MemoryError traceback allocating 87 GiB.
    out = subprocess.run([sys.executable, '-m', 'headland_turns', 'plan', '--dt', '1e-9',
                          '--csv', os.devnull], capture_output=True, text=True, cwd=ROOT,
                         timeout=60)
    assert out.returncode == 2 and 'Traceback' not in out.stderr
    assert out.stderr.startswith('error: --dt (sample period) must be within [0.0001, 1] s')


def test_an_absurd_turn_for_its_width_is_warned_of(capsys):
    # Before: a one-degree angle limit silently planned 320 m, 121 m deep, at W = 16 m.
    status, out, err = _run(capsys, 'plan', '--turn', 'auto', '--max-angle-deg', '1',
                            '--json')
    data = _strict_json(out)
    assert status == 0 and data['length'] == pytest.approx(319.893, abs=1e-3)
    assert 'absurd for a span of 16 m: 319.893 m long, 16.2 times the shortest forward ' \
           'path within Rmin (19.7102 m, Dubins)' in err
    assert '121.158 m deep, 37.3 Rmin' in err
    assert _run(capsys, 'plan', '--turn', 'auto')[2] == ''


def _field(tmp_path, fence_x, name='field.geojson'):
    """Write a rectangular field whose fence ahead of the pass end is at x = fence_x."""
    path = tmp_path / name
    ring = [[-60, -20], [fence_x, -20], [fence_x, 40], [-60, 40], [-60, -20]]
    path.write_text(json.dumps({'type': 'Polygon', 'coordinates': [ring]}), encoding='utf-8')
    return str(path)


def test_plan_to_a_pose_honours_the_field_boundary(tmp_path, capsys):
    to = ['--turn', 'auto', '--to', '3', '10', '3.44']
    free = _json(capsys, 'plan', *to, '--json')
    fenced = _json(capsys, 'plan', *to, '--boundary', _field(tmp_path, 22.0), '--json')
    # A roomy field: the same turn, its clearance the fence's distance from the sweep.
    assert fenced['turn'] == free['turn'] and fenced['length'] == free['length']
    swept = fenced['swept']
    assert fenced['clearance'] == pytest.approx(22.0 - swept['body']['max_x'], abs=1e-6)
    assert swept['tried'][-1]['fits'] and swept['tried'][-1]['turn'] == free['turn']
    assert fenced['end_pose'][:2] == pytest.approx([3.0, 10.0], abs=1e-9)
    # A fence 8.5 m ahead (the body reaches 8.96 m): every candidate's
    # footprint leaves the field, by how much said.
    assert main(['plan', *to, '--boundary', _field(tmp_path, 8.5, 'tight.geojson')]) == 2
    err = capsys.readouterr().err
    assert 'leaving the field' in err and 'outside the boundary at (' in err


def test_plan_to_a_pose_picks_a_longer_turn_that_fits(tmp_path, capsys):
    # To (0, 4, pi - 0.6) the shortest, RLR 23.4 m, sweeps to x = 10.52 m and
    # LRL 27.1 m to 9.16 m (the default machine's body): a fence at 9.8 m
    # refuses the first and takes the second.
    to = ['--turn', 'auto', '--to', '0', '4', repr(math.pi - 0.6)]
    free = _json(capsys, 'plan', *to, '--json')
    data = _json(capsys, 'plan', *to, '--boundary', _field(tmp_path, 9.8), '--json')
    tried = data['swept']['tried']
    assert [t['fits'] for t in tried] == [False, True]
    assert tried[0]['turn'] == free['turn'] == 'auto:pose-RLR'
    assert data['turn'] == 'auto:pose-LRL' and data['length'] > free['length']
    assert 0.0 < data['clearance'] == pytest.approx(9.8 - data['swept']['body']['max_x'],
                                                    abs=1e-6)
    assert data['end_pose'][:2] == pytest.approx([0.0, 4.0], abs=1e-9)


def test_plan_to_a_pose_puts_a_trailed_implement_on_the_next_pass(tmp_path, capsys):
    data = _json(capsys, 'plan', '--turn', 'auto', '--to', '-4', '12', '2.8', '--boundary',
                 _field(tmp_path, 22.0), '--implement-width', '6', '--drawbar', '4', '--json')
    swept = data['swept']
    assert swept['run_in'] > 0.0 and data['clearance'] > 0.0
    assert abs(swept['alignment']['lateral']) <= 0.05
    assert abs(swept['alignment']['heading_deg']) <= 0.5
    assert data['end_pose'] == pytest.approx([-4.0, 12.0, 2.8], abs=1e-9)


def test_plan_json_reports_the_curvature_rate_auto_planned_to_and_its_options(capsys):
    data = _json(capsys, 'plan', '--turn', 'auto', '--width', '16', '--json')
    req = request(settings_from(with_defaults({'turn.width': 16.0})), 'left')
    turn = plan_turn(req)
    # The turn's own steepest transition (its peak dkappa/dl, (k2 - k1) pi / 2L),
    # not the machine's conservative bound.
    steepest = max(abs(seg.k2 - seg.k1) * math.pi / (2.0 * seg.length)
                   for seg in turn.segments if seg.k1 != seg.k2)
    assert data['bounds']['sigma_planned'] is True
    assert data['bounds']['sigma'] == pytest.approx(steepest, rel=1e-12)
    assert data['bounds']['sigma'] < curvature_bounds(
        req.rmin, req.speed, req.vehicle, req.limits).sigma
    assert (data['inputs']['design_rate_fraction'], data['inputs']['objective'],
            data['inputs']['max_length']) == (0.8, 'shortest', None)
