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
Wheel steering angles of the two machines of the paper (eqs. 15-18, Figure 5).

Model I steers the front axle only; model II steers every wheel, the rear
wheels counter-steering.  With R = 1/kappa the signed turning radius of the
reference point OT, written in kappa so that it is exact on straights:

    delta_FL =  atan(LTF kappa / (1 - kappa BTF/2))
    delta_FR =  atan(LTF kappa / (1 + kappa BTF/2))
    delta_RL = -atan(LTR kappa / (1 - kappa BTR/2))     (model II only)
    delta_RR = -atan(LTR kappa / (1 + kappa BTR/2))     (model II only)

A positive angle steers the wheel to the left (REP-103).  The rates follow by
the chain rule, d delta/dt = d delta/d kappa * v dkappa/dl, with
d/dkappa atan(a k / (1 - b k)) = a / ((1 - b k)^2 + a^2 k^2).
"""

from dataclasses import dataclass
import functools
import math

import numpy as np

from headland_turns.core.validation import require_choice, require_positive

#: Wheel order used in every array and message: front-left, front-right,
#: rear-left, rear-right.
WHEELS = ('fl', 'fr', 'rl', 'rr')
#: The paper's reference point to rear axle of model II, m.
PAPER_LTR = 0.8


@dataclass(frozen=True)
class Vehicle:
    """
    The machine's steering geometry (Figure 5), metres.

    ``ltf`` and ``ltr`` are the longitudinal distances from the reference point
    OT's normal through the instantaneous centre O to the front and rear axle;
    ``btf`` and ``btr`` are the front and rear track widths.  ``model`` is
    ``'I'`` (front-axle steering) or ``'II'`` (all-wheel steering).

    A rear axle that does not steer holds the instantaneous centre on its own
    line, so model I's reference point is on the rear axle: its LTR is 0 (and
    LTF the wheelbase).  Model II counter-steers its rear wheels about a
    reference point between the axles: LTR > 0.  Left out (None), LTR is 0
    for model I and the paper's 0.8 m for model II.
    """

    model: str = 'II'
    ltf: float = 0.65
    ltr: float | None = None
    btf: float = 1.65
    btr: float = 0.8

    def __post_init__(self):
        require_choice('steering model', self.model, ('I', 'II'))
        if self.ltr is None:
            object.__setattr__(self, 'ltr', 0.0 if self.model == 'I' else PAPER_LTR)
        elif self.model == 'I' and self.ltr != 0.0:
            raise ValueError(
                f'LTR must be 0 m for model I, got {self.ltr!r} m: its rear axle does not '
                'steer, so the instantaneous centre is on the rear axle line and so is the '
                'reference point (LTF is then the wheelbase); leave LTR out, or use model II')
        for name in ('ltf', 'ltr', 'btf', 'btr') if self.model == 'II' else ('ltf', 'btf', 'btr'):
            object.__setattr__(self, name, require_positive(name.upper(), getattr(self, name)))

    @property
    def steered_wheels(self) -> tuple:
        """Name the wheels this model steers."""
        return WHEELS if self.model == 'II' else WHEELS[:2]

    def max_curvature(self) -> float:
        """
        Curvature at which an inner wheel would sit on the centre O (1/m).

        The equations hold only while the reference point's turning radius
        exceeds half of the widest steered track.
        """
        track = max(self.btf, self.btr) if self.model == 'II' else self.btf
        return 2.0 / track

    def check_curvature(self, kappa_max: float):
        """Raise ValueError if |kappa| up to ``kappa_max`` is beyond the geometry."""
        limit = self.max_curvature()
        if kappa_max >= limit:
            raise ValueError(
                f'turning radius {1 / kappa_max:.6g} m is too tight for the steering '
                f'geometry: it must exceed half the steered track, {1 / limit:.6g} m')


def _angle(a, b, kappa):
    # atan2 keeps the angle continuous should 1 - b kappa approach 0.
    return np.arctan2(a * kappa, 1.0 - b * kappa)


def _dangle_dkappa(a, b, kappa):
    return a / ((1.0 - b * kappa) ** 2 + (a * kappa) ** 2)


def _wheel_terms(vehicle: Vehicle):
    """(sign, lever a, half-track b) per wheel in WHEELS order; None if unsteered."""
    rear = vehicle.model == 'II'
    return (
        (1.0, vehicle.ltf, 0.5 * vehicle.btf),
        (1.0, vehicle.ltf, -0.5 * vehicle.btf),
        (-1.0, vehicle.ltr, 0.5 * vehicle.btr) if rear else None,
        (-1.0, vehicle.ltr, -0.5 * vehicle.btr) if rear else None,
    )


def _wheel_arrays(vehicle: Vehicle) -> tuple:
    """Return (sign, lever a, half-track b) as arrays over WHEELS; 0, 0, 0 if unsteered."""
    rows = [terms or (0.0, 0.0, 0.0) for terms in _wheel_terms(vehicle)]
    return tuple(np.array(col) for col in zip(*rows))


@functools.lru_cache(maxsize=16)
def steered_terms(vehicle: Vehicle) -> tuple:
    """Return (sign, lever a, half-track b) as arrays over the steered wheels, their order."""
    rows = [terms for terms in _wheel_terms(vehicle) if terms is not None]
    columns = tuple(np.array(col) for col in zip(*rows))
    for column in columns:
        column.flags.writeable = False   # shared by every caller (cached)
    return columns


def wheel_angles(vehicle: Vehicle, kappa) -> np.ndarray:
    """Steering angle of each wheel, rad, shape (N, 4) in WHEELS order."""
    # Every wheel in one broadcast: the setpoint stream calls this at control
    # rate with a single curvature, where numpy's per-call cost is the price.
    kappa = np.atleast_1d(np.asarray(kappa, dtype=float))[..., None]
    sign, a, b = _wheel_arrays(vehicle)
    return sign * _angle(a, b, kappa)


def wheel_rates(vehicle: Vehicle, kappa, dkappa_dt) -> np.ndarray:
    """Steering rate of each wheel, rad/s, shape (N, 4) in WHEELS order."""
    kappa = np.atleast_1d(np.asarray(kappa, dtype=float))[..., None]
    dkappa_dt = np.atleast_1d(np.asarray(dkappa_dt, dtype=float))[..., None]
    sign, a, b = _wheel_arrays(vehicle)
    return sign * _dangle_dkappa(a, b, kappa) * dkappa_dt


def steered_wheel_columns(vehicle: Vehicle, kappa, dkappa_dt) -> tuple:
    """
    Return (angles, rates) of the steered wheels only, each shape (N, steered).

    The columns are ``vehicle.steered_wheels`` in that order (rad, rad/s):
    what a setpoint or a trajectory sends, since an unsteered wheel has no
    joint to command.
    """
    # Those of wheel_angles and wheel_rates, for the steered wheels only:
    # the follower calls this over its horizon at every tick.
    kappa = np.atleast_1d(np.asarray(kappa, dtype=float))[..., None]
    dkappa_dt = np.atleast_1d(np.asarray(dkappa_dt, dtype=float))[..., None]
    sign, a, b = steered_terms(vehicle)
    return sign * _angle(a, b, kappa), sign * _dangle_dkappa(a, b, kappa) * dkappa_dt


def steered_wheels_at(vehicle: Vehicle, kappa: float, dkappa_dt: float) -> tuple:
    """
    Return (angles, rates) of the steered wheels at one curvature, as tuples of floats.

    ``steered_wheel_columns`` for a single sample in plain floats: the same
    equations, for the setpoint stream's every tick, where numpy's per-call
    cost would be most of the work.
    """
    angles, rates = [], []
    for terms in _wheel_terms(vehicle):
        if terms is None:
            continue
        sign, a, b = terms
        c = 1.0 - b * kappa
        angles.append(sign * math.atan2(a * kappa, c))
        rates.append(sign * a / (c * c + (a * kappa) ** 2) * dkappa_dt)
    return tuple(angles), tuple(rates)


def max_rate_per_curvature_rate(vehicle: Vehicle, kappa_max: float) -> float:
    """
    Largest |d delta / d kappa| over |kappa| <= kappa_max and steered wheels, m.

    Multiplied by |dkappa/dt| it bounds every wheel's steering rate, which is
    how a steering-rate limit becomes a curvature-rate limit.  For one wheel the
    slope a / ((1 - b k)^2 + a^2 k^2) peaks at k* = b / (a^2 + b^2), where it is
    (a^2 + b^2) / a; outside [-kappa_max, kappa_max] the peak is at an end.
    """
    best = 0.0
    for terms in _wheel_terms(vehicle):
        if terms is None:
            continue
        _, a, b = terms
        k_star = b / (a * a + b * b)
        candidates = [-kappa_max, kappa_max] + ([k_star] if abs(k_star) <= kappa_max else [])
        best = max(best, max(float(_dangle_dkappa(a, b, k)) for k in candidates))
    return best
