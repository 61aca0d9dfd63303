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
  curvature, where the slope is below M (``peak_wheel_rate`` tells the truth).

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
from scipy.optimize import minimize_scalar

from headland_turns.core.steering import (
    max_rate_per_curvature_rate, Vehicle, WHEELS, wheel_angles, wheel_rates)
from headland_turns.core.validation import require_positive

#: Relative slack when comparing a turn with a bound it was built to meet.
BOUND_RTOL = 1e-9
#: Samples per transition before the peak wheel rate is refined.
_RATE_GRID = 129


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


def peak_wheel_rate(turn, vehicle: Vehicle) -> tuple:
    """
    Return (largest |wheel steering rate| over the turn, rad/s, the wheel).

    Rates vanish on straights and arcs; on each transition the rate is
    sampled densely and its largest sample refined by a bounded scalar search,
    which converges to ~1e-10 relative.  A curvature jump anywhere, also from
    or onto the straight passes (kappa = 0 there), needs an infinite rate.
    """
    jump = curvature_jump(turn.segments)
    if jump[0] > 0.0:
        angles = np.abs(wheel_angles(vehicle, np.array([jump[1]])))[0]
        return math.inf, WHEELS[int(np.argmax(angles))]
    best, best_wheel = 0.0, WHEELS[0]
    u = np.linspace(0.0, 1.0, _RATE_GRID)
    for seg in turn.segments:
        if not seg.is_transition:
            continue

        def rate(fraction, seg=seg):
            s = np.atleast_1d(fraction) * seg.length
            return np.abs(wheel_rates(vehicle, seg.kappa(s), seg.dkappa_dl(s) * turn.speed))

        grid = rate(u)
        # Plain ints: they index the grid, the wheels and the bounds of u.
        i, w = map(int, np.unravel_index(int(np.argmax(grid)), grid.shape))
        lo, hi = u[max(i - 1, 0)], u[min(i + 1, len(u) - 1)]
        res = minimize_scalar(lambda f, w=w: -float(rate(f)[0, w]), bounds=(lo, hi),
                              method='bounded', options={'xatol': 1e-12})
        value = max(float(grid[i, w]), -float(res.fun))
        if value > best:
            best, best_wheel = value, WHEELS[w]
    return best, best_wheel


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
