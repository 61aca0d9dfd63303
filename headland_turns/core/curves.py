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
Path segments of a headland turn: straights, circular arcs and transition curves.

Implements eqs. (3)-(8) of Boryga et al. (2025): the trigonometric transition
curve, whose curvature runs from k1 to k2 over an arc length L as

    kappa(s) = (k1 + k2)/2 - (k2 - k1)/2 * cos(pi s / L)

so that both curvature and its rate dkappa/dl = (k2 - k1) pi/(2L) sin(pi s/L)
are continuous where it meets a straight or an arc.  A straight (k1 = k2 = 0)
and a circular arc (k1 = k2 = k) are the degenerate cases and use the closed
form of their chord (``chord``), the one every arc in the core uses.

Curvature and heading are closed form.  Positions (eqs. 7-8) have no elementary
closed form for a transition, so they come from composite Gauss-Legendre
quadrature of exp(i theta(s)), which converges to machine precision because the
integrand is entire and its phase changes by at most ~2 rad per panel.
"""

from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.validation import require_finite, require_positive

#: Gauss-Legendre order per panel; with <= MAX_PANEL_PHASE rad of heading
#: change per panel the quadrature error is far below 1e-15 m per metre
#: (test_curves checks it against a 30-digit integral).
GAUSS_ORDER = 20
MAX_PANEL_PHASE = 2.0
GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(GAUSS_ORDER)
#: The nodes mapped to [0, 1], and sin(pi u) there: a whole one-panel
#: transition needs no other transcendental than one exp per node.
_UNIT = 0.5 * (GAUSS_NODES + 1.0)
_SIN_PI_UNIT = np.sin(np.pi * _UNIT)
#: Phase at the nodes = (mean curvature L, -(half the change) L / pi, start heading) @ this.
_PHASE_BASIS = np.vstack((_UNIT, _SIN_PI_UNIT, np.ones_like(_UNIT)))
#: Half turns (rad) up to which an arc's chord takes its series: there the
#: next term, (kappa L / 2)^4 / 120, is below 1e-18 of the length.
CHORD_SERIES_BELOW = 1e-4


@dataclass(frozen=True)
class Segment:
    """
    One piece of a turn: its arc length and its end curvatures.

    ``k1`` is the curvature where the segment starts and ``k2`` where it ends,
    in 1/m, positive turning left (REP-103).  ``k1 == k2`` is a straight (0) or
    a circular arc; otherwise it is a trigonometric transition curve.
    """

    length: float
    k1: float = 0.0
    k2: float = 0.0

    def __post_init__(self):
        length, k1, k2 = self.length, self.k1, self.k2
        # The common case in one test (a turn builds a dozen segments); a sum
        # is finite only if all three are (or, overflowing, goes the long way).
        if (type(length) is float and type(k1) is float and type(k2) is float
                and math.isfinite(length + k1 + k2) and length >= 0.0):
            return
        require_finite('segment length', self.length)
        if self.length < 0.0:
            raise ValueError(f'segment length must be >= 0 m, got {self.length!r}')
        require_finite('segment start curvature k1', self.k1)
        require_finite('segment end curvature k2', self.k2)

    @property
    def is_transition(self) -> bool:
        """Tell whether this is a trigonometric transition curve (curvature varies)."""
        return self.k1 != self.k2

    @property
    def heading_change(self) -> float:
        """Heading turned over the whole segment, rad (= (k1 + k2) L / 2)."""
        return 0.5 * (self.k1 + self.k2) * self.length

    def mirrored(self) -> 'Segment':
        """Return the same segment turning the other way (curvature negated)."""
        return _derived(self.length, -self.k1, -self.k2)

    def reversed(self) -> 'Segment':
        """
        Return the segment driven from its end to its start, as in the mirrored half.

        Reflecting a path across a line and driving it backwards leaves each
        curvature sign unchanged but swaps the segment's start and end.
        """
        return _derived(self.length, self.k2, self.k1)

    def kappa(self, s):
        """Curvature at arc length ``s`` from the segment start, 1/m (eq. 3)."""
        s = np.asarray(s, dtype=float)
        if not self.is_transition:
            return np.full_like(s, self.k1)
        mean, half = 0.5 * (self.k1 + self.k2), 0.5 * (self.k2 - self.k1)
        return mean - half * np.cos(np.pi * s / self.length)

    def dkappa_dl(self, s):
        """Curvature rate along the path, 1/m^2 (derivative of eq. 3)."""
        s = np.asarray(s, dtype=float)
        if not self.is_transition:
            return np.zeros_like(s)
        amp = (self.k2 - self.k1) * np.pi / (2.0 * self.length)
        return amp * np.sin(np.pi * s / self.length)

    def d2kappa_dl2(self, s):
        """Second derivative of curvature along the path, 1/m^3."""
        s = np.asarray(s, dtype=float)
        if not self.is_transition:
            return np.zeros_like(s)
        amp = (self.k2 - self.k1) * np.pi ** 2 / (2.0 * self.length ** 2)
        return amp * np.cos(np.pi * s / self.length)

    def heading(self, s):
        """Heading turned from the segment start after arc length ``s``, rad (eq. 4)."""
        s = np.asarray(s, dtype=float)
        mean = 0.5 * (self.k1 + self.k2)
        if not self.is_transition:
            return mean * s
        half = 0.5 * (self.k2 - self.k1)
        return mean * s - half * self.length / np.pi * np.sin(np.pi * s / self.length)

    def displacement(self, s, theta0=0.0):
        """
        Position after arc length ``s`` relative to the start, eqs. (7)-(8).

        ``theta0`` is the heading at the segment start.  Returns ``(dx, dy)``
        arrays in metres.
        """
        s = np.asarray(s, dtype=float)
        if not self.is_transition:
            return _arc_displacement(s, self.k1, theta0)
        flat = s.ravel()
        z = _transition_displacement(*np.broadcast_arrays(
            self.length, 0.5 * (self.k1 + self.k2), 0.5 * (self.k2 - self.k1), flat, theta0))
        return z.real.reshape(s.shape), z.imag.reshape(s.shape)

    def end_displacement(self, theta0=0.0) -> tuple:
        """
        Return (dx, dy) from the start to the end of the segment, as floats.

        The same integral as ``displacement`` at s = L, with the nodes' sines
        precomputed: this is what chaining a turn's joints costs.
        """
        if not self.is_transition:
            c = chord(self.length, self.k1)
            mid = theta0 + 0.5 * self.k1 * self.length
            return c * math.cos(mid), c * math.sin(mid)
        if max(abs(self.k1), abs(self.k2)) * self.length > MAX_PANEL_PHASE:
            dx, dy = self.displacement(np.array(self.length), theta0)
            return float(dx), float(dy)
        length = self.length
        # The nodes' phases as one product with a fixed basis: on 20 nodes
        # numpy's per-call cost is the price, not the arithmetic.
        phase = np.array((0.5 * (self.k1 + self.k2) * length,
                          -0.5 * (self.k2 - self.k1) * length / math.pi, theta0)) @ _PHASE_BASIS
        z = complex(np.exp(1j * phase) @ GAUSS_WEIGHTS) * (0.5 * length)
        return z.real, z.imag


def end_displacements(segments, headings) -> list:
    """
    Return each segment's ``end_displacement(heading)``, (dx, dy) floats, in one pass.

    The one-panel transitions, as a chain of a turn mostly has, share one set
    of numpy calls: on 20 nodes a call's fixed cost is most of the price, and
    the width solves chain inside their root finders.
    """
    out: list = [None] * len(segments)
    rows, where = [], []
    for i, (seg, theta0) in enumerate(zip(segments, headings)):
        k1, k2, length = seg.k1, seg.k2, seg.length
        if k1 == k2:
            c = chord(length, k1)
            mid = theta0 + 0.5 * k1 * length
            out[i] = (c * math.cos(mid), c * math.sin(mid))
        elif max(abs(k1), abs(k2)) * length > MAX_PANEL_PHASE:
            out[i] = seg.end_displacement(theta0)
        else:
            mean_turn, wave = 0.5 * (k1 + k2) * length, -0.5 * (k2 - k1) * length / math.pi
            # cos(phase) as sin(phase + pi/2): one sine over both rows.
            rows.append((mean_turn, wave, theta0 + 0.5 * math.pi))
            rows.append((mean_turn, wave, theta0))
            where.append(i)
    if rows:
        # np.dot and a real sine: on arrays this small, matmul's dispatch and
        # a complex exp cost twice as much.
        dx_dy = np.dot(np.sin(np.dot(np.array(rows), _PHASE_BASIS)), GAUSS_WEIGHTS).tolist()
        for j, i in enumerate(where):
            half_length = 0.5 * segments[i].length
            out[i] = (dx_dy[2 * j] * half_length, dx_dy[2 * j + 1] * half_length)
    return out


@dataclass(frozen=True)
class SegmentSamples:
    """
    Many segments evaluated at once, one sample each (arrays of one shape).

    ``heading`` is turned from each segment's start, ``dx`` and ``dy`` are
    measured from it; the curvature and its derivatives are absolute.
    """

    heading: np.ndarray
    dx: np.ndarray
    dy: np.ndarray
    kappa: np.ndarray
    dkappa_dl: np.ndarray
    d2kappa_dl2: np.ndarray


def evaluate(length, k1, k2, s, theta0) -> SegmentSamples:
    """
    Evaluate segments (``length``, ``k1``, ``k2``) at ``s`` from their starts, vectorised.

    Every argument is an array of one shape: sample i lies on the segment of
    length[i], k1[i], k2[i] started at heading theta0[i].  Straights and arcs
    take eq. (3)-(4) with no curvature change and their chord; transitions
    their Gauss-Legendre quadrature, with as many panels as the sharpest
    transition needs (one set of numpy calls for a whole turn's samples).
    """
    mean, half = 0.5 * (k1 + k2), 0.5 * (k2 - k1)
    trans = k1 != k2
    span = np.where(trans, length, 1.0)  # arcs: any length, their half is 0
    w = np.pi / span
    heading = mean * s - half / w * np.sin(w * s)
    kappa = mean - half * np.cos(w * s)
    dk = half * w * np.sin(w * s)
    d2k = half * w * w * np.cos(w * s)
    c = chord(s, mean)
    z = c * np.exp(1j * (theta0 + 0.5 * mean * s))
    if trans.any():
        idx = np.flatnonzero(trans)
        z[idx] = _transition_displacement(length[idx], mean[idx], half[idx], s[idx],
                                          theta0[idx])
    return SegmentSamples(heading, z.real, z.imag, kappa, dk, d2k)


def _transition_displacement(length, mean, half, s, theta0):
    """Return dx + i dy of transitions after ``s``, by composite Gauss-Legendre."""
    max_phase = float(np.max(np.maximum(np.abs(mean - half), np.abs(mean + half)) * length))
    panels = max(1, math.ceil(max_phase / MAX_PANEL_PHASE))
    offsets = (np.arange(panels)[:, None] + _UNIT[None, :]).ravel() / panels
    u = s[:, None] * offsets[None, :]
    w = (np.pi / length)[:, None]
    phase = theta0[:, None] + mean[:, None] * u - (half[:, None] / w) * np.sin(w * u)
    return (np.exp(1j * phase) @ np.tile(GAUSS_WEIGHTS, panels)) * (0.5 * s / panels)


def _derived(length, k1, k2) -> Segment:
    """Build a segment from an already validated one's numbers, skipping the checks."""
    seg = _new_segment(Segment)
    # A frozen dataclass's fields live in its dict: one update sets all three.
    seg.__dict__.update(length=length, k1=k1, k2=k2)
    return seg


_new_segment = object.__new__


def _arc_displacement(s, k, theta0):
    """Return (dx, dy) after arc lengths ``s`` on an arc or straight from heading theta0."""
    c = chord(s, k)
    mid = theta0 + 0.5 * k * s
    return c * np.cos(mid), c * np.sin(mid)


def chord(length, kappa):
    """
    Return the chord of a circular arc, its start to its end in a straight line, m.

    An arc of ``length`` m at constant curvature ``kappa`` (1/m, positive
    turning left; 0 is a straight) turns by kappa L; its chord is
    2 sin(kappa L / 2) / kappa = L sinc(kappa L / 2) and points along the mean
    heading, half that turn on from the start.  Where |kappa L / 2| is at most
    CHORD_SERIES_BELOW the series L (1 - (kappa L / 2)^2 / 6) stands in for
    the quotient, which would divide by zero on a straight.  Numbers in give a
    float out; arrays in (broadcast together) give an array of the same
    values out.
    """
    if isinstance(length, (int, float)) and isinstance(kappa, (int, float)):
        # The scalar path without numpy: chaining a turn's joints calls this
        # for every arc in the width solves' inner loops.
        half_turn = 0.5 * kappa * length
        if abs(half_turn) > CHORD_SERIES_BELOW:
            return 2.0 * math.sin(half_turn) / kappa
        return length * (1.0 - half_turn * half_turn / 6.0)
    length = np.asarray(length, dtype=float)
    half_turn = 0.5 * kappa * length
    with np.errstate(divide='ignore', invalid='ignore'):
        quotient = 2.0 * np.sin(half_turn) / kappa  # replaced below where kappa may be 0
    return np.where(np.abs(half_turn) > CHORD_SERIES_BELOW, quotient,
                    length * (1.0 - half_turn * half_turn / 6.0))


def straight(length: float) -> Segment:
    """Make a straight of the given length, m."""
    return Segment(length, 0.0, 0.0)


def arc(length: float, kappa: float) -> Segment:
    """Make a circular arc of constant curvature ``kappa`` (1/m) and given length."""
    return Segment(length, kappa, kappa)


def transition(length: float, k1: float, k2: float) -> Segment:
    """Make a trigonometric transition curve from curvature ``k1`` to ``k2``."""
    require_positive('transition length', length)
    if k1 == k2:
        raise ValueError(f'a transition needs k1 != k2, got both {k1!r}')
    return Segment(length, k1, k2)


def transition_for_heading(dtheta: float, kappa: float, rising: bool) -> Segment:
    """
    Transition between 0 and ``kappa`` that turns the heading by ``dtheta``.

    A transition 0 -> k or k -> 0 turns by k L / 2, so L = 2 dtheta / k (eq. 9,
    L = 2 theta Rmin with k = 1/Rmin).  ``rising`` picks 0 -> kappa, otherwise
    kappa -> 0.  ``dtheta`` and ``kappa`` share their sign.
    """
    require_positive('transition curvature magnitude', abs(kappa))
    length = 2.0 * dtheta / kappa
    return transition(length, 0.0, kappa) if rising else transition(length, kappa, 0.0)
