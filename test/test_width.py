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

"""Working-width solves: ranges, monotonicity, agreement with the segment chain."""

import math

from hypothesis import given, settings, strategies as st
import mpmath
import numpy as np
import pytest

from headland_turns.core import manoeuvres, width
from headland_turns.core.turn import chain
from paper import RMIN


def _chain_width(theta, rmin):
    return 2.0 * (rmin - chain(manoeuvres.omega_turn_half(rmin, theta)[:3]).y[-1])


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(1e-4, math.radians(18.9)), rmin=st.floats(0.5, 20.0))
def test_fast_width_matches_segment_chain(theta, rmin):
    assert width.omega_width(theta, rmin) == pytest.approx(_chain_width(theta, rmin),
                                                           abs=1e-12 * rmin)


@settings(max_examples=40, deadline=None)
@given(theta=st.floats(1e-6, math.radians(18.9)), rmin=st.floats(0.5, 20.0))
def test_omega_joints_from_the_width_nodes_are_the_chained_joints(theta, rmin):
    # The planner takes the Omega half's joints from the width solve's nodes;
    # they are the segment chain's to the rounding of the phases (a few ulps
    # of coordinates up to about 4 Rmin).
    half = manoeuvres.omega_turn_half(rmin, theta)
    fast, chained = width.omega_half_joints(half), chain(half)
    assert fast.s == chained.s and fast.heading == chained.heading
    assert fast.x == pytest.approx(chained.x, rel=0.0, abs=4e-15 * rmin)
    assert fast.y == pytest.approx(chained.y, rel=0.0, abs=4e-15 * rmin)


def test_fast_width_matches_30_digit_algorithm1_integrals():
    mpmath.mp.dps = 30
    theta = mpmath.radians(mpmath.mpf('15.65'))
    k = 1 / mpmath.mpf(RMIN)
    L1 = 2 * RMIN * theta
    L3 = 4 * RMIN * theta

    def phase(th0, sign, L, u, mean_sign):
        return th0 + sign * k / 2 * (u + mean_sign * L / mpmath.pi * mpmath.sin(mpmath.pi * u / L))

    y = mpmath.quad(lambda u: mpmath.sin(phase(0, 1, L1, u, -1)), [0, L1])
    y += mpmath.quad(lambda u: mpmath.sin(phase(theta, 1, L1, u, 1)), [0, L1])
    y += mpmath.quad(lambda u: mpmath.sin(phase(2 * theta, -1, L3, u, -1)), [0, L3])
    expected = float(2 * (RMIN - y))
    assert width.omega_width(float(theta), RMIN) == pytest.approx(expected, abs=1e-13)


def test_omega_width_falls_strictly_from_2_rmin():
    thetas = np.linspace(0.0, manoeuvres.OMEGA_THETA_MAX, 500)
    w = np.array([width.omega_width(t, RMIN) for t in thetas])
    assert w[0] == pytest.approx(2 * RMIN)
    assert np.all(np.diff(w) < 0.0)


@settings(max_examples=40, deadline=None)
@given(fraction=st.floats(1e-6, 1.0 - 1e-9, exclude_max=True), rmin=st.floats(0.5, 20.0))
def test_theta_solve_hits_the_width_to_machine_precision(fraction, rmin):
    w = 2.0 * rmin * fraction
    theta = width.omega_theta(w, rmin)
    assert 0.0 < theta < manoeuvres.OMEGA_THETA_MAX + 1e-12
    assert width.omega_width(theta, rmin) == pytest.approx(w, abs=2e-14 * rmin)
    # 1e-12 rad: the width it gives is indistinguishable from one 1e-12 rad away.
    slope = abs(width.omega_width(theta + 1e-7, rmin) - width.omega_width(theta - 1e-7, rmin))
    assert abs(width.omega_width(theta, rmin) - w) <= slope / 2e-7 * 1e-12 + 1e-14 * rmin


def test_newton_solve_agrees_with_brent_over_the_whole_range():
    # Newton from the table must land where a bracketing solve lands, also
    # next to both ends of the range, where the table is least helpful.
    from scipy.optimize import brentq
    ws = np.concatenate((np.geomspace(1e-9, 1e-2, 50), np.linspace(0.01, 6.49, 400),
                         2 * RMIN * (1.0 - np.geomspace(1e-3, 1e-12, 50))))
    for w in ws:
        expected = brentq(lambda th: width.omega_width(th, RMIN) - w, 0.0,
                          width.OMEGA_THETA_BRACKET, xtol=1e-15, rtol=1e-15)
        theta = width.omega_theta(w, RMIN)
        # As good a root as Brent's: next to 2 Rmin, W is flat in theta (dW/dtheta
        # -> 0), so there the widths agree, not the angles; W = 2 Rmin (1 - ...)
        # is good to the ulps of 2 Rmin.  Where W is steep, one ulp of theta
        # moves W by more than that: the two may land an ulp apart.
        ulp_step = abs(width.omega_width(expected + np.spacing(expected), RMIN)
                       - width.omega_width(expected, RMIN))
        assert abs(width.omega_width(theta, RMIN) - w) <= (
            abs(width.omega_width(expected, RMIN) - w) + ulp_step
            + 4 * np.spacing(2 * RMIN)), w
        assert theta == pytest.approx(expected, abs=2e-15 + 1e-9 * (w > 6.4)), w


@pytest.mark.parametrize('w', [6.5, 7.0, 11.9])
def test_gap_between_the_paper_turns_is_refused_with_the_range(w):
    with pytest.raises(ValueError, match=r'0 < W < 2 Rmin = 6\.5 m'):
        width.omega_theta(w, RMIN)
    with pytest.raises(ValueError, match=r'>= 11\.9338 m'):
        width.u_turn_l3(w, RMIN)


@pytest.mark.parametrize('bad', [0.0, -1.0, float('nan'), float('inf')])
def test_width_must_be_positive_and_finite(bad):
    with pytest.raises(ValueError, match='working width'):
        width.u_turn_l3(bad, RMIN)
    with pytest.raises(ValueError, match='working width'):
        width.omega_theta(bad, RMIN)


def test_algorithm1_gives_up_with_a_reason():
    with pytest.raises(ValueError, match='did not reach'):
        width.algorithm1(0.0, math.radians(1.0), RMIN, 1.0, -1e9, max_iterations=5)
