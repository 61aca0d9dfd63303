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

"""The pose-to-pose planner (issue 13): random next-pass poses, every property checked."""

from dataclasses import replace
import json
import math
import re

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from dubins_support import dubins_length
from headland_turns.core.limits import (
    curvature_bounds, limit_violations, peak_curvature, SteeringLimits)
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.pose_turn import (
    CropEdge, edge_through, Elementary, extreme_points, loops, plan_pose_turn)
from headland_turns.core.steering import Vehicle
from headland_turns.tools.sweep import self_intersects
from headland_turns.core.turn import chain
from paper import RMIN, SPEED

LIMITS = SteeringLimits(0.6, 1.0)
LIMITED = TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=Vehicle(), limits=LIMITS)
FREE = TurnRequest('auto', 16.0, RMIN, SPEED)
STAGGERS = st.floats(-2.0 * RMIN, 2.0 * RMIN)
WIDTHS = st.floats(0.5, 40.0)
ANGLES = st.floats(-math.pi / 4, math.pi / 4)
SIDES = st.sampled_from([1.0, -1.0])
#: What a refusal of a goal in the stated range may say.
REFUSALS = ('start out of the crop', 'crosses the crop edge')


def check_turn(turn, goal, request):
    """Assert every property issue 13 asks of a pose-to-pose turn."""
    x, y, yaw = goal
    ex, ey, eh = turn.end_pose
    assert abs(ex - x) <= 1e-9 and abs(ey - y) <= 1e-9
    assert abs(math.remainder(eh - yaw, 2.0 * math.pi)) <= 1e-9
    # Forward: positive speed, every piece of positive length, s never decreasing
    # (an aligned Omega lobe's arc can be 4e-16 m, its mirror's joint the same s).
    assert turn.speed > 0.0 and all(seg.length > 0.0 for seg in turn.segments)
    assert np.all(np.diff(turn.segment_starts) >= 0.0)
    segs = turn.segments
    # Curvature continuous: zero on both passes, equal at every joint.
    assert segs[0].k1 == 0.0 and segs[-1].k2 == 0.0
    assert all(a.k2 == b.k1 for a, b in zip(segs[:-1], segs[1:]))
    # Curvature rate continuous: every piece's rate vanishes at its ends.
    sigma = curvature_bounds(request.rmin, request.speed, request.vehicle, request.limits).sigma
    for seg in segs:
        ends = seg.dkappa_dl(np.array([0.0, seg.length]))
        assert np.all(np.abs(ends) <= 1e-12 * sigma)
    # Within the curvature bound and, exactly, the steering limits (auto's turns
    # go past the conservative sigma to the limit itself: peak_wheel_rate decides).
    bounds = curvature_bounds(request.rmin, request.speed, request.vehicle, request.limits)
    assert peak_curvature(segs) <= bounds.kappa_max * (1.0 + 1e-9)
    assert limit_violations(turn, request.rmin, request.vehicle, request.limits) == ()
    if request.limits is None:
        assert limit_violations(turn, request.rmin, Vehicle(), None) == ()
    # Never across the crop edge: a dense sampling, every point on the headland side.
    n = max(2, math.ceil(turn.length / 0.01) + 1)
    smp = turn.at_s(np.linspace(0.0, turn.length, n))
    assert np.all(np.diff(smp.s) > 0.0)
    side = edge_through(x, y).side(smp.x, smp.y)
    assert float(np.min(side)) >= -1e-9


def plan_or_refusal(request, goal):
    """Plan the goal; return the turn, or None after checking the refusal's reason."""
    try:
        return plan_pose_turn(request, *goal)
    except ValueError as exc:
        assert any(r in str(exc) for r in REFUSALS), str(exc)
        return None


@pytest.mark.parametrize('request_', [LIMITED, FREE], ids=['paper limits', 'no limits'])
@settings(max_examples=60, deadline=None)
@given(STAGGERS, WIDTHS, ANGLES, SIDES)
def test_random_goals_are_planned_exactly_or_refused_with_a_reason(request_, stagger, width,
                                                                   angle, side):
    goal = (stagger, side * width, math.pi + angle)
    turn = plan_or_refusal(request_, goal)
    if turn is not None:
        check_turn(turn, goal, request_)


@settings(max_examples=60, deadline=None)
@given(st.floats(-1.0 * RMIN, 1.0 * RMIN), st.floats(7.0, 40.0), st.floats(-0.5, 0.5),
       SIDES)
def test_ordinary_headlands_are_always_planned(stagger, width, angle, side):
    # A headland edge at most ~25 deg off the pass normal, next pass heading
    # into the crop, W >= 7 m: a turn always exists and must be found (from 7
    # to 10 m the sharp words alone refused about 1 % of such goals; the
    # gentle LSR/RSL, the dip whenever LSL needs a negative straight and the
    # free three-turn solve close that).
    goal = (stagger, side * width, math.pi + angle)
    if edge_through(goal[0], goal[1]).side(
            goal[0] + math.cos(goal[2]), goal[1] + math.sin(goal[2])) > 0.0:
        return  # the pass heads out of the crop: refused, and rightly
    for request in (LIMITED, FREE):
        check_turn(plan_pose_turn(request, *goal), goal, request)


@pytest.mark.parametrize('goal', [(-0.8125, 7.0, math.pi - 0.375), (0.0, 7.0, math.pi - 0.375),
                                  (6.5, 4.0, math.pi - math.radians(22.5)),
                                  (-3.25, 4.0, math.pi + math.pi / 4)])
def test_the_goals_the_sharp_words_refused_are_planned_near_dubins(goal):
    # Where LSR/RSL's straight would be negative or the shortest three-turn
    # word has a slight turn at one end: refused, or 1.3 to 3 times Dubins, before.
    shortest, _ = dubins_length(*goal, RMIN)
    turn = plan_pose_turn(LIMITED, *goal)
    check_turn(turn, goal, LIMITED)
    assert not loops(turn) and turn.length <= 1.25 * shortest


@pytest.mark.parametrize('width', [0.5, 2.0, 6.5, 7.0, 10.0, 12.0, 16.0, 40.0])
@pytest.mark.parametrize('request_', [LIMITED, FREE])
@pytest.mark.parametrize('side', [1.0, -1.0])
def test_the_aligned_goal_is_plan_turns_turn_bit_for_bit(width, request_, side):
    turn = plan_pose_turn(request_, 0.0, side * width, math.pi)
    same = plan_turn(replace(request_, width=width, side='left' if side > 0 else 'right'))
    assert turn.kind == same.kind and turn.segments == same.segments
    assert turn.points == same.points and turn.end_pose == same.end_pose
    assert turn.info == same.info and turn.symmetric == same.symmetric


@pytest.mark.parametrize('width', [7.0, 9.5, 12.0])
def test_working_widths_of_7_to_12_m_never_loop_into_the_field(width):
    # Fields2Cover's DubinsCC loops into the field here; the turn must not.
    for stagger in (-RMIN, 1e-6, RMIN):
        goal = (stagger, width, math.pi)
        for request in (LIMITED, FREE):
            turn = plan_pose_turn(request, *goal)
            check_turn(turn, goal, request)
            # Loop-free (an L r L, a slight right between two lefts, is no loop).
            smp = turn.sample_spacing(0.01)
            assert not self_intersects(smp.x, smp.y) and not loops(turn)


def test_the_length_is_close_to_dubins_and_never_below():
    # The paper's own sharpness (no limits) has transitions of pi Rmin / 2:
    # its turns are longer (1.24 times Dubins at W = 16 m aligned, 1.88 for
    # the goal behind the pass end heading up-left, where Dubins is LSR).
    for goal in [(3.0, 10.0, math.pi + 0.3), (-4.0, 7.0, math.pi - 0.6), (1e-9, 16.0, math.pi),
                 (2.0, -5.0, math.pi + 0.2)]:
        shortest, _ = dubins_length(*goal, RMIN)
        for request, worst in ((LIMITED, 1.2), (FREE, 1.9)):
            turn = plan_pose_turn(request, *goal)
            assert shortest * (1 - 1e-9) <= turn.length <= worst * shortest


def test_a_goal_near_the_aligned_one_is_continuous_with_it():
    # The aligned goal is auto's, whose transitions are sized by each
    # candidate's exact peak wheel rate; the pose words' rises and falls go to
    # the limit too (elementary_sigma), so a goal 1e-7 m off the aligned one
    # is as long (within auto's aim 5e-6 below the limit; it was 0.9 % longer
    # at the conservative sigma: 20.7955 m against 20.6063 m).
    aligned = plan_pose_turn(LIMITED, 0.0, 16.0, math.pi)
    near = plan_pose_turn(LIMITED, 1e-7, 16.0, math.pi)
    assert abs(near.length - aligned.length) <= 1e-5 * aligned.length
    # Without limits the free three-turn solve finds an L r L (a slight right
    # of 0.18 rad between two lefts) 3.9 mm shorter than the aligned u-arc
    # (24.4826 against 24.4865 m): the aligned goal keeps plan_turn's turn.
    aligned = plan_pose_turn(FREE, 0.0, 16.0, math.pi)
    near = plan_pose_turn(FREE, 1e-7, 16.0, math.pi)
    assert aligned.length - 5e-3 <= near.length <= aligned.length + 1e-5


@pytest.mark.parametrize('goal, reason', [
    ((0.0, 16.0, math.pi / 2), 'pi +- 45 deg'),
    ((0.0, 16.0, 0.0), 'pi +- 45 deg'),
    ((0.0, 1e-4, math.pi), 'at least'),
    ((5.0, 0.0, math.pi), 'one side'),
    ((0.0, 200.0, math.pi), '50 Rmin'),
    ((-5.0, 2.0, math.pi - 0.5), 'out of the crop'),
    ((math.nan, 2.0, math.pi), 'finite'),
])
def test_unreachable_goals_are_refused_with_the_reason(goal, reason):
    with pytest.raises(ValueError, match=re.escape(reason)):
        plan_pose_turn(LIMITED, *goal)


def test_a_depth_limit_refuses_every_candidate_with_their_depths():
    with pytest.raises(ValueError, match='headland depth'):
        plan_pose_turn(replace(LIMITED, max_depth=1.0), 3.0, 10.0, math.pi + 0.3)


def test_a_field_boundary_edge_is_kept():
    # A crop edge further out than the default one: the turn keeps behind it.
    edge = CropEdge(-2.0, 0.0, -2.0, 1.0)
    turn = plan_pose_turn(LIMITED, 2.0, 10.0, math.pi, edge=edge)
    assert turn.x_range()[0] >= -2.0 - 1e-9
    smp = turn.at_s(np.linspace(0.0, turn.length, 4001))
    assert float(np.min(edge.side(smp.x, smp.y))) >= -1e-9


def test_a_named_turn_type_is_refused():
    with pytest.raises(ValueError, match="type 'auto'"):
        plan_pose_turn(replace(LIMITED, kind='u'), 3.0, 10.0, math.pi)


@pytest.mark.parametrize('limits', [None, LIMITS])
def test_elementary_turns_end_where_their_segments_do(limits):
    el = Elementary.of(curvature_bounds(RMIN, SPEED, Vehicle(), limits))
    for d in (1e-3, 0.2, el.d_lim * 0.999, el.d_lim, 2.0, 4.0, 6.2):
        for sign in (1.0, -1.0):
            joints = chain(el.segments(sign * d))
            assert abs(el.end(sign * d) - complex(joints.x[-1], joints.y[-1])) < 1e-12
            assert joints.heading[-1] == pytest.approx(sign * d, abs=1e-14)
            assert float(el.length(sign * d)) == pytest.approx(joints.s[-1], rel=1e-14)
            z, dz = el.end_and_slope(sign * d)
            h = 1e-6
            fd = (el.end(sign * d + h) - el.end(sign * d - h)) / (2 * h)
            if abs(d - el.d_lim) > 1e-5:
                assert abs(dz - fd) < 1e-6 * (1.0 + abs(dz))


def test_extreme_points_find_the_headland_depth():
    turn = plan_pose_turn(LIMITED, 3.0, 10.0, math.pi + 0.3)
    x = turn.at_s(extreme_points(turn, 0.5 * math.pi)).x
    assert float(np.max(x)) == pytest.approx(turn.headland_depth, abs=1e-9)


@pytest.mark.parametrize('goal', [(1.0, 6.75, math.pi), (1.75, 8.0, math.pi),
                                  (-2.0, 9.0, math.pi + 0.4), (2.0, -9.0, math.pi + 0.4)])
def test_where_lsl_needs_a_negative_straight_the_dip_word_turns(goal):
    # Just above the tightest semicircle a stagger leaves LSL a negative
    # straight; Dubins-style words alone would loop (LRL) into the field here.
    for request in (LIMITED, FREE):
        if request is FREE and goal[1] < 7.0:
            continue  # below the paper sharpness's tightest semicircle (6.87 m)
        turn = plan_pose_turn(request, *goal)
        check_turn(turn, goal, request)
        assert turn.family in ('pose-LDL', 'pose-RDR', 'pose-LSL', 'pose-RSR')


def test_cli_plans_to_a_pose_as_json_and_csv(capsys, tmp_path):
    from headland_turns.tools.cli import main
    out = tmp_path / 'turn.csv'
    assert main(['plan', '--turn', 'auto', '--to', '3', '10', '3.44', '--width', '5',
                 '--side', 'right', '--json', '--csv', str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data['turn'].startswith('auto:pose-') and data['inputs']['to'] == [3.0, 10.0, 3.44]
    assert data['end_pose'][:2] == pytest.approx([3.0, 10.0], abs=1e-9)
    assert data['end_pose'][2] == pytest.approx(3.44, abs=1e-9)
    rows = np.genfromtxt(out, delimiter=',', names=True)
    assert np.all(np.diff(rows['s']) >= 0.0) and rows['x'][0] == 0.0


def test_cli_to_the_aligned_pose_is_the_width_turn(capsys):
    from headland_turns.tools.cli import main
    assert main(['plan', '--turn', 'auto', '--width', '16', '--json']) == 0
    by_width = json.loads(capsys.readouterr().out)
    assert main(['plan', '--turn', 'auto', '--to', '0', '16', repr(math.pi), '--json']) == 0
    by_pose = json.loads(capsys.readouterr().out)
    by_pose['inputs'].pop('to')
    assert by_pose == by_width


@pytest.mark.parametrize('argv, message', [
    (['--to', '3', '10', '3.44'], "--turn auto"),
    (['--turn', 'auto', '--to', '0', '16', '1.0'], 'pi +- 45 deg'),
])
def test_cli_refuses_a_bad_pose_with_exit_2(capsys, argv, message):
    from headland_turns.tools.cli import main
    assert main(['plan'] + argv) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize('goal', [(0.0, 2.0, 0.75 * math.pi), (0.0, 0.5, 0.875 * math.pi)])
def test_a_loop_free_candidate_wins_over_a_shorter_loop(goal):
    # The shortest word here (LRL) crosses itself; a longer RLR does not.
    turn = plan_pose_turn(LIMITED, *goal)
    smp = turn.sample_spacing(0.01)
    assert not self_intersects(smp.x, smp.y) and not loops(turn)
    assert turn.info.candidates[0].family == 'LRL' and turn.family == 'pose-RLR'
    assert turn.length > turn.info.candidates[0].length


def test_the_loop_test_agrees_with_the_sweeps():
    for goal in [(0.0, 0.5, 0.75 * math.pi), (3.0, 10.0, math.pi + 0.3), (1e-9, 0.5, math.pi)]:
        turn = plan_pose_turn(LIMITED, *goal)
        smp = turn.sample_spacing(0.01)
        assert loops(turn) == self_intersects(smp.x, smp.y)


@pytest.mark.parametrize('stagger', [-1.0, -0.5, 0.5, 1.0])
def test_a_headland_edge_nearly_along_the_passes_is_planned_with_a_gentler_turn(stagger):
    # W = 0.5 m, the next pass 0.5 to 1 Rmin ahead or behind: the crop edge
    # runs 9 to 17 deg off the passes and every sharp word crossed it (the
    # shortest, an RLR, by 0.2 to 0.35 m): refused before.  One turn of the
    # RLR gentler (solve_ccc_edge) keeps off it at 1.06 times Dubins (a
    # search over chains of transitions at the limit found 1.055 at best).
    goal = (stagger * RMIN, 0.5, math.pi)
    for request, worst in ((LIMITED, 1.07), (FREE, 1.35)):
        turn = plan_pose_turn(request, *goal)
        check_turn(turn, goal, request)
        assert not loops(turn)
        assert turn.length <= worst * dubins_length(*goal, RMIN)[0]


def test_the_pose_words_rise_to_the_steering_rate_limit_itself():
    # elementary_sigma: the rises 0 -> kappa_max peak at the limit (1 rad/s),
    # not at the conservative sigma's 0.82 of it, and never above it.
    from headland_turns.core.limits import peak_wheel_rate
    for goal in [(3.0, 10.0, math.pi + 0.3), (-4.0, 7.0, math.pi - 0.6)]:
        turn = plan_pose_turn(LIMITED, *goal)
        rate = peak_wheel_rate(turn, LIMITED.vehicle)[0]
        assert 1.0 - 1e-6 <= rate <= 1.0 + 1e-9


def test_the_series_and_the_plain_dip_end_agree_with_the_quadrature_and_the_segments():
    from headland_turns.core import pose_turn as pt
    from headland_turns.core.curves import GAUSS_WEIGHTS
    for a in np.linspace(1e-6, 3.0, 301):
        terms = np.exp(1j * (0.5 * a) * pt._G) * GAUSS_WEIGHTS
        f, df = pt._unit_rise(float(a))
        assert abs(f - terms.sum()) < 1e-14 and abs(df - 0.5j * (terms * pt._G).sum()) < 1e-14
    for request in (LIMITED, FREE):
        el = Elementary.of(curvature_bounds(RMIN, SPEED, request.vehicle, request.limits))
        for d1, kd, d2 in [(1.0, 0.1, 2.0), (0.3, 0.05, 2.5), (1.5, 0.25, 1.6), (0.2, 0.0, 0.4)]:
            end = chain(pt.dip_segments('LDL', d1, kd, d2, el))
            assert abs(complex(end.x[-1], end.y[-1]) - pt._dip_end(d1, kd, d2, el)) < 1e-14


def test_the_pruned_loop_test_agrees_with_every_pair_of_pieces():
    # loops() samples only turns with parts within reach of each other and
    # tests only pairs of pieces whose headings differ by nearly pi: on the
    # candidates of goals that loop and that do not, every pair must agree.
    from headland_turns.core import pose_turn as pt
    bounds, el = pt.elementary_turns(RMIN, SPEED, Vehicle(), LIMITS)
    verdicts = []
    for goal in [(0.0, 2.0, 0.75 * math.pi), (0.0, 0.5, 0.875 * math.pi),
                 (3.0, 10.0, math.pi + 0.3), (1.625, 2.0, math.pi), (-6.5, 4.0, 1.25 * math.pi)]:
        for path in list(pt.candidates(complex(goal[0], goal[1]), goal[2], el))[:3]:
            segs, joints = pt._chain_of(path, el)
            turn = pt._turn(path, segs, joints, SPEED, bounds, ())
            n = max(2, math.ceil(turn.length / pt.LOOP_SPACING) + 1)
            smp = turn.at_s(np.linspace(0.0, turn.length, n))
            i, j = np.triu_indices(n - 1, 2)
            every = pt._pieces_cross(smp.x + 1j * smp.y, i, j)
            assert pt.loops(turn, joints) == pt.loops(turn) == every
            verdicts.append(every)
    assert any(verdicts) and not all(verdicts)


@pytest.mark.parametrize('limits', [LIMITS, None], ids=['paper limits', 'no limits'])
def test_the_lens_paired_ccc_crossings_are_every_pair_of_pieces(limits):
    # ccc_brackets solves only the pairs of pieces of the two middle-centre
    # curves that lie where both curves' rings overlap (_lens_pairs): on
    # goals near and far, of both sides and headings, every crossing that
    # all pairs of pieces have must be found, and no other.
    from headland_turns.core import pose_turn as pt
    _, el = pt.elementary_turns(RMIN, SPEED, Vehicle() if limits else None, limits)
    grid = el.ccc_grid
    rng = np.random.default_rng(13)
    found = 0
    for _ in range(150):
        side = rng.choice([-1.0, 1.0])
        goal = complex(rng.uniform(-2.0, 2.0) * RMIN, side * rng.uniform(0.3, 16.0))
        psi = math.pi + rng.uniform(-math.pi / 4, math.pi / 4)
        turn = complex(math.cos(psi), math.sin(psi))
        for w in (0, 1):
            a, b = grid.a[w], goal - turn * grid.back[w]
            da, db = np.diff(a)[:, None], np.diff(b)[None, :]
            r = b[None, :-1] - a[:-1, None]
            den = da.real * db.imag - da.imag * db.real
            with np.errstate(divide='ignore', invalid='ignore'):
                u = (r.real * db.imag - r.imag * db.real) / den
                v = (r.real * da.imag - r.imag * da.real) / den
            every = set(zip(*np.nonzero((den != 0.0) & (u >= 0.0) & (u <= 1.0)
                                        & (v >= 0.0) & (v <= 1.0))))
            ring_a, ring_b = grid.a_rings[w], grid.back_rings[w].moved(goal, turn)
            paired = {(i, j) for i, j, _, _ in
                      pt._polyline_crossings(grid, w, ring_a, ring_b, goal, turn)}
            assert paired == {(int(i), int(j)) for i, j in every}
            found += len(every)
    assert found > 50
