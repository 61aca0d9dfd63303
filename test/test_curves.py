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

"""Transition curves, arcs and straights: closed forms and quadrature (eqs. 3-8)."""

import math

from hypothesis import given, settings, strategies as st
import mpmath
import numpy as np
import pytest

from headland_turns.core.curves import (
    arc, chord, CHORD_SERIES_BELOW, Segment, straight, transition)


def _mp_position(seg, s, theta0):
    """Position by 30-digit adaptive quadrature of eqs. (7)-(8)."""
    mpmath.mp.dps = 30
    k1, k2, L = mpmath.mpf(seg.k1), mpmath.mpf(seg.k2), mpmath.mpf(seg.length)

    def th(u):
        return (theta0 + (k1 + k2) / 2 * u
                - (k2 - k1) / 2 * L / mpmath.pi * mpmath.sin(mpmath.pi * u / L))

    x = mpmath.quad(lambda u: mpmath.cos(th(u)), [0, s])
    y = mpmath.quad(lambda u: mpmath.sin(th(u)), [0, s])
    return float(x), float(y)


@settings(max_examples=25, deadline=None)
@given(length=st.floats(0.1, 40.0), k1=st.floats(-1.0, 1.0), k2=st.floats(-1.0, 1.0),
       frac=st.floats(0.0, 1.0), theta0=st.floats(-7.0, 7.0))
def test_transition_position_matches_30_digit_integral(length, k1, k2, frac, theta0):
    if abs(k1 - k2) < 1e-6:
        k2 = k1 + 0.5
    seg = transition(length, k1, k2)
    s = frac * length
    dx, dy = seg.displacement(np.array([s]), theta0)
    ex, ey = _mp_position(seg, s, theta0)
    assert abs(dx[0] - ex) < 1e-9 and abs(dy[0] - ey) < 1e-9
    # The quadrature is in fact far better than the 1e-9 m asked for.
    assert math.hypot(dx[0] - ex, dy[0] - ey) < 1e-12 * max(1.0, length)


def test_transition_curvature_ends_and_rate_vanish_at_ends():
    seg = transition(5.0, 0.1, -0.3)
    assert seg.kappa(0.0) == pytest.approx(0.1, abs=1e-15)
    assert seg.kappa(5.0) == pytest.approx(-0.3, abs=1e-15)
    assert seg.dkappa_dl(np.array([0.0, 5.0])) == pytest.approx([0.0, 0.0], abs=1e-15)


def test_heading_is_the_integral_of_curvature():
    seg = transition(4.0, 0.0, 0.25)
    s = np.linspace(0.0, 4.0, 9)
    integral = [mpmath.quad(lambda u: float(seg.kappa(np.array(float(u)))), [0, x]) for x in s]
    assert seg.heading(s) == pytest.approx(np.array(integral, dtype=float), abs=1e-13)
    assert seg.heading_change == pytest.approx(0.5 * 0.25 * 4.0)


def test_curvature_rate_is_the_derivative_of_curvature():
    seg = transition(3.0, -0.2, 0.3)
    s = np.linspace(0.1, 2.9, 15)
    h = 1e-6
    numeric = (seg.kappa(s + h) - seg.kappa(s - h)) / (2 * h)
    assert seg.dkappa_dl(s) == pytest.approx(numeric, abs=1e-8)
    numeric2 = (seg.dkappa_dl(s + h) - seg.dkappa_dl(s - h)) / (2 * h)
    assert seg.d2kappa_dl2(s) == pytest.approx(numeric2, abs=1e-7)


def test_arc_and_straight_closed_forms():
    r = 3.25
    seg = arc(math.pi * r / 2, 1.0 / r)
    dx, dy = seg.displacement(np.array([seg.length]), 0.0)
    assert (dx[0], dy[0]) == pytest.approx((r, r), abs=1e-14)
    dx, dy = straight(2.0).displacement(np.array([2.0]), math.pi / 2)
    assert (dx[0], dy[0]) == pytest.approx((0.0, 2.0), abs=1e-15)


def _mp_chord(length, kappa):
    """Return 2 sin(kappa L / 2) / kappa (L on a straight) to 30 digits."""
    mpmath.mp.dps = 30
    L, k = mpmath.mpf(length), mpmath.mpf(kappa)
    return float(L if k == 0 else 2 * mpmath.sin(k * L / 2) / k)


CURVATURES = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([0.0, -0.0, 1e-300]),
                       st.floats(1e-9, 1e-3).map(lambda k: k * CHORD_SERIES_BELOW * 1e3))


@settings(max_examples=200, deadline=None)
@given(length=st.floats(0.0, 50.0), kappa=CURVATURES)
def test_chord_matches_30_digits_on_both_sides_of_its_series(length, kappa):
    c = chord(length, kappa)
    assert type(c) is float
    # A few ulps, of the chord or, where the arc nears whole turns and the
    # chord 0, of the length (the rounding of kappa L / 2 then dominates).
    assert c == pytest.approx(_mp_chord(length, kappa), rel=4e-16, abs=1e-15 * length)


@settings(max_examples=100, deadline=None)
@given(pairs=st.lists(st.tuples(st.floats(0.0, 50.0), CURVATURES), min_size=1, max_size=30))
def test_chord_of_arrays_gives_the_scalar_values_bit_for_bit(pairs):
    lengths, kappas = (np.array(v) for v in zip(*pairs))
    got = chord(lengths, kappas)
    assert isinstance(got, np.ndarray) and got.shape == lengths.shape
    assert got.tolist() == [chord(float(a), float(b)) for a, b in pairs]


def test_chord_of_a_straight_is_its_length_and_of_a_half_circle_its_diameter():
    assert chord(7.5, 0.0) == 7.5 and chord(np.array([0.0, 7.5]), 0.0).tolist() == [0.0, 7.5]
    assert chord(math.pi * 2.0, 0.5) == pytest.approx(4.0, rel=1e-15)
    assert chord(math.pi * 2.0, -0.5) == chord(math.pi * 2.0, 0.5)


@settings(max_examples=50, deadline=None)
@given(length=st.floats(0.01, 40.0), kappa=CURVATURES, theta0=st.floats(-7.0, 7.0))
def test_an_arc_ends_where_its_joint_says_bit_for_bit(length, kappa, theta0):
    """The sampled end of an arc and its chained joint are one formula, not two."""
    seg = arc(length, kappa)
    dx, dy = seg.displacement(np.array([length]), theta0)
    assert (dx[0], dy[0]) == seg.end_displacement(theta0)


@pytest.mark.parametrize('bad', [
    dict(length=-1.0), dict(length=float('nan')), dict(length=1.0, k1=float('inf')),
    dict(length=1.0, k2='0.1')])
def test_segment_refuses_bad_numbers(bad):
    with pytest.raises(ValueError, match='segment'):
        Segment(**bad)


def test_transition_needs_different_curvatures_and_positive_length():
    with pytest.raises(ValueError, match='k1 != k2'):
        transition(1.0, 0.2, 0.2)
    with pytest.raises(ValueError, match='> 0'):
        transition(0.0, 0.0, 0.2)
