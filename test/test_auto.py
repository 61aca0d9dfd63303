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

"""The auto planner: every constraint of issue 3 on random machines, widths, sides, skips."""

from dataclasses import replace
import math

from hypothesis import assume, given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core import families as fam, width as width_solve
from headland_turns.core.analysis import dense_samples
from headland_turns.core.auto import max_auto_speed, plan_auto
from headland_turns.core.limits import (
    advise_speed, angle_curvature_limit, curvature_bounds, CurvatureBounds, limit_violations,
    peak_wheel_rate, SteeringLimits, within_bounds)
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import (
    max_rate_per_curvature_rate, Vehicle, wheel_angles, wheel_rates)
from headland_turns.core.turn import chain, Turn
from headland_turns.tools.sweep import self_intersects
from paper import RMIN, SPEED, VEHICLE_I, VEHICLE_II

PAPER_LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)

RMINS = st.floats(1.5, 15.0)
SPEEDS = st.floats(0.2, 8.0)
SIDES = st.sampled_from(['left', 'right'])
SKIPS = st.integers(1, 3)
# Model I's reference point is on its rear axle (LTR 0); model II's between the axles.
VEHICLES = st.tuples(st.sampled_from(['I', 'II']), st.floats(0.3, 3.0), st.floats(0.3, 3.0),
                     st.floats(0.8, 2.5), st.floats(0.8, 2.5)).map(
    lambda g: Vehicle(g[0], g[1], g[2] if g[0] == 'II' else None, g[3], g[4]))
LIMITS = st.one_of(st.none(), st.builds(
    SteeringLimits, st.one_of(st.none(), st.floats(0.15, 1.3)),
    st.one_of(st.none(), st.floats(0.03, 6.0))))
#: log10(W / Rmin): from W = 0.001 Rmin to the issue's 50 Rmin.
LOG_WIDTH = st.floats(-3.0, math.log10(50.0))


def _auto(width, rmin, speed, side='left', **options):
    """Plan the auto turn of a request made of these arguments."""
    return plan_auto(TurnRequest('auto', width, rmin, speed, side, **options))


def _candidate_families(turn):
    return {c.family for c in turn.info.candidates}


def _assert_drivable(turn, r):
    """Check every constraint of the issue on ``turn`` planned for request ``r``."""
    limits = r.limits or SteeringLimits()
    vehicle = r.vehicle or Vehicle()
    bounds = curvature_bounds(r.rmin, turn.speed, vehicle, limits)
    smp = dense_samples(turn)
    # Ends exactly on the next pass, heading back.
    x, y, heading = turn.end_pose
    sign = 1.0 if r.side == 'left' else -1.0
    assert abs(x) < 1e-9 and abs(y - sign * r.span) < 1e-9
    assert abs(math.remainder(heading - sign * math.pi, 2 * math.pi)) < 1e-9
    # Forward only: every step along the path goes the way the tractor faces.
    step = np.column_stack([np.diff(smp.x), np.diff(smp.y)])
    mid = 0.5 * (smp.heading[1:] + smp.heading[:-1])
    forward = step[:, 0] * np.cos(mid) + step[:, 1] * np.sin(mid)
    moved = np.hypot(step[:, 0], step[:, 1]) > 1e-12
    assert np.all(forward[moved] > 0.99 * np.hypot(step[moved, 0], step[moved, 1]))
    # In the headland: never behind the pass-end line (exact extremes and samples).
    assert turn.x_range()[0] >= -1e-9 and smp.x.min() >= -1e-9
    if r.max_depth is not None:
        assert turn.headland_depth <= r.max_depth * (1 + 1e-9)
    # Curvature within 1/Rmin and the angle limit.
    assert bounds.kappa_max <= 1.0 / r.rmin * (1 + 1e-15)
    assert np.abs(smp.kappa).max() <= bounds.kappa_max * (1 + 1e-9)
    angles = np.abs(wheel_angles(vehicle, smp.kappa))
    rates = np.abs(wheel_rates(vehicle, smp.kappa, smp.dkappa_ds * turn.speed))
    if limits.max_angle is not None:
        assert angles.max() <= limits.max_angle * (1 + 1e-9)
    if limits.max_rate is not None:
        assert rates.max() <= limits.max_rate * (1 + 1e-9)
    else:
        assert np.abs(smp.dkappa_ds).max() <= (1 + 1e-9) / r.rmin ** 2
    assert limit_violations(turn, r.rmin, vehicle, limits) == ()
    # Curvature and its rate continuous at every joint and onto both passes.
    j = turn.joints
    before, after = turn.at_s(j - 1e-10), turn.at_s(j + 1e-10)
    assert np.all(np.abs(after.kappa - before.kappa) < 1e-8 * bounds.kappa_max)
    assert np.all(np.abs(after.dkappa_ds - before.dkappa_ds) < 1e-6 * bounds.sigma)
    ends = turn.at_s(np.array([0.0, turn.length]))
    assert np.all(ends.kappa == 0.0) and np.all(np.abs(ends.dkappa_ds) < 1e-9 * bounds.sigma)


@settings(max_examples=120, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, vehicle=VEHICLES, limits=LIMITS, log_w=LOG_WIDTH,
       side=SIDES, skip=SKIPS)
def test_auto_turn_meets_every_constraint(rmin, speed, vehicle, limits, log_w, side, skip):
    r = TurnRequest('auto', rmin * 10 ** log_w / skip, rmin, speed, side, skip=skip,
                    vehicle=vehicle, limits=limits)
    turn = plan_turn(r)
    assert turn.kind == 'auto:' + turn.info.family
    assert turn.info.family in fam.FAMILIES
    assert turn.speed == speed
    _assert_drivable(turn, r)
    # No loop: the path never crosses itself.
    smp = turn.at_s(np.linspace(0.0, turn.length, 600))
    assert not self_intersects(smp.x, smp.y)


@settings(max_examples=40, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, limits=LIMITS, log_w=LOG_WIDTH, frac=st.floats(0.3, 1.5))
def test_depth_limit_is_honoured_or_refused_with_the_needed_depth(
        rmin, speed, limits, log_w, frac):
    w = rmin * 10 ** log_w
    free = _auto(w, rmin, speed, limits=limits)
    need = min(c.depth for c in free.info.candidates)
    limit = frac * need
    r = TurnRequest('auto', w, rmin, speed, max_depth=limit, limits=limits)
    if limit < need * (1 - 1e-9):
        with pytest.raises(ValueError, match='max headland depth') as err:
            plan_turn(r)
        assert f'{need:.6g} m' in str(err.value)
        assert f'{need - limit:.6g} m more than the limit' in str(err.value)
        # The depth the message names is enough.
        enough = TurnRequest('auto', w, rmin, speed, max_depth=need, limits=limits)
        _assert_drivable(plan_turn(enough), enough)
    else:
        turn = plan_turn(r)
        _assert_drivable(turn, r)
        # The shortest candidate within the depth: never longer than unlimited by choice.
        assert turn.length >= free.length * (1 - 1e-12)


def test_without_limits_auto_is_the_papers_u_turn_where_that_exists():
    for w in (12.0, 16.0, 40.0):
        auto = plan_turn(TurnRequest('auto', w, RMIN, SPEED))
        paper = plan_turn(TurnRequest('u', w, RMIN, SPEED))
        assert auto.kind == 'auto:u'
        assert auto.length == pytest.approx(paper.length, rel=1e-14)
        assert auto.info.l3 == pytest.approx(width_solve.u_turn_l3(w, RMIN), rel=1e-14)


@settings(max_examples=40, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, limits=LIMITS, log_w=LOG_WIDTH, side=SIDES)
def test_auto_is_never_longer_than_a_papers_turn_within_its_bounds(
        rmin, speed, limits, log_w, side):
    w = rmin * 10 ** log_w
    auto = plan_turn(TurnRequest('auto', w, rmin, speed, side, limits=limits))
    kinds = ['u'] if w >= width_solve.u_turn_min_width(rmin) else []
    kinds += ['omega'] if w < 2 * rmin else []
    bounds = curvature_bounds(rmin, speed, None, limits)
    for kind in kinds:
        paper = plan_turn(TurnRequest(kind, w, rmin, speed, side))
        # Under a rate limit the exact wheel rates decide; without one the
        # paper's own sharpness bounds every family's curvature rate.
        if limits is not None and limits.max_rate is not None:
            fits = limit_violations(paper, rmin, None, limits) == ()
        else:
            fits = within_bounds(paper.segments, bounds)
        if fits:
            assert auto.length <= paper.length * (1 + 1e-12)
            assert kind in _candidate_families(auto)
        else:
            assert kind not in _candidate_families(auto)


#: The shape numbers each family reports, besides the bounds, candidates and family.
SHAPE_FIELDS = {'u': {'l3', 'rmin'}, 'omega': {'theta', 'rmin'}, 'u-arc': {'l3', 'kappa_peak'},
                'dip': {'dip_ratio', 'kappa_peak', 'kappa_apex'}, 'semicircle': {'kappa_peak'},
                'omega-lobe': {'phi', 'kappa_lobe', 'kappa_peak'}}


@settings(max_examples=40, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, limits=LIMITS, log_w=LOG_WIDTH, side=SIDES)
def test_auto_info_names_the_family_its_bounds_and_every_candidate(
        rmin, speed, limits, log_w, side):
    w = rmin * 10 ** log_w
    turn = plan_turn(TurnRequest('auto', w, rmin, speed, side, limits=limits))
    info = turn.info
    assert turn.family == info.family and turn.kind == f'auto:{info.family}'
    # The bounds the chosen turn was built within: the machine's curvature,
    # and a curvature rate at least the conservative one (its exact peak).
    conservative = curvature_bounds(rmin, speed, None, limits)
    assert info.bounds == replace(conservative, sigma=info.bounds.sigma)
    assert info.bounds.sigma >= conservative.sigma * (1 - 1e-12)
    if limits is None or limits.max_rate is None:
        assert info.bounds.sigma == conservative.sigma
    # The candidates in the order tried, the chosen one among them and the shortest.
    families = [c.family for c in info.candidates]
    assert families == [f for f in fam.FAMILIES if f in families]
    chosen, = (c for c in info.candidates if c.family == info.family)
    assert chosen.length == pytest.approx(turn.length, rel=1e-15)
    assert chosen.depth == pytest.approx(turn.headland_depth, abs=1e-9 * w)
    assert min(c.length for c in info.candidates) >= turn.length * (1 - 1e-12)
    published = info.as_dict()
    assert set(published) == SHAPE_FIELDS[info.family] | {
        'kappa_max', 'sigma', 'kappa_source', 'sigma_source', 'candidates', 'family'}
    assert published['candidates'][info.family] == {'length': chosen.length,
                                                    'depth': chosen.depth}


def test_papers_omega_breaks_the_rate_limit_near_2_rmin_and_auto_does_not():
    r = TurnRequest('omega', 6.4, RMIN, SPEED, 'right', vehicle=VEHICLE_II,
                    limits=PAPER_LIMITS)
    with pytest.raises(ValueError, match=r'max steering rate: wheel \w+ needs [0-9.]+ rad/s'):
        plan_turn(r)
    paper = plan_turn(TurnRequest('omega', 6.4, RMIN, SPEED, 'right'))
    assert peak_wheel_rate(paper, VEHICLE_II)[0] > 3.0 * PAPER_LIMITS.max_rate
    auto = plan_turn(TurnRequest('auto', 6.4, RMIN, SPEED, 'right', vehicle=VEHICLE_II,
                                 limits=PAPER_LIMITS))
    _assert_drivable(auto, r)
    assert auto.info.family == 'omega-lobe'


def test_classical_turns_need_an_infinite_rate_and_are_refused_under_a_rate_limit():
    with pytest.raises(ValueError, match='infinite steering rate'):
        plan_turn(TurnRequest('classic-u', 16.0, RMIN, SPEED, limits=PAPER_LIMITS))
    # Without limits they are planned exactly as before.
    assert plan_turn(TurnRequest('classic-u', 16.0, RMIN, SPEED)).end_pose[1] == \
        pytest.approx(16.0, abs=1e-12)


def test_the_gap_between_the_papers_turns_is_covered():
    """6.5 to 11.93 m at Rmin 3.25 m: neither paper turn exists there, auto does."""
    for w in np.linspace(6.5, 11.93, 12):
        with pytest.raises(ValueError):
            plan_turn(TurnRequest('u', w, RMIN, SPEED))
        with pytest.raises(ValueError):
            plan_turn(TurnRequest('omega', w, RMIN, SPEED))
        r = TurnRequest('auto', w, RMIN, SPEED, vehicle=VEHICLE_II, limits=PAPER_LIMITS)
        _assert_drivable(plan_turn(r), r)


@settings(max_examples=30, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, limits=LIMITS, log_w=LOG_WIDTH)
def test_right_auto_turn_mirrors_the_left(rmin, speed, limits, log_w):
    w = rmin * 10 ** log_w
    left = _auto(w, rmin, speed, 'left', limits=limits)
    right = _auto(w, rmin, speed, 'right', limits=limits)
    s = np.linspace(0.0, left.length, 51)
    a, b = left.at_s(s), right.at_s(s)
    assert right.length == left.length and right.kind == left.kind
    assert right.info == left.info
    assert np.allclose(b.y, -a.y, atol=1e-12) and np.allclose(b.kappa, -a.kappa, atol=1e-15)


def test_skip_plans_the_turn_to_the_pass_k_widths_away():
    one = plan_turn(TurnRequest('auto', 9.0, RMIN, SPEED, limits=PAPER_LIMITS))
    three = plan_turn(TurnRequest('auto', 3.0, RMIN, SPEED, skip=3, limits=PAPER_LIMITS))
    assert three.end_pose == pytest.approx(one.end_pose, abs=1e-12)
    assert three.length == one.length
    u = plan_turn(TurnRequest('u', 8.0, RMIN, SPEED, skip=2))
    assert u.end_pose[1] == pytest.approx(16.0, abs=1e-12)


# --- the limits --------------------------------------------------------------------

@pytest.mark.parametrize('vehicle', [VEHICLE_I, VEHICLE_II])
def test_angle_limit_is_met_exactly_by_the_inner_wheel(vehicle):
    k = angle_curvature_limit(vehicle, 0.2)
    angles = np.abs(wheel_angles(vehicle, np.array([k, -k])))
    assert angles.max() == pytest.approx(0.2, rel=1e-14)
    assert np.abs(wheel_angles(vehicle, 0.999 * k)).max() < 0.2
    b = curvature_bounds(RMIN, SPEED, vehicle, SteeringLimits(max_angle=0.2))
    assert b.kappa_max == k and b.kappa_source == 'max steering angle'
    b = curvature_bounds(RMIN, SPEED, vehicle, PAPER_LIMITS)
    assert b.kappa_max == 1.0 / RMIN and b.kappa_source == 'Rmin'


def test_rate_bound_keeps_the_steepest_wheel_within_the_limit():
    b = curvature_bounds(RMIN, SPEED, VEHICLE_II, PAPER_LIMITS)
    slope = max_rate_per_curvature_rate(VEHICLE_II, b.kappa_max)
    assert b.sigma == pytest.approx(1.0 / (SPEED * slope), rel=1e-15)
    assert b.sigma_source == 'max steering rate'
    # The paper's own sharpness when no rate is limited.
    assert curvature_bounds(RMIN, SPEED).sigma == pytest.approx(1 / RMIN ** 2, rel=1e-15)
    # Transitions at that bound, up and down: every wheel within the rate,
    # and the bound only a little conservative (the slope peaks at kappa_max,
    # the curvature rate at kappa_max / 2).
    up, down = (fam._transition(0.0, b.kappa_max, b), fam._transition(b.kappa_max, 0.0, b))
    rate = peak_wheel_rate(Turn('t', (up, down), {}, SPEED), VEHICLE_II)[0]
    assert 0.7 * PAPER_LIMITS.max_rate < rate <= PAPER_LIMITS.max_rate


@pytest.mark.parametrize('kwargs, message', [
    (dict(max_angle=0.0), 'max steering angle'), (dict(max_angle=math.pi / 2), 'pi/2'),
    (dict(max_angle=float('nan')), 'max steering angle'), (dict(max_rate=-1.0), '> 0'),
    (dict(max_rate='1'), 'max steering rate'), (dict(max_rate=math.inf), 'finite')])
def test_limits_refuse_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SteeringLimits(**kwargs)


def test_limits_from_degrees():
    lim = SteeringLimits.from_degrees(34.4, 57.3)
    assert lim.max_angle == pytest.approx(math.radians(34.4))
    assert lim.max_rate == pytest.approx(1.0, rel=1e-3)


@pytest.mark.parametrize('kwargs, message', [
    (dict(skip=0), 'skip'), (dict(skip=1.5), 'skip'), (dict(skip=True), 'skip'),
    (dict(max_depth=0.0), 'max headland depth'), (dict(min_speed=5.0), 'exceeds'),
    (dict(vehicle='II'), 'Vehicle'), (dict(limits=(0.6, 1.0)), 'SteeringLimits')])
def test_request_refuses_bad_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TurnRequest('auto', 10.0, RMIN, SPEED, **kwargs)


def test_the_auto_entry_points_refuse_a_request_they_cannot_answer():
    with pytest.raises(ValueError, match="turn type 'auto', got 'u'"):
        plan_auto(TurnRequest('u', 16.0, RMIN, SPEED))
    with pytest.raises(ValueError, match="turn type 'auto', got 'omega'"):
        max_auto_speed(TurnRequest('omega', 2.0, RMIN, SPEED, max_depth=9.0))
    with pytest.raises(ValueError, match='needs a max headland depth'):
        max_auto_speed(TurnRequest('auto', 2.0, RMIN, SPEED, limits=PAPER_LIMITS))
    # The request's own speed plays no part in the speed that fits its depth.
    slow, fast = (TurnRequest('auto', 3.0, RMIN, v, max_depth=8.0, vehicle=VEHICLE_II,
                              limits=PAPER_LIMITS) for v in (0.5, SPEED))
    assert max_auto_speed(slow) == max_auto_speed(fast)


def test_a_turning_radius_inside_the_track_is_refused_naming_the_geometry():
    with pytest.raises(ValueError, match='half the steered track'):
        plan_turn(TurnRequest('auto', 10.0, 0.7, SPEED, vehicle=VEHICLE_II))
    # An angle limit that keeps the wheels off the centre makes it plannable.
    turn = plan_turn(TurnRequest('auto', 10.0, 0.7, SPEED, vehicle=VEHICLE_II,
                                 limits=SteeringLimits(max_angle=0.6)))
    assert turn.info.bounds.kappa_source == 'max steering angle'


# --- speed ----------------------------------------------------------------------

@settings(max_examples=25, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, log_w=LOG_WIDTH, rate=st.floats(0.05, 3.0))
def test_speed_advisor_gives_the_speed_where_the_peak_rate_meets_the_limit(
        rmin, speed, log_w, rate):
    limits = SteeringLimits(max_rate=rate)
    turn = _auto(rmin * 10 ** log_w, rmin, speed, limits=limits)
    v_max = advise_speed(turn, None, rate)
    assert v_max >= speed * (1 - 1e-9)  # the planner's bound is sufficient
    at = Turn(turn.kind, turn.segments, turn.points, v_max, turn.info)
    assert peak_wheel_rate(at, Vehicle())[0] == pytest.approx(rate, rel=1e-8)
    faster = Turn(turn.kind, turn.segments, turn.points, v_max * 1.001, turn.info)
    assert limit_violations(faster, rmin, None, limits)


def test_classical_turns_are_advised_to_stop():
    turn = plan_turn(TurnRequest('classic-omega', 2.0, RMIN, SPEED))
    assert advise_speed(turn, VEHICLE_II, 1.0) == 0.0


@settings(max_examples=15, deadline=None)
@given(rmin=RMINS, log_w=LOG_WIDTH, rate=st.floats(0.1, 3.0), frac=st.floats(1.02, 1.5))
def test_max_auto_speed_is_where_the_depth_stops_fitting(rmin, log_w, rate, frac):
    w = rmin * 10 ** log_w
    limits = SteeringLimits(max_rate=rate)
    depth = frac * _auto(w, rmin, 1.0, limits=limits).headland_depth
    v = max_auto_speed(TurnRequest('auto', w, rmin, 1.0, max_depth=depth, limits=limits))
    assert v > 1.0
    assume(math.isfinite(v))
    fits = _auto(w, rmin, v * (1 - 1e-5), limits=limits, max_depth=depth)
    assert fits.headland_depth <= depth
    with pytest.raises(ValueError, match='max headland depth'):
        _auto(w, rmin, v * (1 + 1e-5), limits=limits, max_depth=depth)


def test_min_speed_slows_down_just_enough_to_fit_the_depth():
    args = dict(width=3.0, rmin=RMIN, vehicle=VEHICLE_II, limits=PAPER_LIMITS)
    fast = _auto(speed=SPEED, **args)
    slow = _auto(speed=0.5, **args)
    depth = 0.5 * (fast.headland_depth + slow.headland_depth)
    with pytest.raises(ValueError, match='give a minimum speed'):
        _auto(speed=SPEED, max_depth=depth, **args)
    turn = plan_turn(TurnRequest('auto', 3.0, RMIN, SPEED, max_depth=depth, vehicle=VEHICLE_II,
                                 limits=PAPER_LIMITS, min_speed=0.5))
    assert 0.5 < turn.speed < SPEED
    assert turn.headland_depth <= depth
    # The fastest that fits: a little faster does not.
    with pytest.raises(ValueError, match='max headland depth'):
        _auto(speed=turn.speed * (1 + 1e-4), max_depth=depth, **args)
    with pytest.raises(ValueError, match='at the minimum|least depth|needs a headland depth'):
        _auto(speed=SPEED, max_depth=0.9 * slow.headland_depth, min_speed=0.5, **args)


def test_min_speed_picks_the_fastest_even_when_a_slower_turn_is_quicker():
    # At 2 m/s a 3.65 m width needs an Omega lobe (W_semi has grown past it);
    # a little slower a semicircle does it in less time, which the
    # fastest-turn search finds.
    args = dict(width=3.65, rmin=1.7, limits=SteeringLimits(max_rate=0.66))
    fixed = _auto(speed=2.0, **args)
    varied = _auto(speed=2.0, min_speed=0.5, **args)
    assert fixed.info.family == 'omega-lobe'
    assert varied.duration < 0.99 * fixed.duration
    assert varied.speed < 2.0
    for v in np.geomspace(0.5, 2.0, 25):
        assert _auto(speed=v, **args).duration >= varied.duration * (1 - 1e-6)


# --- the families -------------------------------------------------------------------

BOUND_RATIOS = st.tuples(st.floats(0.05, 1.0), st.floats(-2.0, 2.0))


def _bounds(ratio):
    km, log_q = ratio
    return CurvatureBounds(km, km * km * 10 ** log_q)


@settings(max_examples=30, deadline=None)
@given(ratio=BOUND_RATIOS)
def test_every_family_width_is_strictly_monotonic_in_its_parameter(ratio):
    b = _bounds(ratio)

    def widths(build, params):
        return np.array([2 * chain(build(b, p)).y[-1] for p in params])
    w = widths(fam.omega_lobe_segments, np.linspace(0.0, 1.2, 200))
    assert w[-1] < 0.0  # the lobe reaches W = 0 inside the bracket
    first_negative = int(np.argmax(w < 0.0))
    assert np.all(np.diff(w[:first_negative + 1]) < 0.0)
    assert np.all(np.diff(widths(fam.dip_segments, np.linspace(0.0, 1.0, 100))) < 0.0)
    kp = fam.semicircle_peak(b)
    assert np.all(np.diff(widths(fam.semicircle_segments, np.linspace(kp / 40, kp, 100))) < 0)


@settings(max_examples=30, deadline=None)
@given(ratio=BOUND_RATIOS)
def test_families_meet_where_their_ranges_join(ratio):
    b = _bounds(ratio)
    w_semi, w_uarc = fam.semicircle_min_width(b), fam.u_arc_min_width(b)
    assert w_semi < w_uarc
    joins = [(fam.omega_lobe(b, w_semi), fam.semicircle(b, w_semi)),
             (fam.dip(b, w_semi), fam.semicircle(b, w_semi)),
             (fam.dip(b, w_uarc), fam.u_arc(b, w_uarc))]
    for a, c in joins:
        assert a.length == pytest.approx(c.length, rel=1e-9)
        assert a.depth == pytest.approx(c.depth, rel=1e-9)
    assert fam.u_arc(b, w_uarc * (1 - 1e-9)) is None
    assert fam.omega_lobe(b, w_semi * (1 + 1e-9)) is None


@settings(max_examples=15, deadline=None)
@given(ratio=BOUND_RATIOS)
def test_chosen_length_is_continuous_across_the_family_boundaries(ratio):
    """
    Length and depth steps shrink to 0 at W_semi and W_uarc.

    Below W_semi the lobe's lateral swing grows as the cube of its length
    under a rate limit, so the step shrinks as eps^(1/3): a million times
    closer, a hundred times smaller.
    """
    b = _bounds(ratio)
    rmin = 1.0 / b.kappa_max
    speed = 1.0
    limits = None
    # Rebuild the same bounds through a request: the paper's sharpness scaled.
    if b.sigma != 1.0 / rmin ** 2:
        limits = SteeringLimits(max_rate=b.sigma * speed
                                * max_rate_per_curvature_rate(Vehicle(), b.kappa_max))
        assume(b.kappa_max < Vehicle().max_curvature() * 0.95)
    got = curvature_bounds(rmin, speed, Vehicle(), limits)
    assert got.sigma == pytest.approx(b.sigma, rel=1e-12)
    for wb in (fam.semicircle_min_width(b), fam.u_arc_min_width(b)):
        steps = []
        for eps in (1e-6, 1e-12):
            lo = _auto(wb * (1 - eps), rmin, speed, limits=limits)
            hi = _auto(wb * (1 + eps), rmin, speed, limits=limits)
            steps.append((abs(hi.length - lo.length), abs(hi.headland_depth - lo.headland_depth)))
        (dl_far, dd_far), (dl_near, dd_near) = steps
        assert dl_near < 1e-3 * wb and dd_near < 1e-3 * wb
        assert dl_near <= max(dl_far / 50, 1e-9 * wb) and dd_near <= max(dd_far / 50, 1e-9 * wb)


def test_depth_steps_where_dip_and_semicircle_trade_places_at_equal_length():
    """The one explained step: two different curves of the same length, 9.5 cm apart in depth."""
    b = curvature_bounds(RMIN, SPEED)  # no limits: the paper's sharpness
    lo, hi = fam.semicircle_min_width(b), fam.u_arc_min_width(b)

    def diff(w):
        return fam.semicircle(b, w).length - fam.dip(b, w).length
    from scipy.optimize import brentq
    w = brentq(diff, lo + 1e-3, hi - 1e-3, xtol=1e-13)
    a, c = _auto(w * (1 - 1e-10), RMIN, SPEED), _auto(w * (1 + 1e-10), RMIN, SPEED)
    assert (a.info.family, c.info.family) == ('semicircle', 'dip')
    assert abs(c.length - a.length) < 1e-8
    assert 0.02 * RMIN < a.headland_depth - c.headland_depth < 0.04 * RMIN


# --- the command line ----------------------------------------------------------------

def _cli_json(capsys, *argv):
    from headland_turns.tools.cli import main
    assert main(list(argv)) == 0
    import json
    return json.loads(capsys.readouterr().out)


def test_cli_plan_auto_with_limits(capsys):
    data = _cli_json(capsys, 'plan', '--turn', 'auto', '--width', '9', '--max-angle', '0.6',
                     '--max-rate', '1.0', '--json')
    assert data['turn'] == 'auto:u-arc' and data['family'] == 'u-arc'
    assert data['end_pose'] == pytest.approx([0.0, 9.0, math.pi], abs=1e-9)
    assert data['bounds']['sigma_source'] == 'max steering rate'
    assert data['advice']['max_speed'] > SPEED
    assert max(w['rate_deg_s'] for w in data['peaks']['wheels'].values()) < 57.3
    # The semicircle, at least pi W / 2 long, is not searched once a shorter u-arc is known.
    assert data['length'] < math.pi * 9.0 / 2.0 and set(data['candidates']) == {'u-arc'}


def test_cli_reads_the_limits_of_the_parameter_file_and_can_ignore_them(capsys):
    import os
    cfg = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                       'config', 'planner.yaml')
    data = _cli_json(capsys, 'plan', '--config', cfg, '--turn', 'auto', '--width', '3',
                     '--skip', '2', '--json')
    assert data['inputs']['max_rate'] == 1.0 and data['inputs']['max_angle'] == 0.6
    assert data['end_pose'][1] == pytest.approx(6.0, abs=1e-9)
    from headland_turns.tools.cli import main
    assert main(['plan', '--config', cfg, '--turn', 'omega', '--width', '6.4']) == 2
    assert 'max steering rate' in capsys.readouterr().err
    assert main(['plan', '--config', cfg, '--no-limits', '--turn', 'omega', '--width',
                 '6.4']) == 0


def test_cli_depth_refusal_names_the_depth_and_a_minimum_speed_fits_it(capsys):
    from headland_turns.tools.cli import main
    args = ['plan', '--turn', 'auto', '--width', '3', '--max-rate-deg', '57.3',
            '--max-depth', '8']
    assert main(args) == 2
    err = capsys.readouterr().err
    # At the node's design fraction of the rate (0.8), peaking there exactly.
    assert 'max headland depth' in err and 'needs a headland depth of 8.41' in err
    assert 'Traceback' not in err
    assert main(args + ['--min-speed', '0.5']) == 0
    out = capsys.readouterr().out
    assert 'slowed down to 1.01' in out and 'auto fits the headland depth up to 1.01' in out


@pytest.mark.parametrize('width, speed, min_speed', [
    (101.66872307692307, 0.01, None),  # kappa = 2/W lands an ulp below the width
    (130.0, 2.0 * math.pi / 3.0, 0.001),
])
def test_semicircle_bracket_holds_when_transitions_are_short(width, speed, min_speed):
    turn = plan_turn(TurnRequest('auto', width, 3.25, speed, 'left',
                                 limits=SteeringLimits(0.6, 50.0), min_speed=min_speed))
    assert turn.end_pose[1] == pytest.approx(width, abs=1e-9)
