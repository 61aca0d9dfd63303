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

"""Geometry invariants of every turn, as property tests over Rmin, width, speed, side."""

import json
import math

from hypothesis import assume, given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core import width
from headland_turns.core.curves import arc, Segment, straight
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import Vehicle, wheel_angles
from headland_turns.core.limits import CurvatureBounds
from headland_turns.core.turn import Candidate, chain, mirror_half, Turn, TurnInfo

RMIN = st.floats(1.5, 15.0)
SPEED = st.floats(0.2, 8.0)
SIDE = st.sampled_from(['left', 'right'])
#: Widths as a fraction of each turn's feasible range.
FRACTION = st.floats(0.02, 0.98)


def _width(kind, rmin, fraction):
    if kind in ('u',):
        return width.u_turn_min_width(rmin) * (1.0 + 3.0 * fraction)
    if kind == 'classic-u':
        return 2.0 * rmin * (1.0 + 3.0 * fraction)
    return 2.0 * rmin * fraction  # omega and classic-omega: 0 < W < 2 Rmin


KINDS = st.sampled_from(['u', 'omega', 'classic-u', 'classic-omega'])


def _turn(kind, rmin, fraction, speed, side):
    return plan_turn(TurnRequest(kind, _width(kind, rmin, fraction), rmin, speed, side))


@settings(max_examples=60, deadline=None)
@given(kind=KINDS, rmin=RMIN, fraction=FRACTION, speed=SPEED, side=SIDE)
def test_end_pose_lies_exactly_on_the_next_pass(kind, rmin, fraction, speed, side):
    w = _width(kind, rmin, fraction)
    turn = _turn(kind, rmin, fraction, speed, side)
    x, y, heading = turn.end_pose
    sign = 1.0 if side == 'left' else -1.0
    assert abs(x) < 1e-9
    assert abs(y - sign * w) < 1e-9
    # Heading pi turned left (U) or after a loop (Omega): the reverse direction.
    assert abs(math.remainder(heading - math.pi, 2 * math.pi)) < 1e-9
    # The evaluated end agrees with the chained joints.
    e = turn.at_s(np.array([turn.length]))
    assert abs(e.x[0] - x) < 1e-9 and abs(e.y[0] - y) < 1e-9


def _jumps_at_joints(turn):
    eps = 1e-9
    j = turn.joints
    before, after = turn.at_s(j - eps), turn.at_s(j + eps)
    return (np.abs(after.kappa - before.kappa), np.abs(after.dkappa_ds - before.dkappa_ds),
            np.abs(after.heading - before.heading))


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(['u', 'omega']), rmin=RMIN, fraction=FRACTION, speed=SPEED,
       side=SIDE)
def test_modified_turns_have_continuous_curvature_and_rate(kind, rmin, fraction, speed, side):
    turn = _turn(kind, rmin, fraction, speed, side)
    dk, ddk, dh = _jumps_at_joints(turn)
    assert dk.max() < 1e-8 / rmin
    assert ddk.max() < 1e-6 / rmin ** 2
    assert dh.max() < 1e-8


@settings(max_examples=30, deadline=None)
@given(kind=st.sampled_from(['classic-u', 'classic-omega']), rmin=RMIN, fraction=FRACTION,
       speed=SPEED, side=SIDE)
def test_classical_turns_jump_in_curvature_at_joints(kind, rmin, fraction, speed, side):
    turn = _turn(kind, rmin, fraction, speed, side)
    dk, _, dh = _jumps_at_joints(turn)
    # Two joints jump: straight to arc by 1/Rmin (U), arc to reversed arc by
    # 2/Rmin (Omega).  The joint at H only splits a straight or an arc.
    expected = 1.0 / rmin if kind == 'classic-u' else 2.0 / rmin
    jumps = np.sort(dk)
    assert jumps[-2:] == pytest.approx([expected, expected], rel=1e-9)
    assert np.all(jumps[:-2] < 1e-12)
    assert dh.max() < 1e-8  # the path itself is still C1


@settings(max_examples=30, deadline=None)
@given(kind=KINDS, rmin=RMIN, fraction=FRACTION, speed=SPEED, side=SIDE,
       model=st.sampled_from(['I', 'II']))
def test_every_wheel_angle_is_zero_on_straights(kind, rmin, fraction, speed, side, model):
    turn = _turn(kind, rmin, fraction, speed, side)
    vehicle = Vehicle(model, 0.65, 0.8 if model == 'II' else 0.0, 1.65, 0.8)
    starts = turn.segment_starts
    straights = [(a, b) for seg, a, b in zip(turn.segments, starts[:-1], starts[1:])
                 if seg.k1 == 0.0 and seg.k2 == 0.0]
    assume(straights)
    s = np.concatenate([np.linspace(a, b, 11)[1:-1] for a, b in straights])
    assert np.all(wheel_angles(vehicle, turn.at_s(s).kappa) == 0.0)


@settings(max_examples=40, deadline=None)
@given(kind=KINDS, rmin=RMIN, fraction=FRACTION, speed=SPEED)
def test_right_turn_is_the_mirror_image_of_the_left(kind, rmin, fraction, speed):
    left = _turn(kind, rmin, fraction, speed, 'left')
    right = _turn(kind, rmin, fraction, speed, 'right')
    s = np.linspace(0.0, left.length, 101)
    a, b = left.at_s(s), right.at_s(s)
    assert right.length == left.length
    assert np.allclose(b.x, a.x, atol=1e-12) and np.allclose(b.y, -a.y, atol=1e-12)
    assert np.allclose(b.heading, -a.heading, atol=1e-12)
    assert np.allclose(b.kappa, -a.kappa, atol=1e-15)
    vehicle = Vehicle('II', 0.65, 0.8, 1.65, 0.8)
    wa, wb = wheel_angles(vehicle, a.kappa), wheel_angles(vehicle, b.kappa)
    # Left and right wheels swap, with the angle's sign flipped.
    assert np.allclose(wb[:, [1, 0, 3, 2]], -wa, atol=1e-15)


@settings(max_examples=30, deadline=None)
@given(kind=KINDS, rmin=RMIN, fraction=FRACTION, speed=SPEED, side=SIDE)
def test_characteristic_points_and_depth_are_consistent(kind, rmin, fraction, speed, side):
    turn = _turn(kind, rmin, fraction, speed, side)
    dense = turn.at_s(np.linspace(0.0, turn.length, 4001))
    depth = turn.headland_depth
    assert dense.x.max() <= depth + 1e-9
    assert dense.x.max() > depth - 1e-4 * rmin
    hx, _, hh = turn.point('H')
    assert abs(abs(hh) - math.pi / 2) < 1e-9  # the apex turns across the headland
    assert hx == pytest.approx(depth, abs=1e-9)
    assert turn.point('P0') == pytest.approx((0.0, 0.0, 0.0), abs=1e-15)
    assert turn.point('E') == pytest.approx(turn.end_pose, abs=1e-12)


# --- chaining segments --------------------------------------------------------------

#: Chains of straights, arcs (k2 None: k2 = k1) and transitions, some empty.
SEGMENTS = st.lists(
    st.tuples(st.one_of(st.just(0.0), st.floats(1e-3, 8.0)), st.floats(-1.0, 1.0),
              st.one_of(st.just(None), st.floats(-1.0, 1.0))),
    min_size=1, max_size=6).map(
        lambda specs: tuple(Segment(L, k1, k1 if k2 is None else k2) for L, k1, k2 in specs))


def test_an_empty_chain_stays_at_the_origin():
    joints = chain(())
    assert (joints.s, joints.heading, joints.x, joints.y) == ((0.0,),) * 4
    assert joints.end == (0.0, 0.0, 0.0)


def test_a_quarter_circle_then_a_straight_ends_where_geometry_says():
    r = 3.25
    joints = chain((arc(math.pi * r / 2, 1.0 / r), straight(2.0)))
    assert joints.s == pytest.approx((0.0, math.pi * r / 2, math.pi * r / 2 + 2.0), abs=1e-15)
    assert joints.end == pytest.approx((r, r + 2.0, math.pi / 2), abs=1e-14)
    assert joints.x[1] == pytest.approx(r, abs=1e-15)


@settings(max_examples=60, deadline=None)
@given(segments=SEGMENTS)
def test_chain_joints_are_where_the_sampled_turn_passes(segments):
    assume(sum(seg.length for seg in segments) > 0.0)
    kept = tuple(seg for seg in segments if seg.length > 0.0)
    joints = chain(kept)
    turn = Turn('chain', segments, {}, 1.0)
    # The turn's own joints are the chain's, bit for bit.
    assert turn.segment_starts.tolist() == list(joints.s)
    assert turn.end_pose == tuple(float(v) for v in joints.end)
    # And the samples, evaluated segment by segment, pass through them.
    smp = turn.at_s(np.array(joints.s))
    assert np.allclose(smp.x, joints.x, atol=1e-12) and np.allclose(smp.y, joints.y, atol=1e-12)
    assert np.allclose(smp.heading, joints.heading, atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(segments=SEGMENTS)
def test_reflected_joints_of_a_symmetric_turn_match_chaining_it_whole(segments):
    half = tuple(seg for seg in segments if seg.length > 0.0)
    assume(half)
    whole = mirror_half(half)
    symmetric = Turn('mirrored', whole, {}, 1.0, symmetric=True)
    driven = chain(whole)
    assert symmetric.segment_starts == pytest.approx(driven.s, rel=1e-15, abs=1e-15)
    assert symmetric.end_pose == pytest.approx(driven.end, abs=1e-11)


@settings(max_examples=40, deadline=None)
@given(segments=SEGMENTS, speed=SPEED)
def test_a_turn_built_from_its_half_is_the_symmetric_turn_and_mirrors_exactly(segments, speed):
    half = tuple(seg for seg in segments if seg.length > 0.0)
    assume(half)
    symmetric = Turn('mirrored', mirror_half(half), {}, speed, symmetric=True)
    built = Turn.from_half('mirrored', segments, {}, speed)
    # The same turn, bit for bit: from_half only skips checking its own mirror.
    assert built == symmetric and built.end_pose == symmetric.end_pose
    assert built.segment_starts.tolist() == symmetric.segment_starts.tolist()
    # The mirror negates y and heading; chaining the mirrored segments gives the
    # same joints to rounding (cos(-x) is taken as sin(pi/2 - x) there).
    mirrored = built.mirrored()
    driven = Turn('driven', tuple(seg.mirrored() for seg in symmetric.segments), {}, speed)
    assert mirrored.segments == driven.segments
    assert mirrored.end_pose == pytest.approx(driven.end_pose, rel=0.0, abs=1e-12)
    s = np.linspace(0.0, built.length, 7)
    a, b = mirrored.at_s(s), driven.at_s(s)
    assert np.allclose(a.x, b.x, atol=1e-12) and np.allclose(a.y, b.y, atol=1e-12)
    assert np.array_equal(a.y, -built.at_s(s).y) and np.array_equal(a.x, built.at_s(s).x)


# --- what a turn reports ------------------------------------------------------------

@settings(max_examples=30, deadline=None)
@given(kind=KINDS, rmin=RMIN, fraction=FRACTION, speed=SPEED, side=SIDE)
def test_each_paper_turn_reports_what_was_solved_for_it(kind, rmin, fraction, speed, side):
    w = _width(kind, rmin, fraction)
    turn = _turn(kind, rmin, fraction, speed, side)
    expected = {'u': lambda: {'l3': width.u_turn_l3(w, rmin), 'rmin': rmin},
                'omega': lambda: {'theta': width.omega_theta(w, rmin), 'rmin': rmin},
                'classic-u': lambda: {'rmin': rmin},
                'classic-omega': lambda: {'alpha': math.acos((rmin + w / 2) / (2 * rmin)),
                                          'rmin': rmin}}
    assert turn.info.as_dict() == expected[kind]()
    assert turn.info.family is None and turn.family == kind
    assert turn.mirrored().info == turn.info


def test_turn_info_publishes_only_what_applies_in_the_event_format():
    assert TurnInfo().as_dict() == {}
    bounds = CurvatureBounds(0.3, 0.4, 'max steering angle', 'max steering rate')
    info = TurnInfo(l3=2.5, kappa_peak=0.3, bounds=bounds, family='u-arc',
                    candidates=(Candidate('u-arc', 20.0, 9.0), Candidate('dip', 21.0, 8.5)))
    published = info.as_dict()
    assert list(published) == ['l3', 'kappa_peak', 'kappa_max', 'sigma', 'kappa_source',
                               'sigma_source', 'candidates', 'family']
    assert published == {
        'l3': 2.5, 'kappa_peak': 0.3, 'kappa_max': 0.3, 'sigma': 0.4,
        'kappa_source': 'max steering angle', 'sigma_source': 'max steering rate',
        'candidates': {'u-arc': {'length': 20.0, 'depth': 9.0},
                       'dip': {'length': 21.0, 'depth': 8.5}},
        'family': 'u-arc'}
    assert json.loads(json.dumps(published)) == published
    # A family's turn without the planner's choice around it: the family only.
    lobe = TurnInfo(phi=0.5, family='omega-lobe')
    assert lobe.as_dict() == {'phi': 0.5, 'family': 'omega-lobe'}


@settings(max_examples=40, deadline=None)
@given(kind=KINDS, rmin=RMIN, fraction=FRACTION, speed=SPEED, side=SIDE,
       u=st.floats(-0.1, 1.1))
def test_curvature_at_one_point_is_the_sampled_curvature(kind, rmin, fraction, speed, side, u):
    turn = _turn(kind, rmin, fraction, speed, side)
    # Anywhere, joints included (the stream's ticks land on them), and clipped outside.
    for s in (u * turn.length, *turn.segment_starts):
        smp = turn.at_s([s])
        assert turn.curvature_at(s) == (float(smp.kappa[0]), float(smp.dkappa_ds[0]))
