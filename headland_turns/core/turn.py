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
A headland turn: a chain of segments with named characteristic points.

The turn lives in the *turn frame* (see EQUATIONS.md): the pass end P0 at the
origin, heading 0 along +x, y to the left.  Headings are continuous and never
wrapped inside a turn.  A turn is evaluated at arc length s or at time t = s/v
(constant speed, section 2.3 of the paper), and placed in a fixed world frame
by a rigid transform from the pass-end pose (see ``frames``).  ``chain`` is
the one place where segments are driven end to end: the turn's joints, the
width solves and the families' sizes all come from it.
"""

import bisect
from dataclasses import dataclass, field
from functools import cached_property
import math
from typing import NamedTuple

import numpy as np

from headland_turns.core.curves import end_displacements, evaluate
from headland_turns.core.limits import CurvatureBounds
from headland_turns.core.solvers import brentq
from headland_turns.core.validation import require_positive

#: Joints closer than this (m) are the same point; protects searchsorted
#: from float noise in accumulated segment lengths.
_JOINT_EPS = 1e-12


@dataclass(frozen=True)
class TurnSamples:
    """The turn evaluated at a set of arc lengths (all arrays, SI units)."""

    s: np.ndarray
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    kappa: np.ndarray
    dkappa_ds: np.ndarray
    d2kappa_ds2: np.ndarray


class _Table(NamedTuple):
    """A turn's joints and segments as arrays, for evaluating many samples at once."""

    s0: np.ndarray
    theta0: np.ndarray
    xy0: np.ndarray
    lengths: np.ndarray
    k1: np.ndarray
    k2: np.ndarray


@dataclass(frozen=True)
class Joints:
    """
    Where the segments of a chain meet, driven on from the origin at heading 0.

    Each field holds one value where each segment starts and one where the
    last one ends, plain floats: the arc length ``s`` (m), the ``heading``
    (rad, continuous, never wrapped) and the position ``x``, ``y`` (m).
    """

    s: tuple
    heading: tuple
    x: tuple
    y: tuple

    @property
    def end(self) -> tuple:
        """Return (x, y, heading) where the chain ends."""
        return self.x[-1], self.y[-1], self.heading[-1]


def chain(segments) -> Joints:
    """
    Drive ``segments`` one after another from the origin at heading 0; return the joints.

    Every segment starts where the one before it ends, at its heading, so
    that the chain is continuous in position and heading.
    """
    # Plain floats while chaining: numpy element access would cost more than
    # the quadrature itself on chains of a handful of segments, and the width
    # solves chain inside their root finders.  The headings where the segments
    # start are known before any position: every transition's quadrature is
    # then one set of numpy calls (end_displacements).
    s, heading = [0.0], [0.0]
    for seg in segments:
        s.append(s[-1] + seg.length)
        heading.append(heading[-1] + seg.heading_change)
    x, y = [0.0], [0.0]
    for dx, dy in end_displacements(segments, heading):
        x.append(x[-1] + dx)
        y.append(y[-1] + dy)
    return Joints(tuple(s), tuple(heading), tuple(x), tuple(y))


#: TurnInfo's numbers that describe the shape, in the order they are published.
_SHAPE_FIELDS = ('l3', 'theta', 'alpha', 'dip_ratio', 'phi', 'kappa_lobe', 'rmin',
                 'kappa_peak', 'kappa_apex')


@dataclass(frozen=True)
class Candidate:
    """A family the auto planner could drive: its whole turn's length and headland depth, m."""

    family: str
    length: float
    depth: float


@dataclass(frozen=True)
class TurnInfo:
    """
    What was solved for a turn, for reports; None where it does not apply.

    The free parameter of its shape: ``l3`` (m, the straight of a U-turn or a
    u-arc), ``theta`` (rad, the Omega-turn's swing-out), ``alpha`` (rad, the
    classical Omega-turn's first arc), ``dip_ratio`` (the dip's apex curvature
    over its peak) or ``phi`` (rad, the Omega lobe's swing-out); the
    curvatures it reaches, ``kappa_lobe``, ``kappa_peak`` and ``kappa_apex``
    (1/m, magnitudes); ``rmin`` (m) for the paper's turns.  A family's turn
    names its ``family`` (``families.FAMILIES``); the auto planner adds the
    curvature ``bounds`` it planned within (``limits.CurvatureBounds``) and
    the ``candidates``, every family that fitted them, in the order tried.
    """

    l3: float | None = None
    theta: float | None = None
    alpha: float | None = None
    dip_ratio: float | None = None
    phi: float | None = None
    kappa_lobe: float | None = None
    rmin: float | None = None
    kappa_peak: float | None = None
    kappa_apex: float | None = None
    bounds: CurvatureBounds | None = None
    candidates: tuple | None = None
    family: str | None = None

    def as_dict(self) -> dict:
        """
        Return what applies as the JSON object of the planner's ``planned`` event.

        Shape numbers by name, then the bounds as kappa_max, sigma,
        kappa_source and sigma_source, the candidates as {family: {length,
        depth}} and the family.
        """
        out = {name: getattr(self, name) for name in _SHAPE_FIELDS
               if getattr(self, name) is not None}
        if self.bounds is not None:
            b = self.bounds
            out.update(kappa_max=b.kappa_max, sigma=b.sigma, kappa_source=b.kappa_source,
                       sigma_source=b.sigma_source)
        if self.candidates is not None:
            out['candidates'] = {c.family: {'length': c.length, 'depth': c.depth}
                                 for c in self.candidates}
        if self.family is not None:
            out['family'] = self.family
        return out


@dataclass(frozen=True)
class Turn:
    """
    A planned headland turn in the turn frame.

    ``segments`` are driven in order at constant ``speed`` (m/s).  ``points``
    maps each characteristic point's name (P0, P1, ..., H, ..., E) to its arc
    length.  ``kind`` names the manoeuvre and ``info`` keeps what was solved
    for it (``TurnInfo``: L3 of a U-turn, theta of an Omega-turn, the auto
    planner's family and candidates), for reports.
    ``symmetric`` says that the second half of ``segments`` mirrors the first
    (as ``mirror_half`` builds it), so its joints are reflections of the first
    half's and the end pose is exact by construction.
    """

    kind: str
    segments: tuple
    points: dict
    speed: float
    info: TurnInfo = TurnInfo()
    symmetric: bool = False
    _starts: tuple = field(init=False, repr=False, compare=False)
    _joints: Joints = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        require_positive('turn speed', self.speed)
        segments = tuple(seg for seg in self.segments if seg.length > 0.0)
        if not segments:
            raise ValueError('a turn needs at least one segment of positive length')
        n = len(segments) // 2 if self.symmetric else len(segments)
        if self.symmetric and (len(segments) % 2 or not all(
                b.length == a.length and b.k1 == a.k2 and b.k2 == a.k1
                for a, b in zip(reversed(segments[:n]), segments[n:]))):
            raise ValueError('a symmetric turn needs its second half to mirror its first')
        joints = chain(segments[:n])
        self._set_geometry(segments, _reflected(joints) if self.symmetric else joints)

    @classmethod
    def from_half(cls, kind: str, half: tuple, points: dict, speed: float,
                  info: TurnInfo = TurnInfo(), joints: Joints | None = None) -> 'Turn':
        """
        Build the symmetric turn whose first half (P0 to H) is ``half``.

        The same turn as ``Turn(kind, mirror_half(half), points, speed, info,
        symmetric=True)``, without checking a mirror that it builds itself:
        the builders of every symmetric turn plan through here.  ``joints``
        are ``chain(half)`` where the caller has them already (a family's
        half does), so that the quadrature is not taken twice.
        """
        require_positive('turn speed', speed)
        kept = tuple(seg for seg in half if seg.length > 0.0)
        if not kept:
            raise ValueError('a turn needs at least one segment of positive length')
        if joints is None or len(kept) != len(half):
            joints = chain(kept)
        turn = object.__new__(cls)
        turn.__dict__.update(kind=kind, points=points, speed=speed, info=info, symmetric=True)
        turn._set_geometry(mirror_half(kept), _reflected(joints))
        return turn

    @classmethod
    def from_chain(cls, kind: str, segments: tuple, points: dict, speed: float,
                   info: TurnInfo, joints: Joints) -> 'Turn':
        """
        Build the turn of ``segments`` (each of positive length) whose joints are ``joints``.

        The same turn as ``Turn(kind, segments, points, speed, info)`` where
        the caller has ``chain(segments)`` already (a pose turn's candidate is
        checked on its joints before it is built), so that the quadrature is
        not taken twice.
        """
        require_positive('turn speed', speed)
        if not segments or any(seg.length <= 0.0 for seg in segments):
            raise ValueError('a turn needs segments of positive length, at least one')
        turn = object.__new__(cls)
        turn.__dict__.update(kind=kind, points=points, speed=speed, info=info, symmetric=False)
        turn._set_geometry(tuple(segments), joints)
        return turn

    def _set_geometry(self, segments, joints):
        """Keep the segments and their joints (plain floats)."""
        # Frozen: the fields are set once, here, through the instance's dict.
        self.__dict__.update(segments=segments, _starts=joints.s, _joints=joints)

    @cached_property
    def _table(self) -> _Table:
        """
        Return the joints and segments as the arrays ``at_s`` evaluates with (built on first use).

        Planning needs only the joints' floats (length, end pose); the arrays
        are for evaluating, so a turn that is planned and never sampled (a
        left-native turn that is mirrored, a rejected candidate) never builds
        them.  One array for all (a numpy call costs more than its few
        numbers), built flat, the cheapest way into numpy; the segments'
        rows are one shorter, padded.
        """
        joints = self._joints
        lengths, k1, k2 = zip(*((seg.length, seg.k1, seg.k2) for seg in self.segments))
        table = np.array(joints.s + joints.heading + joints.x + joints.y
                         + lengths + (0.0,) + k1 + (0.0,) + k2 + (0.0,)).reshape(7, -1)
        return _Table(table[0], table[1], table[2:4].T, table[4, :-1], table[5, :-1],
                      table[6, :-1])

    @property
    def length(self) -> float:
        """Total arc length, m."""
        return float(self._joints.s[-1])

    @property
    def family(self) -> str:
        """Return the family of a family's or the auto planner's turn, else its kind."""
        return self.kind if self.info.family is None else self.info.family

    @property
    def duration(self) -> float:
        """Time to drive the turn at its speed, s."""
        return self.length / self.speed

    @property
    def segment_starts(self) -> np.ndarray:
        """Arc length where each segment starts, then the total length."""
        return np.array(self._joints.s)

    @property
    def joints(self) -> np.ndarray:
        """Arc lengths where one segment meets the next (interior joints only)."""
        return np.array(self._joints.s[1:-1])

    @property
    def end_pose(self) -> tuple:
        """(x, y, heading) at the end of the turn, in the turn frame."""
        x, y, heading = self._joints.end
        return float(x), float(y), float(heading)

    def point(self, name: str) -> tuple:
        """(x, y, heading) of a named characteristic point."""
        if name not in self.points:
            raise ValueError(f'unknown point {name!r}; this turn has {sorted(self.points)}')
        smp = self.at_s(np.array([self.points[name]]))
        return float(smp.x[0]), float(smp.y[0]), float(smp.heading[0])

    def at_s(self, s) -> TurnSamples:
        """Evaluate the turn at arc lengths ``s`` (clipped to [0, length])."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        table = self._table
        index = np.searchsorted(table.s0, s + _JOINT_EPS, side='right') - 1
        index = np.clip(index, 0, len(self.segments) - 1)
        local = s - table.s0[index]
        theta0, xy0 = table.theta0[index], table.xy0[index]
        seg = evaluate(table.lengths[index], table.k1[index], table.k2[index], local, theta0)
        return TurnSamples(s=s, t=s / self.speed, x=xy0[:, 0] + seg.dx, y=xy0[:, 1] + seg.dy,
                           heading=theta0 + seg.heading, kappa=seg.kappa,
                           dkappa_ds=seg.dkappa_dl, d2kappa_ds2=seg.d2kappa_dl2)

    def curvature_at(self, s: float) -> tuple:
        """
        Return (kappa, dkappa/ds) at one arc length ``s`` (clipped to the turn), as floats.

        What a time-indexed setpoint needs, without positions: eq. (3) and its
        derivative in plain floats, for the stream's every tick.
        """
        s = min(max(float(s), 0.0), self.length)
        i = min(max(bisect.bisect_right(self._starts, s + _JOINT_EPS) - 1, 0),
                len(self.segments) - 1)
        seg = self.segments[i]
        if seg.k1 == seg.k2:
            return seg.k1, 0.0
        w = math.pi / seg.length
        u, half = s - self._starts[i], 0.5 * (seg.k2 - seg.k1)
        return 0.5 * (seg.k1 + seg.k2) - half * math.cos(w * u), half * w * math.sin(w * u)

    def at_t(self, t) -> TurnSamples:
        """Evaluate the turn at times ``t`` since its start, s."""
        return self.at_s(np.asarray(t, dtype=float) * self.speed)

    def sample(self, dt: float) -> TurnSamples:
        """Evaluate every ``dt`` seconds from start to end, the end included."""
        require_positive('sample period dt', dt)
        t = np.arange(0.0, self.duration, dt)
        if t.size == 0 or self.duration - t[-1] > 1e-9 * dt:
            t = np.append(t, self.duration)
        return self.at_t(t)

    def sample_spacing(self, spacing: float) -> TurnSamples:
        """Evaluate at (at most) ``spacing`` metres apart, both ends included."""
        require_positive('path spacing', spacing)
        n = max(2, math.ceil(self.length / spacing) + 1)
        return self.at_s(np.linspace(0.0, self.length, n))

    def mirrored(self) -> 'Turn':
        """Mirror the turn across the pass line: y -> -y, a left turn becomes right."""
        # The mirror's joints are these with y and heading negated: no quadrature.
        joints = mirrored_joints(self._joints)
        turn = object.__new__(type(self))
        turn.__dict__.update(kind=self.kind, points=dict(self.points), speed=self.speed,
                             info=self.info, symmetric=self.symmetric)
        turn._set_geometry(tuple(seg.mirrored() for seg in self.segments), joints)
        return turn

    def x_range(self) -> tuple:
        """
        (min x, max x) over the whole turn, exact to the root finder's precision.

        Heading is monotonic inside each segment, so x is extreme only at joints
        or where the heading crosses pi/2 + n pi (cos(heading) = 0).
        """
        candidates = list(self._starts)
        for i, seg in enumerate(self.segments):
            candidates.extend(self._heading_crossings(i, seg))
        x = self.at_s(np.array(candidates)).x
        return float(x.min()), float(x.max())

    @property
    def headland_depth(self) -> float:
        """Largest forward excursion past the pass-end line (max x), m."""
        return max(0.0, self.x_range()[1])

    def _heading_crossings(self, i, seg):
        """Arc lengths inside segment i where cos(heading) = 0."""
        if seg.k1 == 0.0 and seg.k2 == 0.0:
            return []  # a straight's x is extreme at its ends
        a, b = self._joints.heading[i], self._joints.heading[i + 1]
        lo, hi = min(a, b), max(a, b)
        n_first = math.ceil((lo - math.pi / 2) / math.pi)
        found = []
        for n in range(n_first, math.floor((hi - math.pi / 2) / math.pi) + 1):
            target = math.pi / 2 + n * math.pi - a
            f = lambda u: float(seg.heading(u)) - target  # noqa: E731
            if f(0.0) * f(seg.length) < 0.0:
                found.append(self._starts[i] + brentq(f, 0.0, seg.length, xtol=1e-14))
        return found


def mirrored_joints(joints: Joints) -> Joints:
    """
    Return the joints of the mirrored chain (every curvature negated): y and heading negated.

    0.0 - v, not -v: the origin stays +0.0, as chaining the mirror gives it.
    """
    return Joints(joints.s, tuple([0.0 - h for h in joints.heading]), joints.x,
                  tuple([0.0 - y for y in joints.y]))


def _reflected(half: Joints) -> Joints:
    """
    Return the joints of a whole symmetric turn from those of its first half.

    The mirror is the line through H perpendicular to the heading there: a
    point p maps to p - 2 ((p - H) . t) t, and the heading, driven onwards,
    to 2 theta_H - theta.
    """
    hx, hy, th = half.end
    tx, ty = math.cos(th), math.sin(th)
    s, heading, x, y = list(half.s), list(half.heading), list(half.x), list(half.y)
    s_h, th2 = 2.0 * half.s[-1], 2.0 * th
    for si, hi, xi, yi in zip(half.s[-2::-1], half.heading[-2::-1], half.x[-2::-1],
                              half.y[-2::-1]):
        d = 2.0 * ((xi - hx) * tx + (yi - hy) * ty)
        x.append(xi - d * tx)
        y.append(yi - d * ty)
        heading.append(th2 - hi)
        s.append(s_h - si)
    return Joints(tuple(s), tuple(heading), tuple(x), tuple(y))


def mirror_half(half: tuple) -> tuple:
    """
    Build the whole symmetric turn from its first half (P0 to H).

    The second half is the first reflected across the line through H normal to
    the heading there and driven onwards: the segments in reverse order, each
    with its start and end curvatures swapped (EQUATIONS.md, figures 3 and 4).
    """
    return tuple(half) + tuple(seg.reversed() for seg in reversed(half))


def mirror_points(names_s: list, half_length: float) -> dict:
    """
    Characteristic points of a whole symmetric turn from those of its half.

    ``names_s`` lists (name, s) from P0 to H; the mirrored ones get a prime and
    P0's mirror is the end point E.
    """
    points = dict(names_s)
    for name, s in names_s:
        if s < half_length:
            mirror = 'E' if name == 'P0' else name + "'"
            points[mirror] = 2.0 * half_length - s
    return points
