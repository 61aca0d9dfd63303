"""Odometry-indexed following: projection onto the turn and the curvature feedback."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.tracking import commanded_curvature, FeedbackGains, feedforward, project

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
    """Drive a kinematic point with exact arc steps under odometry-indexed control."""
    x, y, th = 0.0, offset, 0.0
    s, kappa_applied, t = 0.0, 0.0, 0.0
    v = turn.speed * speed_scale
    while s < turn.length - 1e-6 and t < 3 * turn.duration:
        prog = project(turn, x, y, th, s, 2.0)
        s = prog.s
        kappa_ff, _ = feedforward(turn, s, v * lag)
        cmd = commanded_curvature(prog, gains, 1.0 / 3.25, kappa_ff)
        kappa_applied += (cmd - kappa_applied) * (1.0 if lag == 0 else min(1.0, dt / lag))
        ds = v * dt
        half = 0.5 * kappa_applied * ds
        chord = ds * np.sinc(half / np.pi)
        x += chord * math.cos(th + half)
        y += chord * math.sin(th + half)
        th += kappa_applied * ds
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
