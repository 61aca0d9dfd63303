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

A curvature jump (the classical turns of Figure 1 step from the straight pass
onto an arc of 1/Rmin, and the classical Omega-turn from one arc onto the
reverse one) is a step in every wheel's angle: its rate, dkappa/dt and the
jerk are infinite there, however finely the turn is sampled.  ``curvature_jumps``
lists every jump, with the wheel-angle steps, and ``peaks`` reports these
figures as infinite for a turn that has one (``limits.peak_wheel_rate`` does the
same).  ``with_passes`` adds the straight passes either side to a sampling, so
that a step on or off the turn shows in the samples.

``dubins_length`` is the shortest forward path with |kappa| <= 1/Rmin from the
pass end to the next pass (Dubins 1957) in closed form, the yardstick of how
much longer than it need be a turn is.
"""

from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.kinematics import Kinematics, kinematics
from headland_turns.core.steering import Vehicle, WHEELS, wheel_angles, wheel_rates
from headland_turns.core.turn import Turn, TurnSamples
from headland_turns.core.validation import require_positive

#: A turn more than this many times the Dubins length is absurd for its width.
ABSURD_LENGTH_RATIO = 3.0
#: A turn deeper than this many Rmin is absurd for its width.
ABSURD_DEPTH_RMIN = 10.0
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
    """
    Peak magnitudes over the turn (SI units, rad and rad/s for the wheels).

    Where the curvature jumps, dkappa/ds, dkappa/dt, the jerk and the rate of
    every wheel whose angle steps are infinite; ``curvature_jump`` is the
    largest jump, 1/m (0 for a smooth turn).
    """
    prof = profiles(turn, vehicle, dense_samples(turn))
    jumps = curvature_jumps(turn, vehicle)
    stepped = np.zeros(len(WHEELS), dtype=bool)
    for j in jumps:
        stepped |= np.array(j.wheel_steps) != 0.0
    inf_if_jumps = math.inf if jumps else 0.0
    dkappa_ds = max(float(np.max(np.abs(prof.samples.dkappa_ds))), inf_if_jumps)
    return {
        'kappa': float(np.max(np.abs(prof.samples.kappa))),
        'dkappa_ds': dkappa_ds,
        'dkappa_dt': dkappa_ds * turn.speed,
        'acceleration': float(np.max(prof.kinematics.acceleration_magnitude)),
        # The acceleration v^2 kappa steps with the curvature.
        'jerk': max(float(np.max(prof.kinematics.jerk_magnitude)), inf_if_jumps),
        'curvature_jump': max((j.size for j in jumps), default=0.0),
        'wheels': {
            wheel: {'angle': float(np.max(np.abs(prof.angles[:, i]))),
                    'rate': math.inf if stepped[i] else float(np.max(np.abs(prof.rates[:, i])))}
            for i, wheel in enumerate(WHEELS)},
    }


@dataclass(frozen=True)
class CurvatureJump:
    """
    A step in curvature where one piece of the path meets the next.

    ``s`` (m) and ``t`` (s) say where along the turn (0: on leaving the pass,
    the turn's length and duration: on joining the next one), ``kappa_before``
    and ``kappa_after`` (1/m) the curvatures either side, ``wheel_steps`` the
    step in each wheel's steering angle (rad, signed, in WHEELS order; 0 for
    a wheel that does not steer).  Driven at speed, a step needs an infinite
    steering rate: the machine would have to stop and steer on the spot.
    """

    s: float
    t: float
    kappa_before: float
    kappa_after: float
    wheel_steps: tuple

    @property
    def size(self) -> float:
        """Return |kappa_after - kappa_before|, 1/m."""
        return abs(self.kappa_after - self.kappa_before)


def curvature_jumps(turn: Turn, vehicle: Vehicle) -> tuple:
    """
    List every curvature jump of ``turn`` (``CurvatureJump``), in the order driven.

    The turn starts from and ends on a straight pass (kappa = 0), so a first
    segment that starts curved, or a last one that ends curved, jumps too.
    Any difference counts, as in ``limits.curvature_jump``, so that the two
    agree on which turns jump.
    """
    segs = turn.segments
    before = [0.0] + [seg.k2 for seg in segs]
    after = [seg.k1 for seg in segs] + [0.0]
    starts = turn.segment_starts
    out = []
    for s, k0, k1 in zip(starts, before, after):
        if k1 != k0:
            steps = np.diff(wheel_angles(vehicle, np.array([k0, k1])), axis=0)[0]
            out.append(CurvatureJump(float(s), float(s) / turn.speed, float(k0), float(k1),
                                     tuple(float(d) for d in steps)))
    return tuple(out)


def with_passes(turn: Turn, samples: TurnSamples, dt: float) -> TurnSamples:
    """
    Add one sample on each straight pass to ``samples`` where the turn jumps on or off it.

    The sample before the turn is ``dt`` seconds before it starts (t < 0,
    on the pass behind P0), the one after ``dt`` seconds after it ends (on
    the next pass, straight on from E); both have kappa = 0, so that the step
    onto or off an arc shows between two samples.  A turn that leaves and
    joins the passes smoothly gets no extra samples.
    """
    dt = require_positive('sample period dt', dt)
    ds = turn.speed * dt
    x, y, h = turn.end_pose
    # (index, s, x, y, heading) of each pass sample; kappa and its derivatives are 0.
    extra = []
    if turn.segments[-1].k2 != 0.0:
        extra.append((len(samples.s), turn.length + ds, x + ds * math.cos(h),
                      y + ds * math.sin(h), h))
    if turn.segments[0].k1 != 0.0:
        extra.append((0, -ds, -ds, 0.0, 0.0))
    if not extra:
        return samples
    cols = {name: getattr(samples, name) for name in
            ('s', 'x', 'y', 'heading', 'kappa', 'dkappa_ds', 'd2kappa_ds2')}
    # The later sample goes in first, so that the earlier one's index still holds.
    for index, *values in extra:
        for name, value in zip(cols, values + [0.0, 0.0, 0.0]):
            cols[name] = np.insert(cols[name], index, value)
    return TurnSamples(t=cols['s'] / turn.speed, **cols)


def dubins_length(span: float, rmin: float) -> float:
    """
    Return the shortest forward path from the pass end to the next pass, m.

    From (0, 0, heading 0) to (0, span, heading pi) with |kappa| <= 1/Rmin
    (Dubins 1957), in closed form for this symmetric case: for span >= 2 Rmin
    two quarter circles and the straight between them, pi Rmin + span - 2 Rmin
    (the classical U-turn); below, a circle each way and the loop between them,
    Rmin (pi + 4 phi) with cos phi = span / (4 Rmin) + 1/2 (the classical
    Omega-turn, phi its first arc).
    """
    span = require_positive('span to the next pass', span)
    rmin = require_positive('Rmin', rmin)
    if span >= 2.0 * rmin:
        return math.pi * rmin + span - 2.0 * rmin
    return rmin * (math.pi + 4.0 * math.acos(span / (4.0 * rmin) + 0.5))


def absurdities(turn: Turn, span: float, rmin: float) -> tuple:
    """
    Say how ``turn`` is absurd for a span of ``span`` m and a machine of Rmin ``rmin`` m.

    A turn more than ABSURD_LENGTH_RATIO times the Dubins length or deeper
    than ABSURD_DEPTH_RMIN Rmin is drivable but no headland turn anyone wants
    (a steering-angle limit of 1 deg makes a 320 m turn 121 m deep at
    W = 16 m): one message per figure; an empty tuple means neither.
    """
    shortest = dubins_length(span, rmin)
    out = []
    if turn.length > ABSURD_LENGTH_RATIO * shortest:
        out.append(f'{turn.length:.6g} m long, {turn.length / shortest:.3g} times the '
                   f'shortest forward path within Rmin ({shortest:.6g} m, Dubins)')
    if turn.headland_depth > ABSURD_DEPTH_RMIN * rmin:
        out.append(f'{turn.headland_depth:.6g} m deep, {turn.headland_depth / rmin:.3g} Rmin')
    return tuple(out)


def _dubins_words(d, a, b):
    """Yield (word, t, p, q) of the six Dubins words in units of R (Shkel and Lumelsky 2001)."""
    two_pi = 2.0 * math.pi
    sa, sb, ca, cb, cab = math.sin(a), math.sin(b), math.cos(a), math.cos(b), math.cos(a - b)
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        yield 'LSL', (-a + tmp) % two_pi, math.sqrt(p2), (b - tmp) % two_pi
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        yield 'RSR', (a - tmp) % two_pi, math.sqrt(p2), (-b + tmp) % two_pi
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        yield 'LSR', (-a + tmp) % two_pi, p, (-(b % two_pi) + tmp) % two_pi
    p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        yield 'RSL', (a - tmp) % two_pi, p, (b - tmp) % two_pi
    for word, sgn in (('RLR', 1.0), ('LRL', -1.0)):
        c = (6 - d * d + 2 * cab + 2 * d * sgn * (sa - sb)) / 8
        if abs(c) <= 1:
            p = (two_pi - math.acos(c)) % two_pi
            if word == 'RLR':
                t = (a - math.atan2(ca - cb, d - sa + sb) + p / 2) % two_pi
                yield word, t, p, (a - b - t + p) % two_pi
            else:
                t = (-a - math.atan2(ca - cb, d + sa - sb) + p / 2) % two_pi
                yield word, t, p, ((b % two_pi) - a - t + p) % two_pi


def drive_word(word, pieces, r):
    """Drive a Dubins word's pieces (m) exactly from the origin at heading 0."""
    x = y = h = 0.0
    for letter, length in zip(word, pieces):
        if letter == 'S':
            x, y = x + length * math.cos(h), y + length * math.sin(h)
            continue
        k = (1.0 if letter == 'L' else -1.0) / r
        h1 = h + k * length
        x, y = x + (math.sin(h1) - math.sin(h)) / k, y - (math.cos(h1) - math.cos(h)) / k
        h = h1
    return x, y, h


def dubins_pose_length(x: float, y: float, yaw: float, rmin: float) -> tuple:
    """
    Return (length m, word) of the shortest forward path to the pose (x, y, yaw).

    From the pass end (origin, heading 0) with |kappa| <= 1/Rmin (Dubins
    1957), the six words in closed form; a word counts only if driving its
    pieces really ends on the pose (1e-6 Rmin, 1e-6 rad), so a formula's
    branch that misses is never taken.  ``dubins_length`` is the aligned
    case (0, +-span, pi).
    """
    rmin = require_positive('Rmin', rmin)
    d = math.hypot(x, y) / rmin
    th = math.atan2(y, x) if d > 0 else 0.0
    a, b = (-th) % (2.0 * math.pi), (yaw - th) % (2.0 * math.pi)
    best = (math.inf, '')
    for word, t, p, q in _dubins_words(d, a, b):
        pieces = (t * rmin, p * rmin, q * rmin)
        ex, ey, eh = drive_word(word, pieces, rmin)
        if (math.hypot(ex - x, ey - y) > 1e-6 * max(1.0, rmin)
                or abs(math.remainder(eh - yaw, 2.0 * math.pi)) > 1e-6):
            continue
        best = min(best, (sum(pieces), word))
    return best
