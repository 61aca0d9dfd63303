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

"""Odometry-indexed following: projection onto the turn and the curvature feedback."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core.kinematic_model import Actuator, arc
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.tracking import (clip, commanded_curvature, FeedbackGains,
                                          feedforward, GripEstimate, lag_compensated, linspace,
                                          MAX_GRIP, MIN_GRIP, PathTable, project, update_grip)

KINDS = st.sampled_from([('u', 16.0), ('omega', 2.0), ('auto', 8.0), ('auto', 0.5)])


def _turn(kind, width, side='left'):
    return plan_turn(TurnRequest(kind, width, 3.25, 2.0, side))


@settings(max_examples=40, deadline=None)
@given(kw=KINDS, frac=st.floats(0.0, 1.0), offset=st.floats(-0.5, 0.5),
       side=st.sampled_from(['left', 'right']))
def test_projection_recovers_arc_length_and_signed_offset(kw, frac, offset, side):
    turn = _turn(*kw, side)
    s = frac * turn.length
    p = turn.at_s(np.array([s]))
    h = float(p.heading[0])
    x = float(p.x[0]) - offset * math.sin(h)
    y = float(p.y[0]) + offset * math.cos(h)
    prog = project(turn, x, y, h + 0.1, max(0.0, s - 0.7), 2.0)
    assert prog.s == pytest.approx(s, abs=1e-6)
    assert prog.lateral_error == pytest.approx(offset, abs=1e-6)
    assert prog.heading_error == pytest.approx(0.1, abs=1e-6)


def test_progress_never_goes_back():
    turn = _turn('u', 16.0)
    prog = project(turn, 0.0, 0.0, 0.0, 5.0, 2.0)
    assert prog.s == pytest.approx(5.0)


def test_a_tight_omega_loop_cannot_capture_the_projection():
    # At W = 0.5 m the end of the turn passes 0.5 m from its start.
    turn = _turn('auto', 0.5)
    ex, ey, _ = turn.end_pose
    prog = project(turn, ex + 0.3, ey, 0.0, 0.2, 2.0)
    assert prog.s <= 2.2
    whole = project(turn, ex + 0.3, ey, math.pi, 0.0, turn.length)
    assert whole.s > turn.length - 1.0  # what an unwindowed search would have done


def _drive(turn, speed_scale, offset, gains, dt=0.01, lag=0.0):
    """Drive a kinematic point with the simulator's exact arc steps, odometry-indexed."""
    x, y, th = 0.0, offset, 0.0
    s, kappa_applied, t = 0.0, 0.0, 0.0
    v = turn.speed * speed_scale
    while s < turn.length - 1e-6 and t < 3 * turn.duration:
        prog = project(turn, x, y, th, s, 2.0)
        s = prog.s
        kappa_ff, dkappa_ff = feedforward(turn, s, 0.0)
        cmd = commanded_curvature(prog, gains, 1.0 / 3.25, kappa_ff)
        # Curvature lags like the wheels here, so the same inverse applies.
        cmd = float(lag_compensated(cmd, v * dkappa_ff, lag))
        kappa_applied += (cmd - kappa_applied) * (1.0 if lag == 0 else min(1.0, dt / lag))
        x, y, th = arc(x, y, th, kappa_applied, v * dt)
        t += dt
    return x, y, th, s


@pytest.mark.parametrize('kw', [('u', 16.0), ('omega', 2.0), ('auto', 8.0)])
@pytest.mark.parametrize('scale', [0.7, 1.3])
def test_closed_loop_reaches_the_next_pass_from_an_offset_at_any_speed(kw, scale):
    turn = _turn(*kw)
    x, y, th, s = _drive(turn, scale, 0.2, FeedbackGains(), lag=0.2)
    ex, ey, eh = turn.end_pose
    # Lateral error across the next pass (it runs along -x at y = ey).
    assert abs(y - ey) < 0.10
    assert abs(math.remainder(th - eh, 2 * math.pi)) < math.radians(1.0)
    assert s == pytest.approx(turn.length, abs=1e-6)


def test_feedback_is_bounded_and_curvature_clipped():
    turn = _turn('u', 16.0)
    prog = project(turn, 0.0, 5.0, 0.0, 0.0, 2.0)
    gains = FeedbackGains(max_correction=0.05)
    k = commanded_curvature(prog, gains, 1.0 / 3.25)
    assert k == pytest.approx(prog.kappa - 0.05)
    assert commanded_curvature(prog, FeedbackGains(max_correction=10.0), 0.2) == -0.2


@pytest.mark.parametrize('kwargs', [dict(lookahead=0.0), dict(damping=-1.0),
                                    dict(max_correction=float('nan'))])
def test_gains_are_validated(kwargs):
    with pytest.raises(ValueError):
        FeedbackGains(**kwargs)


@settings(max_examples=30, deadline=None)
@given(tau=st.floats(0.02, 0.5), omega=st.floats(0.5, 5.0), amp=st.floats(0.05, 0.5),
       bias=st.floats(-0.3, 0.3))
def test_lag_compensation_makes_a_first_order_actuator_follow_the_plan(tau, omega, amp, bias):
    # The plan delta(t) = bias + amp sin(omega t), commanded every dt through
    # the simulator's exact first-order actuator, starting on the plan.
    dt = 1e-3
    actuator = Actuator(time_constant=tau)
    t = np.arange(0.0, 2.0, dt)
    mid = t + 0.5 * dt   # a held command acts, on average, half a step later
    plan = bias + amp * np.sin(omega * t)
    commands = lag_compensated(bias + amp * np.sin(omega * mid),
                               amp * omega * np.cos(omega * mid), tau)
    angle, worst, worst_plain = bias, 0.0, 0.0
    plain = bias
    for k in range(len(t) - 1):
        angle = actuator.respond(angle, float(commands[k]), dt)
        plain = actuator.respond(plain, float(bias + amp * np.sin(omega * mid[k])), dt)
        worst = max(worst, abs(angle - plan[k + 1]))
        worst_plain = max(worst_plain, abs(plain - plan[k + 1]))
    assert worst < 1e-5 * (1.0 + amp * omega ** 2)
    assert worst < 0.01 * worst_plain


def test_lag_compensation_is_the_plan_without_a_lag_and_clipped_to_the_wheels_range():
    angles, rates = np.array([0.1, -0.2, 0.55]), np.array([0.5, -1.0, 1.0])
    assert np.array_equal(lag_compensated(angles, rates, 0.0), angles)
    assert lag_compensated(angles, rates, 0.2) == pytest.approx([0.2, -0.4, 0.75])
    assert lag_compensated(angles, rates, 0.2, max_angle=0.6) == pytest.approx([0.2, -0.4, 0.6])
    with pytest.raises(ValueError, match='time constant'):
        lag_compensated(angles, rates, -0.1)


@settings(max_examples=40, deadline=None)
@given(grip=st.floats(0.6, 1.1), amp=st.floats(0.02, 0.3), distance=st.floats(1.0, 20.0))
def test_the_grip_estimate_finds_the_fraction_of_curvature_the_machine_drives(
        grip, amp, distance):
    est = GripEstimate(distance)
    ds = 0.04
    for k in range(2000):   # 80 m of a turn whose curvature swings both ways
        kappa_wheels = amp * math.sin(0.1 * k * ds)
        est = update_grip(est, grip * kappa_wheels, kappa_wheels, ds)
    assert est.value == pytest.approx(grip, abs=1e-9)


def test_the_grip_estimate_waits_for_curvature_forgets_and_stays_bounded():
    est = update_grip(GripEstimate(5.0), 0.0, 0.0, 10.0)   # a straight tells nothing
    assert est.value == 1.0
    est = update_grip(GripEstimate(5.0), 0.001, 0.002, 0.1)  # too little curvature yet
    assert est.value == 1.0
    slippery = GripEstimate(5.0)
    for _ in range(200):
        slippery = update_grip(slippery, 0.1, 0.3, 0.05)     # a third: below MIN_GRIP
    assert slippery.value == MIN_GRIP
    for _ in range(2000):                                    # 100 m on firm ground
        slippery = update_grip(slippery, 0.3, 0.3, 0.05)
    assert slippery.value == pytest.approx(1.0, abs=1e-6)    # the old slip forgotten
    assert update_grip(GripEstimate(5.0), 0.6, 0.3, 20.0).value == MAX_GRIP
    for bad in ((float('nan'), 0.1, 0.1), (0.1, float('inf'), 0.1), (0.1, 0.1, -1.0)):
        with pytest.raises(ValueError):
            update_grip(GripEstimate(5.0), *bad)
    with pytest.raises(ValueError, match='distance'):
        GripEstimate(0.0)


def test_a_path_table_projects_as_the_turn_itself():
    # The follower's table (every tick) and the turn (its window sampled)
    # must find the same progress and errors (to the Newton steps' 1e-10 m).
    turn = plan_turn(TurnRequest('omega', 2.0, 3.25, 2.0, 'left'))
    table = PathTable.of(turn)
    rng = np.random.default_rng(3)
    for s in rng.uniform(0.0, turn.length, 40):
        p = turn.at_s(np.array([s]))
        x, y = float(p.x[0]) + rng.normal(0, 0.2), float(p.y[0]) + rng.normal(0, 0.2)
        h = float(p.heading[0]) + rng.normal(0, 0.05)
        a = project(turn, x, y, h, max(0.0, s - 0.7), 2.0)
        b = project(table, x, y, h, max(0.0, s - 0.7), 2.0)
        assert b.s == pytest.approx(a.s, abs=1e-9)
        assert b.lateral_error == pytest.approx(a.lateral_error, abs=1e-9)
        assert b.heading_error == pytest.approx(a.heading_error, abs=1e-9)


def test_the_path_tables_horizon_queries_are_its_one_point_queries():
    # A tick evaluates its horizons vectorised and its projection in plain
    # floats: the same curvature either way (joints and ends included), and
    # the bound on the curvature ahead that lets predict_miss skip the
    # deficit holds at every point ahead.
    turn = plan_turn(TurnRequest('omega', 2.0, 3.25, 2.0, 'left'))
    table = PathTable.of(turn)
    joints = np.asarray(turn.segment_starts)
    s = np.concatenate([np.linspace(-0.5, turn.length + 0.5, 601), joints, joints - 1e-13])
    kappa, dkappa = table.curvatures(s)
    for u, k, dk in zip(s, kappa, dkappa):
        assert (k, dk) == pytest.approx(table.curvature_at(u), rel=1e-15, abs=1e-15)
        assert table.point_at(u) == table.pose_at(u)[:2]
        assert np.all(np.abs(kappa[s >= u]) < table.peak_curvature(u))


def test_the_ticks_clip_and_linspace_are_numpys():
    values = np.array([-0.0, 0.0, -2.0, 0.3, 2.0, np.nan])
    for low, high in ((0.0, 1.0), (-1.0, -0.0), (-0.5, 0.5)):
        assert np.array_equal(clip(values, low, high), np.clip(values, low, high),
                              equal_nan=True)
        assert np.array_equal(np.signbit(clip(values, low, high)),
                              np.signbit(np.clip(values, low, high)))
    rng = np.random.default_rng(5)
    for _ in range(200):
        a, b = rng.uniform(-30.0, 30.0, 2)
        n = int(rng.integers(2, 400))
        assert np.array_equal(linspace(a, b, n), np.linspace(a, b, n))
