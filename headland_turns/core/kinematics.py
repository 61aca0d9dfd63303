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
Velocity, acceleration and jerk of the reference point at constant speed.

Section 2.3 of the paper differentiates the displacements x(t), y(t) with
l = v t.  Done analytically from heading, curvature and its rate (no finite
differences), with t = (cos th, sin th) the tangent and n = (-sin th, cos th)
the left normal:

    velocity      v t
    acceleration  v^2 kappa n                       (purely normal)
    jerk          v^3 (kappa' n - kappa^2 t)        (kappa' = dkappa/dl)

These are the profiles of Figures 7 and 10.
"""

from dataclasses import dataclass

import numpy as np

from headland_turns.core.validation import require_positive


@dataclass(frozen=True)
class Kinematics:
    """Velocity, acceleration and jerk components in the turn frame (SI)."""

    vx: np.ndarray
    vy: np.ndarray
    ax: np.ndarray
    ay: np.ndarray
    jx: np.ndarray
    jy: np.ndarray

    @property
    def jerk_magnitude(self) -> np.ndarray:
        """Return |j| = v^3 sqrt(kappa'^2 + kappa^4), m/s^3."""
        return np.hypot(self.jx, self.jy)

    @property
    def acceleration_magnitude(self) -> np.ndarray:
        """Return |a| = v^2 |kappa|, m/s^2."""
        return np.hypot(self.ax, self.ay)


def kinematics(heading, kappa, dkappa_ds, speed: float) -> Kinematics:
    """Kinematic profiles at constant ``speed`` from the turn's samples."""
    v = require_positive('speed', speed)
    heading = np.asarray(heading, dtype=float)
    kappa = np.asarray(kappa, dtype=float)
    dkappa_ds = np.asarray(dkappa_ds, dtype=float)
    cos_h, sin_h = np.cos(heading), np.sin(heading)
    a_n = v ** 2 * kappa
    j_n = v ** 3 * dkappa_ds
    j_t = -v ** 3 * kappa ** 2
    return Kinematics(
        vx=v * cos_h, vy=v * sin_h,
        ax=-a_n * sin_h, ay=a_n * cos_h,
        jx=j_t * cos_h - j_n * sin_h, jy=j_t * sin_h + j_n * cos_h)
