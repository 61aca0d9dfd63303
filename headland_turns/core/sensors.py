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
What a real machine's position sensor reports: RTK-GNSS-like noise, rate and latency.

The simulator knows the true pose; a follower on a real tractor sees it
through a receiver that fixes ``rate`` times a second, stamps each fix with
the instant it was measured, and delivers it ``latency`` seconds later, with
white Gaussian noise of ``position_sigma`` (m, each axis), ``heading_sigma``
(rad), ``speed_sigma`` (m/s) and ``yaw_rate_sigma`` (rad/s).  The defaults are
an ideal sensor: every instant, exact, at once.

``Receiver`` is that stream: ``observe`` the truth at each simulator step,
``latest`` the newest fix delivered by now.  Its noise comes from one seeded
``numpy.random.Generator``, so every run with the same seed is the same run.
"""

from collections import deque
from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.validation import require_non_negative, require_positive


@dataclass(frozen=True)
class SensorModel:
    """
    The receiver's noise (1-sigma), fix rate (Hz, None: every instant) and latency (s).

    ``seed`` seeds the noise generator.  ``rtk`` gives the figures of an RTK
    GNSS receiver with a dual-antenna heading.
    """

    position_sigma: float = 0.0
    heading_sigma: float = 0.0
    speed_sigma: float = 0.0
    yaw_rate_sigma: float = 0.0
    rate: float | None = None
    latency: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for name in ('position_sigma', 'heading_sigma', 'speed_sigma', 'yaw_rate_sigma',
                     'latency'):
            object.__setattr__(self, name, require_non_negative(f'sensor {name}',
                                                                getattr(self, name)))
        if self.rate is not None:
            object.__setattr__(self, 'rate', require_positive('sensor rate', self.rate))

    @classmethod
    def rtk(cls, seed: int = 0) -> 'SensorModel':
        """Return RTK GNSS: 2 cm, 0.2 deg heading, 2 cm/s, 0.3 deg/s, 10 Hz, 0.1 s late."""
        return cls(0.02, math.radians(0.2), 0.02, math.radians(0.3), 10.0, 0.1, seed)

    @property
    def ideal(self) -> bool:
        """Tell whether the sensor reports the truth at every instant, at once."""
        return (self.rate is None and self.latency == 0.0 and not any(
            (self.position_sigma, self.heading_sigma, self.speed_sigma, self.yaw_rate_sigma)))


@dataclass(frozen=True)
class Fix:
    """One reading: pose (m, m, rad), speed (m/s), yaw rate (rad/s), measured at ``stamp_ns``."""

    x: float
    y: float
    yaw: float
    speed: float
    yaw_rate: float
    stamp_ns: int


def measure(model: SensorModel, rng: np.random.Generator, x: float, y: float, yaw: float,
            speed: float, yaw_rate: float, stamp_ns: int) -> Fix:
    """Return the true state as ``model``'s receiver reads it, noise drawn from ``rng``."""
    n = rng.standard_normal(5)
    return Fix(x + model.position_sigma * n[0], y + model.position_sigma * n[1],
               yaw + model.heading_sigma * n[2], speed + model.speed_sigma * n[3],
               yaw_rate + model.yaw_rate_sigma * n[4], stamp_ns)


class Receiver:
    """
    A sensor stream: the fixes taken at its rate, delivered after its latency.

    Mutable on purpose, like the receiver it stands for: it holds the fixes
    still in flight and the noise generator's state.
    """

    def __init__(self, model: SensorModel):
        """Begin a stream of ``model``'s fixes; the noise is seeded by ``model.seed``."""
        self.model = model
        self._rng = np.random.default_rng(model.seed)
        self._period_ns = None if model.rate is None else round(1e9 / model.rate)
        self._latency_ns = round(model.latency * 1e9)
        self._next_ns: int | None = None
        self._flight: deque[Fix] = deque()
        self._latest: Fix | None = None

    def observe(self, t_ns: int, x: float, y: float, yaw: float, speed: float,
                yaw_rate: float):
        """Take the truth at ``t_ns`` (non-decreasing): a fix if one is due, deliveries."""
        if self._next_ns is None or t_ns >= self._next_ns:
            fix = measure(self.model, self._rng, x, y, yaw, speed, yaw_rate, t_ns)
            self._flight.append(fix)
            if self._period_ns is not None:
                # The receiver's own clock: fixes on a grid from the first one.
                start = t_ns if self._next_ns is None else self._next_ns
                self._next_ns = start + self._period_ns * (
                    (t_ns - start) // self._period_ns + 1)
        while self._flight and self._flight[0].stamp_ns + self._latency_ns <= t_ns:
            self._latest = self._flight.popleft()

    def latest(self) -> Fix | None:
        """Return the newest fix delivered so far (None: none yet)."""
        return self._latest
