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

"""Honest figures of a turn: curvature jumps, the passes either side, the Dubins yardstick."""

import math

import numpy as np
import pytest

from headland_turns.core import manoeuvres
from headland_turns.core.analysis import (
    absurdities, curvature_jumps, dubins_length, peaks, with_passes)
from headland_turns.core.limits import curvature_jump, peak_wheel_rate, SteeringLimits
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import wheel_angles, WHEELS
from paper import RMIN, SPEED, VEHICLE_I, VEHICLE_II

#: The rear-left wheel's angle on an arc of Rmin, deg: atan(LTR / (Rmin - BTR / 2)).
RL_ARC_DEG = math.degrees(math.atan(0.8 / (RMIN - 0.4)))
#: The rear wheels' angles on an arc of Rmin, inner plus outer, deg.
REAR_REVERSAL_DEG = RL_ARC_DEG + math.degrees(math.atan(0.8 / (RMIN + 0.4)))


def _kinds(width, kinds=('u', 'omega', 'classic-u', 'classic-omega', 'auto')):
    """Plan what exists of ``kinds`` at ``width`` without limits; return {kind: turn}."""
    out = {}
    for kind in kinds:
        try:
            out[kind] = plan_turn(TurnRequest(kind, width, RMIN, SPEED, 'left'))
        except ValueError:
            pass
    return out


def test_the_classical_u_turn_jumps_four_times_by_one_over_rmin():
    turn = manoeuvres.classical_u_turn(RMIN, 16.0, SPEED)
    jumps = curvature_jumps(turn, VEHICLE_II)
    assert [(j.kappa_before, j.kappa_after) for j in jumps] == [
        (0.0, 1 / RMIN), (1 / RMIN, 0.0), (0.0, 1 / RMIN), (1 / RMIN, 0.0)]
    assert jumps[0].s == 0.0 and jumps[0].t == 0.0
    assert jumps[-1].s == pytest.approx(turn.length) and jumps[-1].t == pytest.approx(
        turn.duration)
    steps = dict(zip(WHEELS, np.degrees(jumps[0].wheel_steps)))
    assert steps['rl'] == pytest.approx(-RL_ARC_DEG, rel=1e-12)
    assert steps['fl'] == pytest.approx(math.degrees(math.atan(0.65 / (RMIN - 0.825))))


def test_the_classical_omega_turn_reverses_its_curvature_twice():
    turn = manoeuvres.classical_omega_turn(RMIN, 2.0, SPEED)
    jumps = curvature_jumps(turn, VEHICLE_II)
    assert [round(j.size * RMIN, 12) for j in jumps] == [1.0, 2.0, 2.0, 1.0]
    assert max(abs(math.degrees(j.wheel_steps[2])) for j in jumps) == pytest.approx(
        REAR_REVERSAL_DEG, rel=1e-12)


@pytest.mark.parametrize('width', [1.0, 2.0, 6.0, 9.0, 16.0, 40.0])
def test_jumps_agree_with_the_limit_checks(width):
    for kind, turn in _kinds(width).items():
        jumps = curvature_jumps(turn, VEHICLE_II)
        assert max((j.size for j in jumps), default=0.0) == curvature_jump(turn.segments)[0]
        rate = peak_wheel_rate(turn, VEHICLE_II)[0]
        assert math.isinf(rate) == bool(jumps) == kind.startswith('classic'), kind
        pk = peaks(turn, VEHICLE_II)
        assert math.isinf(pk['dkappa_dt']) == math.isinf(pk['jerk']) == bool(jumps)
        dense = max(w['rate'] for w in pk['wheels'].values())
        assert dense == pytest.approx(rate, rel=1e-3) if not jumps else math.isinf(dense)


def test_a_wheel_that_does_not_steer_keeps_a_zero_rate_through_a_jump():
    turn = manoeuvres.classical_u_turn(RMIN, 16.0, SPEED)
    pk = peaks(turn, VEHICLE_I)
    assert pk['wheels']['rl']['rate'] == 0.0 and math.isinf(pk['wheels']['fl']['rate'])
    assert all(j.wheel_steps[2:] == (0.0, 0.0) for j in curvature_jumps(turn, VEHICLE_I))


def test_the_passes_are_sampled_where_the_turn_jumps_on_or_off_them():
    turn = manoeuvres.classical_u_turn(RMIN, 16.0, SPEED, side='right')
    dt = 0.25
    smp = with_passes(turn, turn.sample(dt), dt)
    assert smp.t[0] == pytest.approx(-dt) and smp.t[-1] == pytest.approx(turn.duration + dt)
    assert (smp.kappa[0], smp.kappa[1], smp.kappa[-2], smp.kappa[-1]) == pytest.approx(
        (0.0, -1 / RMIN, -1 / RMIN, 0.0))
    # Straight on along the pass behind P0 and along the next pass beyond E.
    assert (smp.x[0], smp.y[0], smp.heading[0]) == pytest.approx((-SPEED * dt, 0.0, 0.0))
    assert (smp.x[-1], smp.y[-1]) == pytest.approx((-SPEED * dt, -16.0), abs=1e-12)
    assert np.all(np.diff(smp.t) > 0) and np.all(np.diff(smp.s) > 0)
    steps = np.diff(wheel_angles(VEHICLE_II, smp.kappa[:2]), axis=0)[0]
    assert steps == pytest.approx(curvature_jumps(turn, VEHICLE_II)[0].wheel_steps)


def test_a_smooth_turn_gets_no_pass_samples():
    for turn in _kinds(16.0, ('u', 'auto')).values():
        smp = turn.sample(0.1)
        assert with_passes(turn, smp, 0.1) is smp


def test_dubins_length_is_the_classical_turns_the_shortest_forward_paths():
    # The classical turns are the Dubins paths of this symmetric case: CSC at
    # W >= 2 Rmin, CCC below.
    for w in np.linspace(2.0 * RMIN, 50.0 * RMIN, 7):
        turn = manoeuvres.classical_u_turn(RMIN, w, SPEED)
        assert dubins_length(w, RMIN) == pytest.approx(turn.length, rel=1e-12)
    for w in np.geomspace(1e-3, 2.0 * RMIN * (1 - 1e-9), 7):
        turn = manoeuvres.classical_omega_turn(RMIN, w, SPEED)
        # acos is ill-conditioned next to 2 Rmin, where phi -> 0.
        assert dubins_length(w, RMIN) == pytest.approx(turn.length, rel=1e-9)
    assert dubins_length(1e-12, RMIN) == pytest.approx(7.0 * math.pi * RMIN / 3.0)
    # Every other turn is at least as long.
    for w in (1.0, 6.0, 9.0, 16.0):
        for turn in _kinds(w).values():
            assert turn.length >= dubins_length(w, RMIN) * (1 - 1e-12)


def test_a_one_degree_steering_limit_makes_an_absurd_turn():
    limits = SteeringLimits(max_angle=math.radians(1.0), max_rate=1.0)
    turn = plan_turn(TurnRequest('auto', 16.0, RMIN, SPEED, limits=limits))
    found = absurdities(turn, 16.0, RMIN)
    assert len(found) == 2
    assert 'times the shortest forward path' in found[0] and 'Rmin' in found[1]
    assert turn.length > 3 * dubins_length(16.0, RMIN) and turn.headland_depth > 10 * RMIN
    for turn in _kinds(16.0).values():
        assert absurdities(turn, 16.0, RMIN) == ()


def test_a_span_over_50_rmin_is_refused():
    assert plan_turn(TurnRequest('auto', 50.0 * RMIN, RMIN, SPEED)).length > 0
    for width, skip in ((50.0 * RMIN * 1.001, 1), (2000.0, 500), (100.0, 2)):
        with pytest.raises(ValueError, match='50 Rmin'):
            TurnRequest('u', width, RMIN, SPEED, skip=skip)


def test_the_dubins_length_of_any_pose_agrees_with_the_tests_own():
    # core's copy (for the sweep) against test/dubins_support, and the aligned case.
    from dubins_support import dubins_length as reference
    from headland_turns.core.analysis import dubins_length, dubins_pose_length
    rng = np.random.default_rng(7)
    for x, y, a in zip(rng.uniform(-8, 8, 200), rng.uniform(-40, 40, 200),
                       rng.uniform(-0.8, 0.8, 200)):
        got, want = dubins_pose_length(x, y, math.pi + a, 3.25), reference(x, y, math.pi + a, 3.25)
        assert got[1] == want[1] and got[0] == pytest.approx(want[0], rel=1e-12)
    for w in (0.5, 2.0, 6.5, 16.0):
        assert dubins_pose_length(0.0, w, math.pi, 3.25)[0] == pytest.approx(
            dubins_length(w, 3.25), rel=1e-9)
