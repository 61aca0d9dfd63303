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
Issue 11: auto keeps its promise, the shortest (or gentlest) turn within the limits.

The rate bound is each candidate's exact peak wheel rate, so the chosen turn
peaks at the binding limit (the machine's rate times the design fraction),
and no feasible turn of any family, at any curvature rate and curvature
bound, nor the paper's U- or Omega-turn, is shorter.
"""

import math

from hypothesis import assume, example, given, settings, strategies as st
import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from headland_turns.core import families as fam
from headland_turns.core.auto import design_limits, plan_auto
from headland_turns.core.config import DEFAULTS, request, settings_from, with_defaults
from headland_turns.core.curves import Segment
from headland_turns.core.limits import (
    curvature_bounds, CurvatureBounds, limit_violations, peak_wheel_rate, SteeringLimits)
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import Vehicle, wheel_rates
from headland_turns.core.turn import Turn
from paper import RMIN, SPEED, VEHICLE_I, VEHICLE_II

RMINS = st.floats(1.5, 15.0)
SPEEDS = st.floats(0.2, 8.0)
# Model I's reference point is on its rear axle (LTR 0); model II's between the axles.
VEHICLES = st.tuples(st.sampled_from(['I', 'II']), st.floats(0.3, 3.0), st.floats(0.3, 3.0),
                     st.floats(0.8, 2.5), st.floats(0.8, 2.5)).map(
    lambda g: Vehicle(g[0], g[1], g[2] if g[0] == 'II' else None, g[3], g[4]))
RATE_LIMITS = st.builds(SteeringLimits, st.one_of(st.none(), st.floats(0.15, 1.3)),
                        st.floats(0.03, 6.0))
FRACTIONS = st.one_of(st.just(1.0), st.floats(0.3, 1.0))
LOG_WIDTH = st.floats(-2.0, math.log10(30.0))
SIGMA_FAMILIES = [f for f in fam.FAMILIES if f not in fam.PAPER_FAMILIES]


def _request(log_w, rmin, speed, vehicle, limits, fraction, **options):
    return TurnRequest('auto', rmin * 10 ** log_w, rmin, speed, vehicle=vehicle, limits=limits,
                       design_rate_fraction=fraction, **options)


def _plannable(r):
    """Skip geometries the steering equations cannot reach (a radius inside the track)."""
    b = curvature_bounds(r.rmin, r.speed, r.vehicle, design_limits(r))
    return b.kappa_max < 0.98 * r.vehicle.max_curvature()


# --- the exact peak ---------------------------------------------------------------

@settings(max_examples=100, deadline=None)
@given(vehicle=VEHICLES, k=st.tuples(st.floats(-0.97, 0.97), st.floats(-0.97, 0.97)),
       length=st.floats(0.1, 20.0), speed=SPEEDS)
@example(vehicle=Vehicle('I', 2.828125, 0.0, 1.0, 1.0), k=(0.875, -0.875), length=1.0,
         speed=1.0)  # a sharp peak between samples 1/20000 apart
def test_peak_wheel_rate_is_the_maximum_of_a_dense_sampling(vehicle, k, length, speed):
    km = vehicle.max_curvature()
    seg = Segment(length, k[0] * km, k[1] * km)
    assume(seg.is_transition)
    s = np.linspace(0.0, length, 20001)
    sampled = np.abs(wheel_rates(vehicle, seg.kappa(s), seg.dkappa_dl(s) * speed)).max()
    # From 0 onto the transition and back: a whole turn with no curvature jump.
    turn = Turn('t', (Segment(length, 0.0, seg.k1), seg, Segment(length, seg.k2, 0.0)), {}, speed)
    whole = max(np.abs(wheel_rates(vehicle, p.kappa(s), p.dkappa_dl(s) * speed)).max()
                for p in turn.segments if p.is_transition)
    peak = peak_wheel_rate(turn, vehicle)[0]
    assert sampled * (1 - 1e-14) <= whole * (1 + 1e-14)
    # Never below a sample; samples 1/20000 apart miss a sharp peak by ~1e-7.
    assert whole * (1 - 1e-14) <= peak <= whole * (1 + 1e-6)
    # An independent refinement of every wheel's largest sample agrees.
    best = 0.0
    for p in turn.segments:
        rates = np.abs(wheel_rates(vehicle, p.kappa(s), p.dkappa_dl(s) * speed))
        i, w = np.unravel_index(int(np.argmax(rates)), rates.shape)
        res = minimize_scalar(
            lambda x, p=p, w=w: -abs(wheel_rates(vehicle, p.kappa(x), p.dkappa_dl(x) * speed)
                                     [0, w]),
            bounds=(s[max(i - 1, 0)], s[min(i + 1, len(s) - 1)]), method='bounded',
            options={'xatol': 1e-13 * length})
        best = max(best, -res.fun, rates.max())
    assert peak == pytest.approx(best, rel=1e-9)


# --- the binding limit -----------------------------------------------------------

@settings(max_examples=80, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, vehicle=VEHICLES, limits=RATE_LIMITS, fraction=FRACTIONS,
       log_w=LOG_WIDTH)
def test_auto_peaks_at_the_design_rate_and_within_the_machine(
        rmin, speed, vehicle, limits, fraction, log_w):
    r = _request(log_w, rmin, speed, vehicle, limits, fraction)
    assume(_plannable(r))
    turn = plan_turn(r)
    design = fraction * limits.max_rate
    rate = peak_wheel_rate(turn, vehicle)[0]
    assert rate <= design * (1 + 1e-12)
    assert limit_violations(turn, rmin, vehicle, design_limits(r)) == ()
    if turn.info.family not in fam.PAPER_FAMILIES:
        # The family's sharpest turn: its peak is the binding limit.
        assert rate >= design * (1 - 1e-5)


@settings(max_examples=80, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, vehicle=VEHICLES, limits=RATE_LIMITS, fraction=FRACTIONS,
       log_w=LOG_WIDTH, sigma_factor=st.floats(0.3, 2.0), kappa_factor=st.floats(0.4, 1.0),
       depth_limited=st.booleans())
def test_auto_is_never_longer_than_any_turn_within_the_limits(
        rmin, speed, vehicle, limits, fraction, log_w, sigma_factor, kappa_factor,
        depth_limited):
    """Every family at any curvature bound and rate that passes the exact check (and the depth)."""
    r = _request(log_w, rmin, speed, vehicle, limits, fraction)
    assume(_plannable(r))
    design = design_limits(r)
    b = curvature_bounds(rmin, speed, vehicle, design)
    bounds = CurvatureBounds(kappa_factor * b.kappa_max, sigma_factor * b.sigma)
    halves = (fam.family_half(f, bounds, r.span, rmin) for f in SIGMA_FAMILIES)
    rivals = [t for t in (h.turn(speed) for h in halves if h is not None)
              if limit_violations(t, rmin, vehicle, design) == ()]
    assume(rivals)
    for rival in rivals:
        q = replace_depth(r, rival.headland_depth * (1 + 1e-9)) if depth_limited else r
        # Auto's rate is within 1e-5 of the limit, its length within ~1e-6.
        assert plan_turn(q).length <= rival.length * (1 + 1e-5)


def replace_depth(r, depth):
    return TurnRequest(r.kind, r.width, r.rmin, r.speed, r.side, max_depth=depth,
                       vehicle=r.vehicle, limits=r.limits,
                       design_rate_fraction=r.design_rate_fraction)


@settings(max_examples=80, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, vehicle=VEHICLES, limits=RATE_LIMITS, fraction=FRACTIONS,
       log_w=st.floats(-2.0, math.log10(30.0)), side=st.sampled_from(['left', 'right']))
def test_the_papers_turns_are_candidates_wherever_they_fit(
        rmin, speed, vehicle, limits, fraction, log_w, side):
    r = _request(log_w, rmin, speed, vehicle, limits, fraction, side=side)
    assume(_plannable(r))
    turn = plan_turn(r)
    families = {c.family for c in turn.info.candidates}
    for kind in fam.PAPER_FAMILIES:
        try:
            paper = plan_turn(TurnRequest(kind, r.width, rmin, speed, side))
        except ValueError:
            continue  # the paper's turn does not reach this width at all
        fits = limit_violations(paper, rmin, vehicle, design_limits(r)) == ()
        assert (kind in families) == fits
        if fits:
            assert turn.length <= paper.length * (1 + 1e-12)


@pytest.mark.parametrize('vehicle, rate_deg', [(VEHICLE_II, 11.0), (VEHICLE_I, 9.9)])
def test_the_issues_cases_are_no_longer_than_the_papers_u_turn(vehicle, rate_deg):
    limits = SteeringLimits(0.6, math.radians(rate_deg))
    u = plan_turn(TurnRequest('u', 16.0, RMIN, SPEED, vehicle=vehicle, limits=limits))
    auto = plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=vehicle, limits=limits))
    assert auto.length <= u.length
    assert peak_wheel_rate(auto, vehicle)[0] == pytest.approx(limits.max_rate, rel=1e-5)
    # With the design fraction the plan keeps a reserve, the named U is still accepted
    # against the machine's own limit.
    reserve = plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=vehicle, limits=limits,
                                    design_rate_fraction=0.8))
    assert peak_wheel_rate(reserve, vehicle)[0] == pytest.approx(0.8 * limits.max_rate,
                                                                 rel=1e-5)
    assert reserve.length > auto.length
    assert 'u' not in {c.family for c in reserve.info.candidates}
    assert plan_turn(TurnRequest('u', 16.0, RMIN, SPEED, vehicle=vehicle, limits=limits,
                                 design_rate_fraction=0.8)).length == u.length


def test_the_papers_omega_is_a_candidate_where_it_fits():
    limits = SteeringLimits(0.6, 1.0)
    turn = plan_turn(TurnRequest('auto', 3.0, RMIN, SPEED, 'right', vehicle=VEHICLE_II,
                                 limits=limits))
    omega = plan_turn(TurnRequest('omega', 3.0, RMIN, SPEED, 'right', vehicle=VEHICLE_II,
                                  limits=limits))
    assert 'omega' in {c.family for c in turn.info.candidates}
    assert turn.length < omega.length  # the Omega lobe is shorter still


def test_without_a_rate_limit_nothing_moves():
    """The paper's sharpness bounds every family; the fraction scales no limit."""
    for w in (3.0, 9.0, 16.0):
        a = plan_turn(TurnRequest('auto', w, RMIN, SPEED))
        b = plan_turn(TurnRequest('auto', w, RMIN, SPEED, design_rate_fraction=0.5))
        assert a.length == b.length and a.info == b.info
        assert a.info.bounds == curvature_bounds(RMIN, SPEED)


# --- the gentlest turn -----------------------------------------------------------

def test_gentlest_needs_a_budget():
    with pytest.raises(ValueError, match="'gentlest' needs a budget"):
        TurnRequest('auto', 16.0, RMIN, SPEED, objective='gentlest')
    with pytest.raises(ValueError, match='minimum turn speed'):
        TurnRequest('auto', 16.0, RMIN, SPEED, objective='gentlest', max_length=30.0,
                    min_speed=1.0)
    # A named turn takes no objective: the setting does not stop it.
    TurnRequest('u', 16.0, RMIN, SPEED, objective='gentlest')


@pytest.mark.parametrize('kwargs, message', [
    (dict(design_rate_fraction=0.0), 'design steering-rate fraction'),
    (dict(design_rate_fraction=1.5), r'within \(0, 1\]'),
    (dict(design_rate_fraction=math.nan), 'design steering-rate fraction'),
    (dict(objective='fastest'), 'objective'),
    (dict(max_length=0.0), 'max turn length')])
def test_request_refuses_bad_auto_options(kwargs, message):
    with pytest.raises(ValueError, match=message):
        TurnRequest('auto', 10.0, RMIN, SPEED, **kwargs)


@settings(max_examples=40, deadline=None)
@given(rmin=RMINS, speed=SPEEDS, vehicle=VEHICLES, limits=RATE_LIMITS, fraction=FRACTIONS,
       log_w=LOG_WIDTH, slack=st.floats(1.001, 1.5), by_depth=st.booleans())
# A slow turn under a fast limit: its gentlest is 1100 times below its sharpest.
@example(rmin=4.0, speed=0.25, vehicle=Vehicle('I', 1.0, 0.0, 1.0, 1.0),
         limits=SteeringLimits(None, 3.0), fraction=1.0, log_w=1.0, slack=1.5, by_depth=False)
def test_gentlest_is_the_lowest_peak_rate_within_the_budget(
        rmin, speed, vehicle, limits, fraction, log_w, slack, by_depth):
    r = _request(log_w, rmin, speed, vehicle, limits, fraction)
    assume(_plannable(r))
    sharp = plan_turn(r)
    budget = dict(max_depth=sharp.headland_depth * slack) if by_depth else dict(
        max_length=sharp.length * slack)
    gentle = plan_turn(_request(log_w, rmin, speed, vehicle, limits, fraction,
                                objective='gentlest', **budget))
    rate, sharp_rate = peak_wheel_rate(gentle, vehicle)[0], peak_wheel_rate(sharp, vehicle)[0]
    assert rate <= sharp_rate * (1 + 1e-9)
    assert limit_violations(gentle, rmin, vehicle, design_limits(r)) == ()
    if by_depth:
        assert gentle.headland_depth <= budget['max_depth'] * (1 + 1e-9)
    else:
        assert gentle.length <= budget['max_length'] * (1 + 1e-9)
    # Gentler every family at a lower rate breaks the budget or stops reaching W.
    for family in SIGMA_FAMILIES:
        b = gentle.info.bounds
        half = fam.family_half(family, replace_sigma(b, b.sigma * 0.999), r.span, rmin)
        if half is None:
            continue
        t = half.turn(speed)
        within = (t.headland_depth <= budget['max_depth'] if by_depth
                  else t.length <= budget['max_length'])
        if within:
            assert peak_wheel_rate(t, vehicle)[0] >= rate * (1 - 1e-6)


def replace_sigma(b, sigma):
    return CurvatureBounds(b.kappa_max, sigma, b.kappa_source, b.sigma_source)


def test_gentlest_meets_the_length_budget_and_refuses_one_too_short():
    limits = SteeringLimits(0.6, 1.0)
    sharp = plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=VEHICLE_II, limits=limits))
    gentle = plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=VEHICLE_II, limits=limits,
                                   objective='gentlest', max_length=sharp.length + 2.0))
    assert gentle.length == pytest.approx(sharp.length + 2.0, rel=1e-7)
    assert peak_wheel_rate(gentle, VEHICLE_II)[0] < 0.8 * peak_wheel_rate(sharp, VEHICLE_II)[0]
    with pytest.raises(ValueError, match=r'max turn length: .* needs a turn of 20\.6'):
        plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=VEHICLE_II, limits=limits,
                              objective='gentlest', max_length=15.0))
    with pytest.raises(ValueError, match='max turn length'):
        plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=VEHICLE_II, limits=limits,
                              max_length=15.0))


# --- the parameters --------------------------------------------------------------

def test_the_parameters_reach_the_planner():
    assert DEFAULTS['turn.design_rate_fraction'] == 0.8
    assert DEFAULTS['turn.objective'] == 'shortest' and DEFAULTS['turn.max_length'] == 0.0
    s = settings_from(with_defaults({}))
    r = request(s, 'left')
    assert (r.design_rate_fraction, r.objective, r.max_length) == (0.8, 'shortest', None)
    turn = plan_auto(r)
    assert peak_wheel_rate(turn, r.vehicle)[0] == pytest.approx(0.8 * r.limits.max_rate,
                                                                rel=1e-5)
    s = settings_from(with_defaults({'turn.objective': 'gentlest', 'turn.max_length': 30.0,
                                     'turn.design_rate_fraction': 1.0}))
    r = request(s, 'left')
    assert (r.design_rate_fraction, r.objective, r.max_length) == (1.0, 'gentlest', 30.0)
    assert plan_auto(r).length == pytest.approx(30.0, rel=1e-7)


@pytest.mark.parametrize('values, message', [
    ({'turn.design_rate_fraction': 0.0}, r'turn.design_rate_fraction must be within \(0, 1\]'),
    ({'turn.design_rate_fraction': 1.2}, 'turn.design_rate_fraction must be within'),
    ({'turn.objective': 'fast'}, 'turn.objective'),
    ({'turn.objective': 'gentlest'}, "'gentlest' needs a budget"),
    ({'turn.max_length': -1.0}, 'turn.max_length must be within')])
def test_the_parameters_are_checked(values, message):
    with pytest.raises(ValueError, match=message):
        settings_from(with_defaults(values))


@settings(max_examples=60, deadline=None)
@given(km=st.floats(0.05, 1.0), log_q=st.floats(-2.0, 2.0), stretch=st.floats(1.0, 20.0))
def test_a_semicircle_is_at_least_pi_w_over_2_long(km, log_q, stretch):
    """The bound that lets auto skip the semicircle: its curvature never falls on its half."""
    b = CurvatureBounds(km, km * km * 10 ** log_q)
    w = fam.semicircle_min_width(b) * stretch
    half = fam.semicircle(b, w)
    assert half.length >= 0.5 * math.pi * w * (1 - 1e-12)
