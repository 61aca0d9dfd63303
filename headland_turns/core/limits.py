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
Steering limits of the machine and the curvature bounds they impose on a turn.

A machine limits a turn three ways: its minimum turning radius Rmin
(|kappa| <= 1/Rmin), the largest angle of any steered wheel and the largest
steering rate of any steered wheel.  Through the wheel angles of eqs. (15)-(18)
(``steering``) the last two become bounds on the path:

- curvature: every wheel angle atan(a kappa / (1 - b kappa)) grows
  monotonically with |kappa|, so |delta| <= max angle A holds for
  |kappa| <= tan A / (a + b tan A), the smallest such value over the steered
  wheels (b = half the track, inner wheel).  ``kappa_max`` is the smaller of
  that and 1/Rmin.
- curvature rate: d delta/dt = d delta/d kappa * v * dkappa/dl, and
  max |d delta/d kappa| over |kappa| <= kappa_max is M
  (``max_rate_per_curvature_rate``), so |dkappa/dl| <= sigma = max rate / (v M)
  keeps every wheel's rate within the limit, at every curvature.  The bound is
  sufficient, not necessary: a transition reaches its peak dkappa/dl at mid
  curvature, where the slope is below M (``peak_wheel_rate`` tells the truth),
  so its turns peak at 74 to 90 % of the limit.  The auto planner starts
  from it and searches each candidate's exact peak (``auto``): a transition
  k1 -> k2 peaks at v (|k2 - k1| pi / (2 L)) G(k1, k2), G being the largest
  |d delta/d kappa| sin(pi s / L) over it (``transition_rate_gains``).

A trigonometric transition (eq. 3) changing curvature by dk over a length L
peaks at |dkappa/dl| = |dk| pi / (2 L), so it respects sigma when
L >= |dk| pi / (2 sigma).  Without a rate limit the planner uses the paper's
own sharpness, sigma = 1/Rmin^2: the modified U-turn's transitions (Table 1,
0 -> 1/Rmin over pi Rmin / 2) peak exactly there.

This module also checks a finished turn against the limits exactly
(``limit_violations``) and advises the highest constant speed at which a
geometry keeps every wheel within the steering-rate limit (``advise_speed``):
wheel rates scale with v, so v_max = v * max rate / peak wheel rate.
"""

from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.steering import (
    max_rate_per_curvature_rate, Vehicle, WHEELS, wheel_angles)
from headland_turns.core.validation import require_positive

#: Relative slack when comparing a turn with a bound it was built to meet.
BOUND_RTOL = 1e-9
#: Samples per transition before the peak wheel rate is refined, and the
#: Newton steps that refine it (quadratic convergence from within half a
#: sample spacing, 1/128: the value's error falls ~1e-4, 1e-8, 1e-16).
_RATE_GRID = 65
_NEWTON_STEPS = 3
#: Wheels whose largest sample is this far below the best one's are not
#: refined: between samples f exceeds them by at most ~(pi / 64)^2 / 8.
_WHEEL_SCREEN = 1e-2
#: The grid of u = s / L: (1 - cos(pi u)) / 2 and sin(pi u), shape (1, n, 1).
_GRID_U = np.linspace(0.0, 1.0, _RATE_GRID)[None, :, None]
_GRID_RISE = 0.5 * (1.0 - np.cos(np.pi * _GRID_U))
_GRID_SIN = np.sin(np.pi * _GRID_U)


@dataclass(frozen=True)
class SteeringLimits:
    """
    Limits of the steering actuators, the same for every steered wheel.

    ``max_angle`` is the largest |wheel steering angle|, rad, in (0, pi/2);
    ``max_rate`` is the largest |wheel steering rate|, rad/s.  ``None`` means
    no limit of that kind (then the curvature rate defaults to the paper's
    transition sharpness, see the module docstring).
    """

    max_angle: float | None = None
    max_rate: float | None = None

    def __post_init__(self):
        if self.max_angle is not None:
            angle = require_positive('max steering angle', self.max_angle)
            if angle >= math.pi / 2:
                raise ValueError(f'max steering angle must be < pi/2 rad (90 deg), got '
                                 f'{angle!r} rad ({math.degrees(angle):.6g} deg)')
            object.__setattr__(self, 'max_angle', angle)
        if self.max_rate is not None:
            object.__setattr__(self, 'max_rate',
                               require_positive('max steering rate', self.max_rate))

    @classmethod
    def from_degrees(cls, max_angle_deg=None, max_rate_deg_s=None) -> 'SteeringLimits':
        """Build limits given in degrees and degrees per second."""
        return cls(None if max_angle_deg is None else math.radians(max_angle_deg),
                   None if max_rate_deg_s is None else math.radians(max_rate_deg_s))


@dataclass(frozen=True)
class CurvatureBounds:
    """
    What the limits allow the path: |kappa| <= kappa_max, |dkappa/dl| <= sigma.

    ``kappa_source`` and ``sigma_source`` name the limit that sets each bound,
    for error messages and reports.
    """

    kappa_max: float
    sigma: float
    kappa_source: str = 'Rmin'
    sigma_source: str = 'paper transition sharpness 1/Rmin^2'

    def __post_init__(self):
        require_positive('curvature bound kappa_max', self.kappa_max)
        require_positive('curvature-rate bound sigma', self.sigma)

    def transition_length(self, dk: float) -> float:
        """Return the shortest transition changing curvature by ``dk`` within sigma, m."""
        return abs(dk) * math.pi / (2.0 * self.sigma)


def _steered_terms(vehicle: Vehicle):
    """Yield (lever a, half track b) of each steered wheel."""
    yield vehicle.ltf, 0.5 * vehicle.btf
    if vehicle.model == 'II':
        yield vehicle.ltr, 0.5 * vehicle.btr


def angle_curvature_limit(vehicle: Vehicle, max_angle: float) -> float:
    """
    Return the largest |kappa| at which no steered wheel exceeds ``max_angle``, 1/m.

    The inner wheel of each axle steers most; atan(a k / (1 - b k)) = A gives
    k = tan A / (a + b tan A) in closed form.
    """
    t = math.tan(max_angle)
    return min(t / (a + b * t) for a, b in _steered_terms(vehicle))


def curvature_bounds(rmin: float, speed: float, vehicle: Vehicle | None = None,
                     limits: SteeringLimits | None = None) -> CurvatureBounds:
    """
    Turn Rmin, the steering limits and the turn speed into curvature bounds.

    ``vehicle`` defaults to the paper's machine (model II), ``limits`` to none.
    Raises ValueError if the steering geometry cannot reach the resulting
    curvature at all (a turning radius inside half the steered track).
    """
    rmin = require_positive('Rmin', rmin)
    speed = require_positive('turn speed', speed)
    vehicle = Vehicle() if vehicle is None else vehicle
    limits = SteeringLimits() if limits is None else limits
    kappa_max, kappa_source = 1.0 / rmin, 'Rmin'
    if limits.max_angle is not None:
        k_angle = angle_curvature_limit(vehicle, limits.max_angle)
        if k_angle < kappa_max:
            kappa_max, kappa_source = k_angle, 'max steering angle'
    vehicle.check_curvature(kappa_max)
    if limits.max_rate is None:
        return CurvatureBounds(kappa_max, 1.0 / rmin ** 2, kappa_source)
    slope = max_rate_per_curvature_rate(vehicle, kappa_max)
    return CurvatureBounds(kappa_max, limits.max_rate / (speed * slope), kappa_source,
                           'max steering rate')


def peak_curvature(segments) -> float:
    """Return max |kappa| over a chain of segments (reached at a segment end), 1/m."""
    return max(max(abs(seg.k1), abs(seg.k2)) for seg in segments)


def peak_curvature_rate(segments) -> float:
    """Return max |dkappa/dl| over a chain of segments, |dk| pi / (2 L) per transition."""
    return max([abs(seg.k2 - seg.k1) * math.pi / (2.0 * seg.length)
                for seg in segments if seg.is_transition] or [0.0])


def within_bounds(segments, bounds: CurvatureBounds) -> bool:
    """Tell whether a chain keeps |kappa| <= kappa_max and |dkappa/dl| <= sigma."""
    return (peak_curvature(segments) <= bounds.kappa_max * (1.0 + BOUND_RTOL)
            and peak_curvature_rate(segments) <= bounds.sigma * (1.0 + BOUND_RTOL))


def curvature_jump(segments) -> tuple:
    """
    Return (largest curvature jump, 1/m, the curvature after it) along the chain.

    The chain starts from and ends on a straight pass, so a first segment
    that does not start at kappa = 0 jumps too (the classical turns do).
    """
    ks = [0.0] + [k for seg in segments for k in (seg.k1, seg.k2)] + [0.0]
    before, after = np.array(ks[0::2]), np.array(ks[1::2])
    i = int(np.argmax(np.abs(after - before)))
    return float(abs(after[i] - before[i])), float(after[i] if after[i] else before[i])


def peak_wheel_angle(turn, vehicle: Vehicle) -> tuple:
    """
    Return (largest |wheel angle| over the turn, rad, the wheel that has it).

    Exact: each wheel's angle is monotonic in kappa, and kappa is monotonic
    inside every segment, so the extremes sit at segment ends.
    """
    ks = np.array([k for seg in turn.segments for k in (seg.k1, seg.k2)])
    angles = np.abs(wheel_angles(vehicle, np.array([ks.min(), ks.max()])))
    i = int(np.argmax(angles.max(axis=0)))
    return float(angles[:, i].max()), WHEELS[i]


def _wheel_levers(vehicle: Vehicle) -> tuple:
    """
    Return (a, b) arrays of the steered wheels, in WHEELS order, shape (1, 1, n).

    |d delta/d kappa| = a / ((1 - b kappa)^2 + a^2 kappa^2) for every wheel of
    eqs. (15)-(18): the left wheels have b = +track/2, the right ones -track/2
    (the rear wheels' counter-steering only flips the sign of the rate).
    """
    a = [vehicle.ltf, vehicle.ltf]
    b = [0.5 * vehicle.btf, -0.5 * vehicle.btf]
    if vehicle.model == 'II':
        ltr = float(vehicle.ltr or 0.0)  # a number once built: None is the model's own
        a += [ltr, ltr]
        b += [0.5 * vehicle.btr, -0.5 * vehicle.btr]
    return np.array(a)[None, None, :], np.array(b)[None, None, :]


def _gain(a, b, k1, dk):
    """
    Return f(u) = |d delta/d kappa|(kappa(u)) sin(pi u) of each wheel on the grid of u.

    kappa(u) = k1 + dk (1 - cos(pi u)) / 2 is the transition of eq. (3) at
    u = s / L, so a wheel's rate there is v (|dk| pi / (2 L)) f(u).
    """
    k = k1 + dk * _GRID_RISE
    m = 1.0 - b * k
    ak = a * k
    return a * _GRID_SIN / (m * m + ak * ak)


def _refine(a, b, k1, dk, u, lo, hi) -> float:
    """
    Return the largest f(u) of one wheel near sample ``u``, by Newton's method in [lo, hi].

    Plain floats: a handful of scalar steps costs less than numpy's overhead
    on such small arrays.  f' and f'' follow by the chain rule through
    g(kappa) = a / D, D = (1 - b kappa)^2 + a^2 kappa^2, and sin(pi u).
    """
    pi = math.pi
    for _ in range(_NEWTON_STEPS):
        s, c = math.sin(pi * u), math.cos(pi * u)
        k = k1 + 0.5 * dk * (1.0 - c)
        kd1, kd2 = 0.5 * pi * dk * s, 0.5 * pi * pi * dk * c
        m = 1.0 - b * k
        d = m * m + a * a * k * k
        d1 = 2.0 * (a * a * k - b * m)
        g = a / d
        g1 = -g * d1 / d
        g2 = g * (2.0 * d1 * d1 - 2.0 * (a * a + b * b) * d) / (d * d)
        f1 = g1 * kd1 * s + pi * g * c
        f2 = (g2 * kd1 * kd1 + g1 * kd2 - pi * pi * g) * s + 2.0 * pi * g1 * kd1 * c
        if not f2 < 0.0:
            break
        u = min(max(u - f1 / f2, lo), hi)
    k = k1 + 0.5 * dk * (1.0 - math.cos(pi * u))
    return a * math.sin(pi * u) / ((1.0 - b * k) ** 2 + (a * k) ** 2)


def transition_rate_gains(vehicle: Vehicle, k1, k2) -> tuple:
    """
    Return (G, wheel index) of each transition k1 -> k2: max over u and wheels of f(u).

    G (m) is the largest |d delta/d kappa| sin(pi u) over the transition
    (``_gain``), so a transition of length L driven at v peaks at a wheel
    rate v (|k2 - k1| pi / (2 L)) G: linear in the curvature rate for fixed
    end curvatures.  The largest of _RATE_GRID samples of every wheel that
    could hold the maximum is refined by Newton's method on f'(u) = 0 inside
    its neighbouring samples, to ~1e-15 relative; a refined value is kept
    only if it beats the samples, so G never exceeds the true maximum.
    """
    k1s = [float(k) for k in np.ravel(k1)]
    dks = [float(k) - k0 for k, k0 in zip(np.ravel(k2), k1s)]
    a, b = _wheel_levers(vehicle)
    h = 1.0 / (_RATE_GRID - 1)
    f = _gain(a, b, np.array(k1s)[:, None, None], np.array(dks)[:, None, None])
    i = np.argmax(f, axis=1)
    grid = f.max(axis=1)
    screen = grid.max(axis=1) * (1.0 - _WHEEL_SCREEN)
    levers = list(zip(a.ravel().tolist(), b.ravel().tolist()))
    gains, wheels = [], []
    for t, (k0, dk) in enumerate(zip(k1s, dks)):
        best, wheel = -1.0, 0
        for w in np.flatnonzero(grid[t] >= screen[t]).tolist():
            j = int(i[t, w])
            value = max(float(grid[t, w]), _refine(
                *levers[w], k0, dk, j * h, max(j - 1, 0) * h, min(j + 1, _RATE_GRID - 1) * h))
            if value > best:
                best, wheel = value, w
        gains.append(best)
        wheels.append(wheel)
    return np.array(gains), np.array(wheels, dtype=int)


def peak_transition_rate(segments, speed: float, vehicle: Vehicle) -> tuple:
    """
    Return (largest |wheel steering rate| over the transitions of a chain, rad/s, wheel).

    Straights and arcs have no rate; a jump between segments is not looked
    at (``peak_wheel_rate`` is).  A half turn gives the whole turn's peak:
    its mirror drives the same transitions backwards, at the same rates.
    """
    trans = [seg for seg in segments if seg.is_transition]
    if not trans:
        return 0.0, WHEELS[0]
    gains, wheels = transition_rate_gains(vehicle, [s.k1 for s in trans],
                                          [s.k2 for s in trans])
    amp = np.array([abs(s.k2 - s.k1) * math.pi / (2.0 * s.length) for s in trans])
    rates = speed * amp * gains
    j = int(np.argmax(rates))
    return float(rates[j]), WHEELS[int(wheels[j])]


def peak_wheel_rate(turn, vehicle: Vehicle) -> tuple:
    """
    Return (largest |wheel steering rate| over the turn, rad/s, the wheel).

    Rates vanish on straights and arcs; on each transition the largest of a
    dense sampling is refined by Newton's method on the analytic derivative
    (``transition_rate_gains``), to ~1e-15 relative.  A curvature jump
    anywhere, also from or onto the straight passes (kappa = 0 there), needs
    an infinite rate.
    """
    jump = curvature_jump(turn.segments)
    if jump[0] > 0.0:
        angles = np.abs(wheel_angles(vehicle, np.array([jump[1]])))[0]
        return math.inf, WHEELS[int(np.argmax(angles))]
    return peak_transition_rate(turn.segments, turn.speed, vehicle)


def limit_violations(turn, rmin: float, vehicle: Vehicle | None = None,
                     limits: SteeringLimits | None = None) -> tuple:
    """
    Check a planned turn against Rmin and the steering limits, exactly.

    Returns one message per broken limit, naming it and the excess; an empty
    tuple means the turn is drivable.  ``vehicle`` defaults to the paper's.
    """
    vehicle = Vehicle() if vehicle is None else vehicle
    limits = SteeringLimits() if limits is None else limits
    out = []
    kappa = peak_curvature(turn.segments)
    if kappa > (1.0 + BOUND_RTOL) / rmin:
        out.append(f'Rmin: the turn bends to a radius of {1 / kappa:.6g} m, '
                   f'{rmin - 1 / kappa:.6g} m inside Rmin = {rmin:.6g} m')
    if limits.max_angle is not None:
        angle, wheel = peak_wheel_angle(turn, vehicle)
        if angle > limits.max_angle * (1.0 + BOUND_RTOL):
            out.append(f'max steering angle: wheel {wheel} needs {angle:.6g} rad '
                       f'({math.degrees(angle):.4g} deg), {angle - limits.max_angle:.6g} rad '
                       f'more than {limits.max_angle:.6g} rad')
    if limits.max_rate is not None:
        rate, wheel = peak_wheel_rate(turn, vehicle)
        if math.isinf(rate):
            out.append(f'max steering rate: the curvature jumps by '
                       f'{curvature_jump(turn.segments)[0]:.6g} 1/m, which needs an infinite '
                       f'steering rate (wheel {wheel}); the machine would have to stop')
        elif rate > limits.max_rate * (1.0 + BOUND_RTOL):
            out.append(f'max steering rate: wheel {wheel} needs {rate:.6g} rad/s '
                       f'({math.degrees(rate):.4g} deg/s) at {turn.speed:.6g} m/s, '
                       f'{rate / limits.max_rate:.4g} times the limit of '
                       f'{limits.max_rate:.6g} rad/s; at most '
                       f'{turn.speed * limits.max_rate / rate:.6g} m/s keeps it')
    return tuple(out)


def advise_speed(turn, vehicle: Vehicle | None, max_rate: float) -> float:
    """
    Return the highest constant speed at which this geometry keeps every wheel rate, m/s.

    Wheel rates are d delta/d kappa * v * dkappa/dl, linear in v for a fixed
    path, so v_max = v * max_rate / (peak wheel rate at v).  Zero for a turn
    whose curvature jumps (the classical turns): only a stop drives a jump.
    """
    max_rate = require_positive('max steering rate', max_rate)
    rate, _ = peak_wheel_rate(turn, Vehicle() if vehicle is None else vehicle)
    if math.isinf(rate):
        return 0.0
    return math.inf if rate == 0.0 else turn.speed * max_rate / rate
