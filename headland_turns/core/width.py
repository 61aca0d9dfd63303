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
Working-width solves: the free parameter of each turn for a set width Wset.

- Modified U-turn (section 3): L3 = Wset/2 - y_P2, closed form (eq. 19).
  y_P2 = 1.83597... Rmin, so the turn exists for Wset >= 3.67195 Rmin.
- Modified Omega-turn: W(theta) = 2 (Rmin - y_P3) (eq. 20) falls strictly from
  2 Rmin at theta -> 0 to 0 at theta = 18.9678 deg, so theta for a given Wset
  is found by Newton's method from a table (Brent's as the fallback) to
  machine precision.
- ``algorithm1`` is the paper's Algorithm 1 exactly as printed: a linear search
  in steps of dtheta, with the y-integrals taken over time at speed v.  It is
  kept to reproduce the paper's numbers and as the baseline of ``bench/``.
"""

import bisect
from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.curves import chord, GAUSS_NODES, GAUSS_WEIGHTS
from headland_turns.core.manoeuvres import u_turn_half
from headland_turns.core.solvers import brentq, quad
from headland_turns.core.turn import chain, Joints
from headland_turns.core.validation import require_finite, require_positive


_UNIT_NODES = 0.5 * (GAUSS_NODES + 1.0)
_UNIT_WEIGHTS = 0.5 * GAUSS_WEIGHTS
_G = _UNIT_NODES - np.sin(np.pi * _UNIT_NODES) / np.pi
_H = _UNIT_NODES + np.sin(np.pi * _UNIT_NODES) / np.pi
#: The Omega-turn's three transition phases per unit theta, and their weights
#: (the third transition is twice as long).
_PHASE = np.concatenate((_G, 1.0 + _H, 2.0 * (1.0 - _G)))
_PHASE_WEIGHTS = np.concatenate((_UNIT_WEIGHTS, _UNIT_WEIGHTS, 2.0 * _UNIT_WEIGHTS))

_PHASE_SLOPE_WEIGHTS = _PHASE * _PHASE_WEIGHTS

#: The same nodes twice, shifted by pi/2 the first time (cos as a sine), and
#: the matrix that sums each transition's cosines, then its sines, with the
#: unit weights: the Omega half's joints in one sine and one product.
_JOINT_PHASE = np.concatenate((_PHASE, _PHASE))
_JOINT_SHIFT = np.concatenate((np.full(_PHASE.size, 0.5 * np.pi), np.zeros(_PHASE.size)))
_JOINT_SUMS = np.kron(np.eye(6), _UNIT_WEIGHTS[:, None])
#: The matrix that takes the width's slope sum from the cosines and its
#: sine sum from the sines of the same vector (Newton's method on theta).
_NEWTON_SUMS = np.zeros((_JOINT_PHASE.size, 2))
_NEWTON_SUMS[:_PHASE.size, 0] = _PHASE_SLOPE_WEIGHTS
_NEWTON_SUMS[_PHASE.size:, 1] = _PHASE_WEIGHTS

#: Upper end of theta's bracket: just past OMEGA_THETA_MAX, where W < 0.
OMEGA_THETA_BRACKET = math.radians(19.0)
#: Newton's method stops at a step this small (rad), or after so many steps.
_NEWTON_XTOL = 1e-15
_NEWTON_STEPS = 8


def u_turn_y_p2(rmin: float) -> float:
    """Return y_P2, the y where the U-turn's transition pair ends, m."""
    return chain(u_turn_half(rmin, 0.0)[:2]).y[-1]


def u_turn_min_width(rmin: float) -> float:
    """Smallest working width of the modified U-turn (L3 = 0), m."""
    return 2.0 * u_turn_y_p2(rmin)


def u_turn_l3(width: float, rmin: float) -> float:
    """Straight length L3 = Wset/2 - y_P2 that gives working width ``width``."""
    require_positive('working width', width)
    l3 = 0.5 * width - u_turn_y_p2(rmin)
    if l3 < 0.0:
        raise ValueError(
            f'the modified U-turn reaches working widths >= {u_turn_min_width(rmin):.6g} m '
            f'(3.67195 Rmin) at Rmin = {rmin:.6g} m, got {width:.6g} m; '
            f'use the Omega-turn below 2 Rmin = {2 * rmin:.6g} m or the auto planner')
    return l3


def omega_width(theta: float, rmin: float) -> float:
    """
    Return the working width W = 2 (Rmin - y_P3) of the Omega-turn with swing-out ``theta``.

    The three transitions of Algorithm 1 in the unit variable u = l/L_i, where
    their headings are theta g(u), theta (1 + h(u)) and 2 theta (1 - g(u)) with
    g = u - sin(pi u)/pi, h = u + sin(pi u)/pi, and L1 = L2 = L3/2 = 2 theta Rmin:

        y_P3 = 2 theta Rmin * int_0^1 [sin(theta g) + sin(theta (1 + h))
                                       + 2 sin(2 theta (1 - g))] du

    Every phase is theta times a fixed function of u, so on fixed Gauss-Legendre
    nodes the whole width is one dot product: cheap enough for a root finder.
    test_width checks it against the segment chain and a 30-digit integral.
    """
    require_finite('swing-out angle theta', theta)
    return _omega_width(theta, require_positive('Rmin', rmin))


def _omega_width(theta, rmin):
    return 2.0 * rmin * (1.0 - 2.0 * theta * float(np.sin(theta * _PHASE) @ _PHASE_WEIGHTS))


def _omega_ratio_and_slope(theta):
    """Return W / Rmin at ``theta`` and its derivative, from the same nodes."""
    # One sine over the nodes and the nodes shifted by pi/2 (their cosines),
    # and one product for both sums: on 60 nodes numpy's per-call cost is the
    # price, not the arithmetic.
    slope, sines = np.dot(np.sin(theta * _JOINT_PHASE + _JOINT_SHIFT), _NEWTON_SUMS).tolist()
    return 2.0 - 4.0 * theta * sines, -4.0 * (sines + theta * slope)


def _omega_table(thetas):
    """Return W / Rmin and dW/dtheta / Rmin at every one of ``thetas`` (one numpy pass)."""
    phase = thetas[:, None] * _PHASE
    sines = np.sin(phase) @ _PHASE_WEIGHTS
    slope = np.cos(phase) @ _PHASE_SLOPE_WEIGHTS
    return 2.0 - 4.0 * thetas * sines, -4.0 * (sines + thetas * slope)


#: W / Rmin and its slope on a grid of theta (W falls strictly), to start
#: Newton's method so close that its first step is below _NEWTON_XTOL.
_GUESS_THETA = np.linspace(0.0, OMEGA_THETA_BRACKET, 4097)
_GUESS_RATIO, _GUESS_SLOPE = _omega_table(_GUESS_THETA)
#: The same table as plain floats, by -ratio rising (theta rising), for the
#: cubic guess: (-W / Rmin, theta, dtheta / dW * Rmin) where the slope is finite.
_GUESS = (tuple((-_GUESS_RATIO[1:]).tolist()), tuple(_GUESS_THETA[1:].tolist()),
          tuple((1.0 / _GUESS_SLOPE[1:]).tolist()))


def _theta_guess(ratio):
    """
    Return theta near W / Rmin = ``ratio``, by cubic Hermite interpolation of the table.

    theta(W) has the slope 1 / (dW/dtheta) at each node, so the cubic through
    two neighbours of this fine table is within about 1e-16 rad, where a
    line through a coarse one was within 1e-6: Newton's method then mostly
    stops at its first step, not its third or fourth.  Near theta = 0
    (W -> 2 Rmin), where dW/dtheta -> 0, the line does.
    """
    keys, thetas, slopes = _GUESS
    i = bisect.bisect_right(keys, -ratio) - 1
    if i < 0 or i >= len(keys) - 1:
        return float(np.interp(-ratio, -_GUESS_RATIO, _GUESS_THETA))
    x0, x1 = keys[i], keys[i + 1]
    h = x1 - x0
    t = (-ratio - x0) / h
    # Hermite basis on [0, 1]; the slopes are d theta / d(-ratio).
    h00, h10 = (1.0 + 2.0 * t) * (1.0 - t) ** 2, t * (1.0 - t) ** 2
    h01, h11 = t * t * (3.0 - 2.0 * t), t * t * (t - 1.0)
    return (h00 * thetas[i] + h01 * thetas[i + 1]
            - h * (h10 * slopes[i] + h11 * slopes[i + 1]))


def omega_theta(width: float, rmin: float) -> float:
    """
    Swing-out angle theta (rad) that gives working width ``width``, to ~1e-15 rad.

    W / Rmin depends on theta alone, so Newton's method on it starts from a
    table of that ratio; should it ever fail to settle, Brent's method on the
    whole bracket decides.
    """
    require_positive('working width', width)
    require_positive('Rmin', rmin)
    if width >= 2.0 * rmin:
        raise ValueError(
            f'the modified Omega-turn reaches working widths 0 < W < 2 Rmin = '
            f'{2 * rmin:.6g} m at Rmin = {rmin:.6g} m, got {width:.6g} m; '
            f'use the U-turn from {3.67195 * rmin:.6g} m or the auto planner')
    ratio = width / rmin
    theta = _theta_guess(ratio)
    for _ in range(_NEWTON_STEPS):
        value, slope = _omega_ratio_and_slope(theta)
        step = (value - ratio) / slope
        theta -= step
        if abs(step) <= _NEWTON_XTOL:
            if 0.0 < theta < OMEGA_THETA_BRACKET:
                return theta
            break
    return brentq(lambda th: _omega_width(th, rmin) - width, 0.0, OMEGA_THETA_BRACKET,
                  xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)


def omega_half_joints(half: tuple) -> Joints:
    """
    Return ``chain(half)`` for the Omega half ``manoeuvres.omega_turn_half(rmin, theta)``.

    Its three transitions are theta times the fixed phases of the width solve
    (``omega_width``), so their end displacements come from those nodes in
    one sine and one matrix product, where ``chain`` loops over the segments;
    the arc's chord and the headings are chained as ``chain`` chains them.
    Both are the same 20-point Gauss-Legendre rule on the same phases (the
    rounding of the phases differs by an ulp); test_width checks that they agree.
    """
    t1, t2, t3, loop = half
    theta = 0.5 * t1.k2 * t1.length
    sums = np.dot(np.sin(theta * _JOINT_PHASE + _JOINT_SHIFT), _JOINT_SUMS).tolist()
    s1 = t1.length
    s2 = s1 + t2.length
    s3 = s2 + t3.length
    h1 = t1.heading_change
    h2 = h1 + t2.heading_change
    h3 = h2 + t3.heading_change
    x1, y1 = sums[0] * t1.length, sums[3] * t1.length
    x2, y2 = x1 + sums[1] * t2.length, y1 + sums[4] * t2.length
    x3, y3 = x2 + sums[2] * t3.length, y2 + sums[5] * t3.length
    c = chord(loop.length, loop.k1)
    mid = h3 + 0.5 * loop.k1 * loop.length
    return Joints((0.0, s1, s2, s3, s3 + loop.length), (0.0, h1, h2, h3, h3 + loop.heading_change),
                  (0.0, x1, x2, x3, x3 + c * math.cos(mid)),
                  (0.0, y1, y2, y3, y3 + c * math.sin(mid)))


@dataclass(frozen=True)
class Algorithm1Result:
    """What the paper's Algorithm 1 returns: theta, its width and the loop count."""

    theta: float
    width: float
    iterations: int

    @property
    def theta_deg(self) -> float:
        """Return the swing-out angle in degrees, as the paper prints it."""
        return math.degrees(self.theta)


def algorithm1(theta_init: float, dtheta: float, rmin: float, v: float, wset: float,
               max_iterations: int = 100_000) -> Algorithm1Result:
    """
    Algorithm 1 of the paper, as printed (angles in rad).

    Starting from ``theta_init``, theta grows by ``dtheta`` until the width
    W = 2 (Rmin - y_P3) is <= Wset.  The three y-integrals are taken over time
    with l = v t, by adaptive quadrature as Mathcad would.
    """
    require_finite('theta_init', theta_init)
    require_positive('dtheta', dtheta)
    require_positive('Rmin', rmin)
    require_positive('speed v', v)
    require_finite('Wset', wset)
    kappa = 1.0 / rmin
    theta = theta_init
    for iteration in range(1, max_iterations + 1):
        theta = theta + dtheta
        width = 2.0 * (rmin - _algorithm1_y_p3(theta, kappa, rmin, v))
        if width <= wset:
            return Algorithm1Result(theta, width, iteration)
    raise ValueError(f'Algorithm 1 did not reach W <= {wset!r} m in {max_iterations} '
                     f'iterations from theta_init = {theta_init!r} rad')


def _algorithm1_y_p3(theta, kappa, rmin, v):
    """Take the three time integrals of Algorithm 1 for y_P3."""
    lengths = (2 * rmin * theta, 2 * rmin * theta, 2 * rmin * 2 * theta)
    t1 = lengths[0] / v
    t2 = t1 + lengths[1] / v
    t3 = t2 + lengths[2] / v
    pi = math.pi

    def seg1(t):
        return math.sin(kappa / 2 * (v * t - lengths[0] / pi * math.sin(pi * v * t / lengths[0])))

    def seg2(t):
        u = t - t1
        return math.sin(theta + kappa / 2 * (v * u + lengths[1] / pi
                                             * math.sin(pi * v * u / lengths[1])))

    def seg3(t):
        u = t - t2
        return math.sin(2 * theta - kappa / 2 * (v * u - lengths[2] / pi
                                                 * math.sin(pi * v * u / lengths[2])))

    y_p1 = v * quad(seg1, 0.0, t1)[0]
    y_p2 = y_p1 + v * quad(seg2, t1, t2)[0]
    return y_p2 + v * quad(seg3, t2, t3)[0]
