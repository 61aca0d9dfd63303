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
Profiles and peaks of a planned turn: what a reader of section 3 compares.

Combines the turn's samples with the kinematics (Figures 7, 10) and the wheel
steering angles of a vehicle (Figures 8, 11, 13) into one set of arrays, and
reports the peaks an actuator cares about: curvature, curvature rate, jerk and
every wheel's angle and angle rate.
"""

from dataclasses import dataclass

import numpy as np

from headland_turns.core.kinematics import Kinematics, kinematics
from headland_turns.core.steering import Vehicle, WHEELS, wheel_angles, wheel_rates
from headland_turns.core.turn import Turn, TurnSamples

#: Samples per segment for peak search; odd so that every transition's
#: midpoint, where its curvature rate peaks, is a sample.
PEAK_SAMPLES_PER_SEGMENT = 401


@dataclass(frozen=True)
class Profiles:
    """Everything sampled along a turn: geometry, kinematics, wheel angles and rates."""

    samples: TurnSamples
    speed: float
    kinematics: Kinematics
    angles: np.ndarray
    rates: np.ndarray

    @property
    def dkappa_dt(self) -> np.ndarray:
        """Curvature rate over time, 1/(m s)."""
        return self.samples.dkappa_ds * self.speed


def profiles(turn: Turn, vehicle: Vehicle, samples: TurnSamples) -> Profiles:
    """Kinematics and wheel steering along ``samples`` of ``turn``."""
    dkappa_dt = samples.dkappa_ds * turn.speed
    return Profiles(
        samples=samples,
        speed=turn.speed,
        kinematics=kinematics(samples.heading, samples.kappa, samples.dkappa_ds, turn.speed),
        angles=wheel_angles(vehicle, samples.kappa),
        rates=wheel_rates(vehicle, samples.kappa, dkappa_dt))


def dense_samples(turn: Turn) -> TurnSamples:
    """Sample the turn at every joint, every transition's midpoint and densely between."""
    starts = turn.segment_starts
    s = [np.linspace(a, b, PEAK_SAMPLES_PER_SEGMENT) for a, b in zip(starts[:-1], starts[1:])]
    return turn.at_s(np.concatenate(s))


def peaks(turn: Turn, vehicle: Vehicle) -> dict:
    """Peak magnitudes over the turn (SI units, rad and rad/s for the wheels)."""
    prof = profiles(turn, vehicle, dense_samples(turn))
    return {
        'kappa': float(np.max(np.abs(prof.samples.kappa))),
        'dkappa_ds': float(np.max(np.abs(prof.samples.dkappa_ds))),
        'dkappa_dt': float(np.max(np.abs(prof.samples.dkappa_ds))) * turn.speed,
        'acceleration': float(np.max(prof.kinematics.acceleration_magnitude)),
        'jerk': float(np.max(prof.kinematics.jerk_magnitude)),
        'wheels': {
            wheel: {'angle': float(np.max(np.abs(prof.angles[:, i]))),
                    'rate': float(np.max(np.abs(prof.rates[:, i])))}
            for i, wheel in enumerate(WHEELS)},
    }
