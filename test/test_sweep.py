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

"""The width sweep of issue 3: the paper's data, W = 0.5 to 40 m, within the limits."""

import json
import math

import numpy as np
import pytest

from headland_turns.tools.cli import main
from headland_turns.core.limits import SteeringLimits
from headland_turns.core.steering import Vehicle
from headland_turns.tools.sweep import (
    family_changes, format_table, parse_widths, self_intersects, summarise, sweep, SweepSettings)
from paper import RMIN, SPEED, VEHICLE_II

#: The limits of config/planner.yaml: 0.6 rad (34.4 deg), 1 rad/s (57.3 deg/s).
LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)
WIDTHS = parse_widths('0.5:40:0.5')
SETTINGS = SweepSettings(RMIN, SPEED, VEHICLE_II, LIMITS)


@pytest.fixture(scope='module')
def rows():
    return sweep(WIDTHS, SETTINGS, kinds=('auto', 'u', 'omega'))


def test_widths_parse_inclusively():
    assert len(WIDTHS) == 80 and WIDTHS[0] == 0.5 and WIDTHS[-1] == pytest.approx(40.0)
    assert parse_widths('1:1:1').tolist() == [1.0]
    assert parse_widths('0.1:0.3:0.1') == pytest.approx([0.1, 0.2, 0.3])
    for bad in ('1:2', '2:1:0.5', '0:5:1', '1:5:0', 'a:b:c'):
        with pytest.raises(ValueError, match='width'):
            parse_widths(bad)


def test_auto_never_fails_loops_or_cuts_into_the_crop(rows):
    verdict = summarise(rows)
    assert verdict['widths'] == 80
    assert verdict['failures'] == 0 and verdict['violations'] == 0
    assert verdict['loops'] == 0 and verdict['incursions'] == 0
    assert verdict['max_end_error'] < 1e-9
    assert verdict['max_peak_rate'] <= LIMITS.max_rate
    assert all(r.ok for r in rows if r.kind == 'auto')
    assert set(verdict['families']) == {'omega-lobe', 'dip', 'u-arc'}


def test_auto_is_shorter_than_the_papers_turns_wherever_they_are_drivable(rows):
    by = {(r.width, r.kind): r for r in rows}
    compared = 0
    for w in WIDTHS:
        auto = by[(w, 'auto')]
        for kind in ('u', 'omega'):
            paper = by[(w, kind)]
            if not paper.error and not paper.violations:
                compared += 1
                assert auto.length < paper.length
    assert compared > 60


def test_papers_omega_breaks_the_rate_limit_as_it_nears_2_rmin(rows):
    omega = {r.width: r for r in rows if r.kind == 'omega'}
    assert not omega[2.0].violations
    assert any('max steering rate' in v for v in omega[6.0].violations)
    assert omega[6.0].peak_rate > LIMITS.max_rate
    # Between the paper's turns (6.5 to 11.93 m) neither exists; auto does.
    gap = [r for r in rows if 6.5 <= r.width < 11.9]
    assert all(r.error for r in gap if r.kind in ('u', 'omega'))
    assert all(r.ok for r in gap if r.kind == 'auto')


def test_length_and_depth_do_not_jump_where_the_family_changes(rows):
    changes = family_changes(rows, SETTINGS)
    # Each family at its own exact rate bound (issue 11): the semicircle, whose
    # peak curvature falls below sqrt(2 sigma) as W grows, beats the dip just
    # above W_semi until the two trade places at equal length.
    assert [(c['before'], c['after']) for c in changes] == [
        ('omega-lobe', 'semicircle'), ('semicircle', 'dip'), ('dip', 'u-arc')]
    for c in changes:
        assert abs(c['d_length']) < 1e-3
    assert abs(changes[0]['d_depth']) < 1e-3 and abs(changes[2]['d_depth']) < 1e-3
    # The one explained step: two curves of equal length, 3.7 cm apart in depth.
    assert abs(changes[1]['d_length']) < 1e-8 and 0.02 < -changes[1]['d_depth'] < 0.05
    assert changes[0]['width'] == pytest.approx(6.5120, abs=1e-4)  # W_semi = 2.004 Rmin
    assert changes[1]['width'] == pytest.approx(6.7039, abs=1e-4)
    assert changes[2]['width'] == pytest.approx(7.4196, abs=1e-4)  # W_uarc = 2.283 Rmin
    # Above W_uarc only the straight grows: length + 1 m per metre of width.
    auto = [r for r in rows if r.kind == 'auto' and r.width >= 8.0]
    assert np.diff([r.length for r in auto]) == pytest.approx(0.5, abs=1e-9)
    assert np.ptp([r.depth for r in auto]) < 1e-9


def test_settings_plan_auto_within_the_limits_and_the_others_as_printed():
    settings = SweepSettings(RMIN, SPEED, limits=LIMITS, side='right', skip=2, max_depth=12.0)
    auto, u = settings.request('auto', 8.0), settings.request('u', 8.0)
    assert (auto.limits, auto.max_depth, u.limits, u.max_depth) == (LIMITS, 12.0, None, None)
    assert auto.vehicle == u.vehicle == Vehicle() and auto.side == u.side == 'right'
    assert auto.span == u.span == 16.0 and (auto.kind, u.kind) == ('auto', 'u')
    # A bad value is refused by the first row's request.
    with pytest.raises(ValueError, match='Rmin must be > 0'):
        sweep([8.0], SweepSettings(-1.0, SPEED), kinds=('u',))


def test_table_has_a_row_per_width(rows):
    table = format_table(rows, ('auto', 'u', 'omega'))
    lines = table.splitlines()
    assert len(lines) == 2 + 80
    assert lines[0].startswith('| W m | auto family |')
    assert '| 6.00 | omega-lobe |' in table and '14.87!' in table


def test_loop_detector_sees_a_crossing_and_not_a_simple_curve():
    t = np.linspace(-0.5, math.pi + 0.5, 400)
    # Through the figure eight's centre at t = 0 and t = pi.
    assert self_intersects(np.sin(2 * t), np.sin(t))
    assert not self_intersects(np.sin(2 * t[60:-60]), np.sin(t[60:-60]))
    t = np.linspace(0.0, 1.9 * math.pi, 400)
    assert not self_intersects(np.cos(t), np.sin(t))  # an open circle
    assert self_intersects(np.array([0.0, 1.0, 1.0, 0.5, 0.5]),
                           np.array([0.0, 0.0, 1.0, 1.0, -1.0]))


def test_cli_sweep_prints_the_table_and_plots(tmp_path, capsys):
    png, csv_path = tmp_path / 'sweep.png', tmp_path / 'sweep.csv'
    assert main(['sweep', '--widths', '1:13:3', '--max-angle', '0.6', '--max-rate', '1.0',
                 '--plot', str(png), '--csv', str(csv_path)]) == 0
    out = capsys.readouterr().out
    assert '| 7.00 | dip |' in out and 'failures 0' in out and 'family change' in out
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    assert len(csv_path.read_text(encoding='utf-8').splitlines()) == 1 + 5 * 5


def test_cli_sweep_json(capsys):
    assert main(['sweep', '--widths', '7:8:1', '--kinds', 'auto,u', '--rmin', '3.25',
                 '--max-rate-deg', '57.3', '--json']) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r['kind'] for r in data['rows']] == ['auto', 'u', 'auto', 'u']
    assert data['rows'][1]['error'] and data['summary']['failures'] == 0
    assert main(['sweep', '--kinds', 'auto,zigzag']) == 2


# Issue 11: the sweep takes the plan's bounds, and flags absurd and unlimited turns.

def test_too_many_widths_are_refused():
    assert len(parse_widths('0.001:10:0.001')) == 10_000
    for bad in ('1:20:1e-9', '0.001:10.1:0.001', '1:inf:1'):
        with pytest.raises(ValueError, match='widths'):
            parse_widths(bad)


def test_a_span_over_50_rmin_is_refused_before_any_turn_is_planned(monkeypatch):
    import headland_turns.tools.sweep as sw
    planned = []
    monkeypatch.setattr(sw, 'plan_turn', planned.append)
    with pytest.raises(ValueError, match='50 Rmin'):
        sweep([10.0, 100.0, 170.0], SETTINGS, kinds=('auto',))
    with pytest.raises(ValueError, match='50 Rmin'):
        sweep([90.0], SweepSettings(RMIN, SPEED, skip=2), kinds=('u',))
    assert planned == []


def test_cli_sweep_bounds_exit_2(capsys):
    for widths in ('1:200:10', '1:20:1e-9'):
        assert main(['sweep', '--widths', widths, '--kinds', 'auto']) == 2
        captured = capsys.readouterr()
        assert captured.out == '' and captured.err.startswith('error: ')
        assert 'Traceback' not in captured.err


def test_cli_sweep_flags_absurd_turns(capsys):
    assert main(['sweep', '--widths', '2:16:14', '--kinds', 'auto,u', '--max-angle-deg', '1',
                 '--json']) == 0
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    auto = [r for r in data['rows'] if r['kind'] == 'auto']
    assert all(len(r['absurd']) == 2 for r in auto) and data['summary']['absurd'] == 2
    assert 'times the shortest forward path' in auto[1]['absurd'][0]
    assert 'warning: 2 of the auto turns are absurd for their width, from W = 2 to 16 m' in (
        captured.err)
    assert main(['sweep', '--widths', '2:16:14', '--kinds', 'auto']) == 0
    assert capsys.readouterr().err == ''


def test_cli_sweep_without_limits_warns_of_what_the_default_machine_cannot_drive(capsys):
    assert main(['sweep', '--widths', '5:16:0.5', '--kinds', 'omega,classic-u,u',
                 '--no-limits']) == 0
    err = capsys.readouterr().err
    assert 'the omega turns need more than the default machine limit of 57.3 deg/s: up to' in (
        err)
    assert '20 of the classic-u turns need more than the default machine limit of 57.3 ' \
           'deg/s: an infinite steering rate (the curvature jumps)' in err
    assert 'of the u turns' not in err


def test_a_pose_sweep_carries_length_dubins_ratio_and_rate_fraction():
    from dubins_support import dubins_length
    from headland_turns.core.plan import plan_turn, TurnRequest
    from headland_turns.tools.sweep import pose_sweep, summarise_poses
    staggers, angles = np.array([-RMIN, 0.0, RMIN]), np.radians([-45.0, 0.0, 30.0])
    rows = pose_sweep([7.0, 16.0], staggers, angles, SETTINGS)
    assert len(rows) == 2 * 3 * 3 and all(not r.error for r in rows)
    for r in rows:
        want, _ = dubins_length(r.stagger, r.width, math.pi + r.angle, RMIN)
        assert r.dubins == pytest.approx(want, rel=1e-12)
        assert r.ratio == pytest.approx(r.length / r.dubins, rel=1e-15) and r.ratio >= 1.0
        assert 0.0 < r.rate_fraction <= 1.0 + 1e-9
        assert r.rate_fraction == pytest.approx(r.peak_rate / LIMITS.max_rate, rel=1e-15)
        assert not r.loop and r.violations == ()
    # The aligned pose is the width turn, unchanged.
    aligned = [r for r in rows if r.stagger == 0.0 and r.angle == 0.0]
    for r in aligned:
        turn = plan_turn(TurnRequest('auto', r.width, RMIN, SPEED, vehicle=VEHICLE_II,
                                     limits=LIMITS))
        assert r.length == turn.length and r.family == turn.family
    verdict = summarise_poses(rows)
    assert verdict['poses'] == 18 and verdict['refused'] == 0
    assert verdict['worst_ratio'] == max(r.ratio for r in rows)


def test_cli_sweeps_a_stagger_and_an_angle(capsys, tmp_path):
    out = tmp_path / 'poses.csv'
    assert main(['sweep', '--widths', '8:12:4', '--stagger', '-3', '3', '3', '--angle-deg',
                 '-20', '20', '2', '--max-angle', '0.6', '--max-rate', '1', '--json',
                 '--csv', str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = data['rows']
    assert len(rows) == 2 * 3 * 2
    assert sorted({r['stagger'] for r in rows}) == [-3.0, 0.0, 3.0]
    assert sorted({round(math.degrees(r['angle']), 9) for r in rows}) == [-20.0, 20.0]
    for r in rows:
        assert r['ratio'] == pytest.approx(r['length'] / r['dubins'])
        assert 0.0 < r['rate_fraction'] <= 1.0 and r['family'].startswith('pose-')
    assert data['summary']['refused'] == 0
    table = np.genfromtxt(out, delimiter=',', names=True, dtype=None, encoding='utf-8')
    assert len(table) == 12 and np.allclose(table['ratio'], [r['ratio'] for r in rows])
    assert main(['sweep', '--widths', '16:16:1', '--angle-deg', '0', '10', '3']) == 0
    text = capsys.readouterr().out
    assert 'L/Dubins' in text and text.count('| 16.00 |') == 3


@pytest.mark.parametrize('argv, message', [
    (['--stagger', '0', '1', '0'], '1 <= N'),
    (['--stagger', '0', 'x', '2'], 'A B N'),
    (['--angle-deg', '0', '5', '1'], 'N = 1 needs A == B'),
    (['--angle-deg', '0', '0', '1', '--plot', 'x.png'], '--plot'),
])
def test_cli_refuses_a_bad_pose_sweep(capsys, argv, message):
    assert main(['sweep', '--widths', '16:16:1'] + argv) == 2
    assert message in capsys.readouterr().err
