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
A smooth forward turn from the pass end to any next-pass start pose (issue 13).

The goal is the next pass's start pose (x, y, yaw) in the turn frame (pass
end at the origin, heading +x, y left): any lateral offset, an along-track
stagger either way and a relative heading within pi +- 45 deg.  The aligned
goal (0, +-W, pi) is what ``plan_turn`` plans for a working width W, and it is
delegated to it unchanged.

The path is a chain of *elementary turns* (Fraichard and Scheuer's
continuous-curvature Dubins paths, with the paper's trigonometric transitions,
eqs. 3-8, in place of clothoids) and straights.  An elementary turn of
deflection d starts and ends at zero curvature: a transition 0 -> k, an arc
of k, a transition k -> 0, both transitions as short as the sharpness allows,
|k| pi / (2 sigma).  Up to d_lim = kappa_max^2 pi / (2 sigma) the peak must
drop below kappa_max (k L = d, no arc); beyond, the peak is kappa_max and the
start and end poses of every such turn lie on one circle about a fixed centre
Omega, so the turn's end is its start rotated by d about Omega.  Curvature and
its rate are continuous everywhere (zero at every joint between turns and
straights), |kappa| <= kappa_max and |dkappa/dl| <= sigma by construction.

Six words are solved, as Dubins's: LSL, RSR, LSR, RSL with the straight's
heading phi as the one unknown (its normal component of the remaining gap is a
scalar root, found on a grid and refined by a bracketed Newton's method on the
exact ends and slopes; the straight's length is then the gap's other
component), and LRL, RLR, where the middle turn's centre must be reached from
both ends (two planar curves intersected as polylines, refined by Newton's
method).  Each solution hits the goal to ~1e-13 m.  The candidates are tried
shortest first; the first that never crosses the crop edge (a field
boundary's, or the line through the pass end and the next pass's start) and
fits the headland depth is the turn, unless it loops (crosses itself) and a
longer candidate that fits does not.

Planning is meant to take well under a millisecond: what depends on the
machine only (the bounds, the elementary turns and their grids) is computed
once per machine (``elementary_turns``); the two CCC curves are intersected
only where their rings (annuli about the outer turns' centres) overlap, in
the lenses the law of cosines bounds (``_lens_pairs``); a candidate is
checked against the edge and the depth in plain floats from its joints and
is built as a Turn, from those joints, only if it passes; the loop test
pairs only the parts of a turn whose headings differ by nearly pi and
samples only turns two parts of which could cross.
"""

from dataclasses import dataclass, replace
from bisect import bisect_left, bisect_right
from functools import cached_property, lru_cache
import math
from typing import NamedTuple

import numpy as np

from headland_turns.core.analysis import dubins_pose_length
from headland_turns.core.auto import design_limits
from headland_turns.core.frames import Pose2D
from headland_turns.core.steering import Vehicle
from headland_turns.core.curves import (
    arc, chord, GAUSS_NODES, GAUSS_WEIGHTS, MAX_PANEL_PHASE, Segment, straight)
from headland_turns.core.limits import (
    curvature_bounds, CurvatureBounds, peak_curvature, SteeringLimits, transition_rate_gains)
from headland_turns.core.plan import plan_turn
from headland_turns.core.request import TurnRequest
from headland_turns.core.solvers import minimize_scalar
from headland_turns.core.turn import Candidate, chain, Joints, Turn, TurnInfo
from headland_turns.core.validation import require_finite

#: Largest departure of the relative heading from pi, rad (45 deg).
MAX_HEADING_OFFSET = math.pi / 4
#: The goal must be at least this far from the pass end, m, and at most 50 Rmin.
MIN_GOAL_DISTANCE = 1e-3
#: Spacing of the samples of the loop test, m: chords of 0.25 m miss an arc of
#: Rmin 3.25 m by 2.4 mm, so only paths passing within millimetres of
#: themselves could be judged wrongly.
LOOP_SPACING = 0.25
#: Tolerance of the crop-edge side test, m: the path starts and ends on the edge.
EDGE_TOL = 1e-9
#: Grid of the straight's heading (CSC) and of the outer deflections (CCC).
_GRID = 97
#: The words, as the signs of their turns (+1 left) and None for a straight.
WORDS = {'LSL': (1, None, 1), 'RSR': (-1, None, -1), 'LSR': (1, None, -1),
         'RSL': (-1, None, 1), 'LRL': (1, -1, 1), 'RLR': (-1, 1, -1)}
#: The signs of the turns of the words of three turns, as plain ints (typed).
_CCC_SIGNS = {'LRL': (1, -1, 1), 'RLR': (-1, 1, -1)}
_TWO_PI = 2.0 * math.pi
#: Brackets whose straight is shorter than minus this at both ends are skipped, m.
_NEGATIVE_STRAIGHT = 0.5
#: Brackets up to this fraction longer than the best solution are refined before it
#: is tried: the grid's lengths are that close to the solutions'.
_APPROX_SLACK = 0.05
#: Shape of a rising transition in u = s/L: heading = (k L / 2) * _G(u).
_U = 0.5 * (GAUSS_NODES + 1.0)
_G = _U - np.sin(np.pi * _U) / np.pi
#: The rising transition of a turn of deflection a, unit length: sum w exp(i a/2 G),
#: tabulated for the brackets of the solves (a constant of the quadrature).
_SHAPE_A = np.linspace(0.0, 4.0 * math.pi, 2049)
_UNIT_SHAPE = np.exp(1j * 0.5 * _SHAPE_A[:, None] * _G) @ GAUSS_WEIGHTS
#: The quadrature above as a power series in a: sum w exp(i a/2 G) =
#: sum_n (i a / 2)^n / n! M_n, M_n = sum w G^n (G in [0, 1]), and its
#: derivative by a; _SERIES_TERMS terms are exact to rounding for a up to
#: _SERIES_MAX ((a/2)^n / n! < 1e-23 there).  Plain floats: the root solves
#: call it thousands of times per goal, where one small numpy call costs more.
_SERIES_TERMS = 24
_SERIES_MAX = 2.0
_MOMENTS = [float(np.dot(GAUSS_WEIGHTS, _G ** n)) for n in range(_SERIES_TERMS + 1)]
_F_COEF = [(0.5j) ** n / math.factorial(n) * _MOMENTS[n] for n in range(_SERIES_TERMS)]
_DF_COEF = [0.5j * (0.5j) ** n / math.factorial(n) * _MOMENTS[n + 1]
            for n in range(_SERIES_TERMS)]


def _unit_rise(a: float) -> tuple:
    """Return (sum w exp(i a/2 G), its derivative by a) for a rise of deflection a / 2."""
    if a > _SERIES_MAX:
        terms = np.exp(1j * (0.5 * a) * _G) * GAUSS_WEIGHTS
        return complex(terms.sum()), complex((terms * _G).sum()) * 0.5j
    # Up to a = 0.5 (the sharp turns' d_lim within steering limits) 12 terms
    # leave (a/2)^12 / 12! < 1e-16 of the first.
    n = 12 if a <= 0.5 else _SERIES_TERMS
    f = df = 0j
    for cf, cd in zip(reversed(_F_COEF[:n]), reversed(_DF_COEF[:n])):
        f = f * a + cf
        df = df * a + cd
    return f, df


#: Grid of the outer deflections of the CCC words.
_CCC_GRID = 49
_CCC_T = np.linspace(1e-9, _TWO_PI - 1e-9, _CCC_GRID)
#: Grid of the deflections of the free three-turn solve (rad), and its seeds per word.
#: Small deflections are seeded more finely: a slight turn at one end is the
#: case this solve is for.
_FREE_T = np.concatenate(([0.01, 0.03, 0.08, 0.16], np.linspace(0.0, _TWO_PI, 25)[2:-1]))
_FREE_SEEDS = 6
#: Seeds whose gap is over this times (1 m + the goal's distance) are not refined.
_FREE_GAP = 1.0
#: The free solve runs before a candidate longer than this times the Dubins length.
_FREE_TRIGGER = 1.10


@dataclass(frozen=True)
class Elementary:
    """
    The elementary turns a pair of curvature bounds allows.

    ``lt`` is the transition 0 -> kappa_max (m), ``d_lim`` the deflection
    (rad) from which the turn has an arc of kappa_max, ``omega`` the centre of
    a left turn of at least d_lim as a complex number from its start (heading
    0): its end is omega + exp(i d) conj(omega), the start rotated about
    omega by d + 2 mu, mu = atan2(Re omega, Im omega) the angle between the
    heading and the circle's tangent, inwards at the start and outwards at
    the end.
    """

    kmax: float
    sigma: float
    lt: float
    d_lim: float
    omega: complex
    #: Curvature rate of the dip words' transitions, 1/m^2: their fall p -> kd
    #: runs between two curvatures of one sign, where a wheel's gain can be
    #: higher than on a rise from 0, so they keep the bound valid everywhere.
    dip_sigma: float = 0.0

    @classmethod
    def of(cls, bounds: CurvatureBounds, dip_sigma: float | None = None) -> 'Elementary':
        """Build the elementary turns of ``bounds`` (dips at ``dip_sigma``, default its sigma)."""
        k, sigma = bounds.kappa_max, bounds.sigma
        lt = bounds.transition_length(k)
        dx, dy = Segment(lt, 0.0, k).end_displacement()
        theta = 0.5 * k * lt
        omega = complex(dx - math.sin(theta) / k, dy + math.cos(theta) / k)
        return cls(k, sigma, lt, 2.0 * theta, omega, sigma if dip_sigma is None else dip_sigma)

    @cached_property
    def csc_grid(self) -> tuple:
        """
        Return the part of ``csc_brackets``' grid no goal changes: by the straight's heading phi.

        The ends and lengths of the first turns (rows in ``_CSC_WORDS``
        order) at wrap(phi, +-1), and where neither of two neighbours wraps
        round.
        """
        d = np.concatenate((_wrap(_PHI, 1), _wrap(_PHI, -1)))
        ends, lengths = self.ends(d).reshape(2, _GRID), self.length(d).reshape(2, _GRID)
        ok = np.abs(np.diff(d.reshape(2, _GRID), axis=1)) < math.pi
        return _frozen(ends[_CSC_FIRST], lengths[_CSC_FIRST], ok[_CSC_FIRST])

    @cached_property
    def ccc_grid(self) -> '_CccGrid':
        """Return the part of ``ccc_brackets``' grid no goal changes: by the outer deflection."""
        left = self.ends(_CCC_T)
        s1 = np.array([1.0, -1.0])[:, None]
        om2 = np.array([self.omega.conjugate(), self.omega])[:, None]
        e = np.where(s1 > 0.0, left, np.conj(left))
        d = s1 * _CCC_T
        a = e + np.exp(1j * d) * om2
        back = np.exp(-1j * d) * (e + np.conj(om2))
        # Where the outer turns have an arc, A(d1) runs on a circle about the
        # first turn's centre, and B(d3) on one about the last turn's.
        centre = (self.omega, self.omega.conjugate())
        length, a_half, back_half = _frozen(d, back, a, self.length(_CCC_T),
                                            _half_pieces(a), _half_pieces(back))[3:]
        return _CccGrid(d, back, length, a, a_half, back_half,
                        tuple(_Ring.about(z, c) for z, c in zip(a, centre)),
                        tuple(_Ring.about(z, c.conjugate()) for z, c in zip(back, centre)),
                        tuple(tuple(z) for z in a.tolist()),
                        tuple(tuple(z) for z in back.tolist()))

    def peak(self, d: float) -> float:
        """Return the peak |curvature| of the turn of deflection |d|, 1/m."""
        return min(self.kmax, math.sqrt(2.0 * self.sigma * abs(d) / math.pi))

    def length(self, d):
        """Return the arc length of the turn of deflection d (rad, any sign), m."""
        if isinstance(d, float):
            # Plain math for one turn: the refinements call this per solution.
            a = abs(d)
            if a < self.d_lim:
                return 2.0 * math.sqrt(math.pi * a / (2.0 * self.sigma))
            return 2.0 * self.lt + (a - self.d_lim) / self.kmax
        a = np.abs(d)
        small = 2.0 * np.sqrt(math.pi * a / (2.0 * self.sigma))
        big = 2.0 * self.lt + (a - self.d_lim) / self.kmax
        return np.where(a < self.d_lim, small, big)

    def end(self, d: float) -> complex:
        """Return the end of the turn of deflection d from the origin at heading 0."""
        return self.end_and_slope(d)[0]

    def end_and_slope(self, d: float) -> tuple:
        """Return ``end`` of the turn of deflection d and its derivative by d (complex)."""
        a = abs(d)
        if a == 0.0:
            return 0j, 0j
        rot = complex(math.cos(a), math.sin(a))
        if a >= self.d_lim:
            z, dz = self.omega + rot * self.omega.conjugate(), 1j * rot * self.omega.conjugate()
        else:
            lt = math.sqrt(math.pi * a / (2.0 * self.sigma))
            f, df = _unit_rise(a)
            z1 = f * (0.5 * lt)
            dz1 = f * (0.25 * lt / a) + df * (0.5 * lt)
            z = z1 + rot * z1.conjugate()
            dz = dz1 + 1j * rot * z1.conjugate() + rot * dz1.conjugate()
        # A right turn is the left one mirrored: E_R(d) = conj(E_L(-d)).
        return (z, dz) if d > 0.0 else (z.conjugate(), -dz.conjugate())

    def ends(self, d: np.ndarray) -> np.ndarray:
        """
        Return ``end`` of many deflections at once, for bracketing (complex array).

        Below d_lim the unit shape comes from a table (``_UNIT_SHAPE``),
        accurate to ~1e-6 of the turn's size: brackets only, never a solution.
        """
        a = np.abs(d)
        rot = np.exp(1j * a)
        small = np.minimum(a, self.d_lim)
        lt = np.sqrt(math.pi * small / (2.0 * self.sigma))
        # np.interp of a complex table interpolates its parts as two calls would.
        z1 = np.interp(small, _SHAPE_A, _UNIT_SHAPE) * (0.5 * lt)
        z = np.where(a >= self.d_lim, self.omega + rot * self.omega.conjugate(),
                     z1 + rot * np.conj(z1))
        return np.where(d >= 0.0, z, np.conj(z))

    def gentle_end(self, d: float, p: float) -> complex:
        """
        Return the end of the turn of deflection d whose peak is at most p (< kappa_max).

        Rise 0 -> p, arc of p, fall p -> 0, as the sharpness allows; a
        deflection too small for an arc of p peaks lower, as ``end``.  Its start
        and end lie on a circle about omega(p), as the sharp turn's on omega.
        """
        a = abs(d)
        if p >= self.peak(a):
            return self.end(d)
        lt = p * math.pi / (2.0 * self.sigma)
        theta = 0.5 * p * lt
        rise = complex((np.exp(1j * theta * _G) @ GAUSS_WEIGHTS) * (0.5 * lt))
        om = rise + complex(-math.sin(theta), math.cos(theta)) / p
        z = om + complex(math.cos(a), math.sin(a)) * om.conjugate()
        return z if d > 0.0 else z.conjugate()

    def gentle_length(self, d: float, p: float) -> float:
        """Return the arc length of ``gentle_end``'s turn, m."""
        a = abs(d)
        if p >= self.peak(a):
            return float(self.length(float(d)))
        lt = p * math.pi / (2.0 * self.sigma)
        return 2.0 * lt + (a - p * lt) / p

    def gentle_segments(self, d: float, p: float) -> tuple:
        """Return the segments of ``gentle_end``'s turn."""
        a = abs(d)
        if p >= self.peak(a):
            return self.segments(d)
        sign = math.copysign(1.0, d)
        lt = p * math.pi / (2.0 * self.sigma)
        return (Segment(lt, 0.0, sign * p), arc((a - p * lt) / p, sign * p),
                Segment(lt, sign * p, 0.0))

    def segments(self, d: float) -> tuple:
        """Return the segments of the turn of deflection d (rad, any sign)."""
        if d == 0.0:
            return ()
        sign, a = math.copysign(1.0, d), abs(d)
        k = self.peak(a)
        lt = k * math.pi / (2.0 * self.sigma)
        rise, fall = Segment(lt, 0.0, sign * k), Segment(lt, sign * k, 0.0)
        if a < self.d_lim:
            return rise, fall
        return rise, arc((a - self.d_lim) / self.kmax, sign * k), fall


def _frozen(*arrays: np.ndarray) -> tuple:
    """Return the arrays read-only: a cached table is shared by every goal planned."""
    for a in arrays:
        a.flags.writeable = False
    return arrays


class PosePath(NamedTuple):
    """
    One solved word: its deflections (rad) and straight (m) in driving order.

    A typed tuple, as ``Bracket``: cheaper to build than a frozen dataclass,
    and every goal builds a few.

    ``peaks`` caps the outer turns' curvature (1/m) where a turn-straight-turn
    word of opposite turns had to be gentler than kappa_max to exist
    (``solve_gentle``), or all three turns' of a three-turn word one of whose
    turns is gentler so as to keep off the crop edge (``solve_ccc_edge``);
    empty for sharp turns.
    """

    word: str
    pieces: tuple
    length: float
    peaks: tuple = ()


def _wrap(angle, sign):
    """Map ``angle`` to [0, 2 pi) for a left turn (sign +1), (-2 pi, 0] for a right one."""
    return sign * np.mod(sign * angle, _TWO_PI)


def _wrap1(angle: float, sign: int) -> float:
    """Return ``_wrap`` of one float, in plain math (the root finders' inner loops)."""
    return sign * ((sign * angle) % _TWO_PI)


class Bracket(NamedTuple):
    """
    Where a word has a solution, before it is refined: its approximate length, m.

    ``word`` names it, ``lo`` and ``hi`` bracket the straight's heading (CSC)
    or are the Newton start (d1, d3) (CCC).
    """

    approx: float
    word: str
    lo: float
    hi: float
    #: A sharp LSR/RSL root (lo) whose straight is negative: solve_gentle's, pending.
    gentle: bool = False


def csc_brackets(goal: complex, psi: float, el: Elementary) -> list:
    """
    Return the Brackets of the four turn-straight-turn words, from one grid.

    With phi the straight's heading, the first turn deflects wrap(phi), the
    last wrap(psi - phi), and the straight must cover the rest of the gap,
    V(phi) = goal - end1 - exp(i phi) end2: its component normal to phi
    vanishes at a solution and its component along phi is the straight's
    length, which must be >= 0.  All four words' ends come from one
    vectorised call.
    """
    phi = _PHI
    first_ends, first_lengths, first_ok = el.csc_grid
    back = psi - phi
    # wrap(back, +1) and wrap(back, -1) (_wrap) in one pass.
    d = np.mod(np.concatenate((back, -back)), _TWO_PI) * _CSC_SIGNS
    # The four words at once, rows in _CSC_WORDS order: their last turns'
    # rows of the grid by psi - phi (left, right).
    last = _CSC_LAST
    d_last = d.reshape(2, _GRID)[last]
    v = (goal - first_ends - _ROT * el.ends(d).reshape(2, _GRID)[last]) * _UNROT
    r = v.imag
    # A sign change counts only where neither deflection wraps round, and
    # a straight well below zero at both ends of a bracket is no path.
    ok = first_ok & (np.abs(d_last[:, 1:] - d_last[:, :-1]) < math.pi)
    # Opposite turns keep theirs: a gentler turn may close the gap (solve_gentle).
    ok[:2] &= np.maximum(v.real[:2, :-1], v.real[:2, 1:]) > -_NEGATIVE_STRAIGHT
    sign = np.sign(r)
    rows, i = np.nonzero(ok & (sign[:, :-1] != sign[:, 1:]))
    # The grid's lengths at the brackets' ends only: most of the grid has none.
    both = (np.concatenate((rows, rows)), np.concatenate((i, i + 1)))
    total = (first_lengths[both] + np.maximum(v.real[both], 0.0)
             + el.length(d_last[both])).reshape(2, -1)
    approx = np.minimum(total[0], total[1]).tolist()
    return [Bracket(a, _CSC_WORDS[w], lo, hi) for a, w, lo, hi in
            zip(approx, rows.tolist(), phi[i].tolist(), phi[i + 1].tolist())]


#: The turn-straight-turn words in csc_brackets' order (the same-way ones first)
#: and their first and last turns' rows of its grids (left, right by phi; left,
#: right by psi - phi).
_CSC_WORDS = ('LSL', 'RSR', 'LSR', 'RSL')
_PHI = np.linspace(0.0, _TWO_PI, _GRID)
_ROT = np.exp(1j * _PHI)
_UNROT = np.conj(_ROT)
_CSC_FIRST = np.array([0, 1, 0, 1])
_CSC_LAST = np.array([0, 1, 1, 0])
#: The signs of the grid by psi - phi's rows (left, right), end to end.
_CSC_SIGNS = np.repeat([1.0, -1.0], _GRID)


def refine_csc(br: Bracket, goal: complex, psi: float, el: Elementary):
    """
    Solve a CSC bracket by Brent's method on the straight's heading; None if not one.

    Where an LSR's or RSL's straight would be negative, the answer is a
    gentle Bracket (``solve_gentle`` pending) whose length is the sharp
    turns' plus the overlap: the gentler turn must make that up (an
    estimate for the order, as the grid's, not a bound).
    """
    s1, _, s2 = WORDS[br.word]

    def gap(p):
        e = complex(math.cos(p), math.sin(p))
        return (goal - el.end(_wrap1(p, s1)) - e * el.end(_wrap1(psi - p, s2))) * e.conjugate()
    f_lo, f_hi = gap(br.lo).imag, gap(br.hi).imag
    if f_lo == 0.0 or f_hi == 0.0:
        p = br.lo if f_lo == 0.0 else br.hi
    elif (f_lo < 0.0) == (f_hi < 0.0):
        return None  # the table's bracket was not one of the exact residual
    else:
        p = _csc_root(goal, psi, s1, s2, el, br.lo, br.hi, f_lo)
    a, b = _wrap1(p, s1), _wrap1(psi - p, s2)
    length = gap(p).real
    if length < -1e-12:
        # Opposite turns too close for a straight between them: a gentler turn
        # moves its centre outwards, so that they meet with none.
        if s1 == s2:
            return None
        return Bracket(float(el.length(a) + el.length(b) - length), br.word, p, p, gentle=True)
    length = max(0.0, length)
    return PosePath(br.word, (a, length, b), float(el.length(a) + length + el.length(b)))


def _csc_root(goal: complex, psi: float, s1: int, s2: int, el: Elementary, lo: float,
              hi: float, f_lo: float) -> float:
    """
    Return the straight's heading in [lo, hi] where the gap's normal component vanishes.

    Newton's method on the exact ends and slopes (``Elementary.end_and_slope``):
    with e = exp(i phi), gap = (goal - E1(a) - e E2(b)) conj(e), a and b
    the turns' deflections (da/dphi = 1, db/dphi = -1), so
    d gap / d phi = -E1'(a) conj(e) + E2'(b) - i E2(b) - i gap.  Every step
    narrows the bracket and one that would leave it bisects instead, so it
    converges to rounding like the Brent's method it replaces, in a few
    plain-float steps.
    """
    def gap_and_slope(p):
        e = complex(math.cos(p), math.sin(p))
        e1, de1 = el.end_and_slope(_wrap1(p, s1))
        e2, de2 = el.end_and_slope(_wrap1(psi - p, s2))
        gap = (goal - e1 - e * e2) * e.conjugate()
        return gap.imag, (-de1 * e.conjugate() + de2 - 1j * e2 - 1j * gap).imag
    # Brent's tolerance (1e-15 + 4 eps |phi|).
    return _bracketed_newton(gap_and_slope, 0.5 * (lo + hi), lo, hi, f_lo, 1e-15, 8.9e-16)


def _gentle_gap(word: str, which: int, phi: float, p: float, goal: complex, psi: float,
                el: Elementary) -> complex:
    """Return the gap left by the word with no straight, turn ``which`` (0, 1) capped at p."""
    s1, _, s2 = WORDS[word]
    a, b = _wrap1(phi, s1), _wrap1(psi - phi, s2)
    e1 = el.gentle_end(a, p) if which == 0 else el.end(a)
    e2 = el.gentle_end(b, p) if which == 1 else el.end(b)
    return goal - e1 - complex(math.cos(phi), math.sin(phi)) * e2


def solve_gentle(word: str, phi: float, goal: complex, psi: float,
                 el: Elementary) -> PosePath | None:
    """
    Solve LSR or RSL with no straight, one turn's peak p below kappa_max; None if neither.

    Where the sharp word's straight would be negative (its two circles closer
    than their inner tangent allows), the word with a straight of zero and
    one turn capped at p is the shortest of its kind: the unknowns are the
    heading phi at the inflection and p, the equations the two components of
    the gap, refined by Newton's method (finite-difference Jacobian) from the
    sharp root ``phi``.  Both turns are tried as the gentle one; the shorter
    solution that converges to 1e-12 m wins.
    """
    s1, _, s2 = WORDS[word]
    best = None
    for which in (0, 1):
        x = _newton_gentle(word, which, phi, goal, psi, el)
        if x is None:
            continue
        q, p = x
        a, b = _wrap1(q, s1), _wrap1(psi - q, s2)
        len1 = el.gentle_length(a, p) if which == 0 else float(el.length(a))
        len2 = el.gentle_length(b, p) if which == 1 else float(el.length(b))
        peaks = (p, el.kmax) if which == 0 else (el.kmax, p)
        path = PosePath(word, (a, 0.0, b), len1 + len2, peaks)
        if best is None or path.length < best.length:
            best = path
    return best


def _newton_gentle(word, which, phi, goal, psi, el):
    """Refine (phi, p) of ``solve_gentle``; None unless it converges with 0 < p < kappa_max."""
    x = _newton_2d(lambda v: _gentle_gap(word, which, v[0], v[1], goal, psi, el),
                   np.array([phi, 0.9 * el.kmax]), np.array([1e-7, 1e-7 * el.kmax]), 12,
                   inside=lambda v: 0.2 * el.kmax < v[1] < el.kmax,
                   better=lambda new, old: abs(new) < abs(old) or abs(new) < 1e-12)
    return (float(x[0]), float(x[1])) if x is not None and 0.0 < x[1] < el.kmax else None


def _newton_2d(gap_of, x, h, steps, inside, better):
    """
    Solve gap_of(x) = 0 for two unknowns and a complex gap (the end point's miss), or None.

    Newton's method with a forward-difference Jacobian (steps ``h``); a step
    is halved (up to 8 times) until the point is ``inside`` the word's
    domain and its gap is ``better`` than the last.  ``gap_of`` returns None
    where the word has no path: the solve fails there.
    """
    # Plain floats: the unknowns are two, and numpy's per-call cost on
    # two-element arrays was most of the price of a step.
    x, h = (float(x[0]), float(x[1])), (float(h[0]), float(h[1]))
    gap = gap_of(x)
    for _ in range(steps):
        if gap is None:
            return None
        if abs(gap) < 1e-12:
            return x
        cols = []
        for moved_x, step in (((x[0] + h[0], x[1]), h[0]), ((x[0], x[1] + h[1]), h[1])):
            moved = gap_of(moved_x)
            if moved is None:
                return None
            cols.append((moved - gap) / step)
        # The 2 x 2 system by Cramer's rule: np.linalg's call costs more than the solve.
        c0, c1 = cols
        det = c0.real * c1.imag - c1.real * c0.imag
        if det == 0.0:
            return None
        dx = (-((gap.real * c1.imag - c1.real * gap.imag) / det),
              -((c0.real * gap.imag - gap.real * c0.imag) / det))
        for _ in range(8):
            trial = (x[0] + dx[0], x[1] + dx[1])
            if inside(trial):
                new_gap = gap_of(trial)
                if new_gap is not None and better(new_gap, gap):
                    break
            dx = (0.5 * dx[0], 0.5 * dx[1])
        else:
            return None
        x, gap = trial, new_gap
    return None


def solve_ccc_free(goal: complex, psi: float, el: Elementary) -> list:
    """
    Return LRL and RLR solutions whose turns may be of any size, small ones included.

    ``ccc_brackets`` finds the middle turn's centre from both ends, which
    needs a middle turn with an arc (deflection >= d_lim) and outer turns on
    its grid; where the shortest turn is an inflection with a small turn at
    one end (r L R: a slight right, the left turn, then a right) or a small
    middle turn, it misses it.  Here the unknowns are the first two
    deflections (the third is the rest of the goal's heading), seeded from a
    grid of the gap (tabulated ends, ``Elementary.ends``) at its local
    minima and refined by Newton's method on the exact ends and slopes
    (``Elementary.end_and_slope``) to 1e-13 m.
    """
    out: list = []
    for word in ('LRL', 'RLR'):
        for d1, d2 in _free_seeds(word, goal, psi, el):
            x = _newton_free(word, d1, d2, goal, psi, el)
            if x is not None:
                path = PosePath(word, x, float(sum(el.length(float(d)) for d in x)))
                if not any(_same(q, path) for q in out):
                    out.append(path)
    return out


def _free_seeds(word, goal, psi, el):
    """
    Yield seeds (d1, d2) of ``solve_ccc_free``: local minima of the gap on grids.

    Each of the three deflections in turn is the one left to the goal's
    heading, so that a small one is seeded as finely as the grid allows.
    """
    signs = _CCC_SIGNS[word]
    u, v = np.meshgrid(_FREE_T, _FREE_T, indexing='ij')
    for free in range(3):
        given = [i for i in range(3) if i != free]
        d = [None, None, None]
        d[given[0]], d[given[1]] = signs[given[0]] * u, signs[given[1]] * v
        d[free] = _wrap(psi - d[given[0]] - d[given[1]], signs[free])
        e = el.ends(np.concatenate([x.ravel() for x in d])).reshape(3, *u.shape)
        gap = np.abs(e[0] + np.exp(1j * d[0]) * e[1] + np.exp(1j * (d[0] + d[1])) * e[2]
                     - goal)
        # Local minima of the gap (over the 8 neighbours), smallest first.
        pad = np.pad(gap, 1, constant_values=np.inf)
        near = np.min([pad[1 + i:pad.shape[0] - 1 + i, 1 + j:pad.shape[1] - 1 + j]
                       for i in (-1, 0, 1) for j in (-1, 0, 1) if i or j], axis=0)
        # A seed far off the goal does not converge: the grid's step moves
        # the end by at most about its spacing times the goal's distance.
        idx = np.flatnonzero(((gap <= near) & (gap < _FREE_GAP * (1.0 + abs(goal)))).ravel())
        for i in idx[np.argsort(gap.ravel()[idx])][:_FREE_SEEDS]:
            yield float(d[0].ravel()[i]), float(d[1].ravel()[i])


def _newton_free(word, d1, d2, goal, psi, el):
    """
    Refine (d1, d2) of ``solve_ccc_free``; None unless it converges inside the word.

    The third deflection keeps the seed's turn count (no wrap inside the
    iteration, so that a last turn near zero is not thrown a circle away);
    all three must have the word's signs at the end.
    """
    s1, s2, s3 = _CCC_SIGNS[word]
    offset = _wrap1(psi - d1 - d2, s3) - (psi - d1 - d2)
    for _ in range(25):
        d3 = psi - d1 - d2 + offset
        e1, de1 = el.end_and_slope(d1)
        e2, de2 = el.end_and_slope(d2)
        e3, de3 = el.end_and_slope(d3)
        r1 = complex(math.cos(d1), math.sin(d1))
        r12 = complex(math.cos(d1 + d2), math.sin(d1 + d2))
        gap = e1 + r1 * e2 + r12 * e3 - goal
        if abs(gap) < 1e-13:
            inside = all(0.0 <= s * d < _TWO_PI for s, d in ((s1, d1), (s2, d2), (s3, d3)))
            return (d1, d2, d3) if inside else None
        j2 = r1 * de2 + 1j * r12 * e3 - r12 * de3
        j1 = de1 + 1j * r1 * e2 + j2 - r1 * de2
        det = j1.real * j2.imag - j1.imag * j2.real
        if det == 0.0 or abs(d1) > 2.0 * _TWO_PI or abs(d2) > 2.0 * _TWO_PI:
            return None
        d1 -= (gap.real * j2.imag - gap.imag * j2.real) / det
        d2 -= (j1.real * gap.imag - j1.imag * gap.real) / det
    return None


#: Peaks (fractions of kappa_max) a turn of ``solve_ccc_edge`` steps down through.
_EDGE_PEAKS = (0.95, 0.9, 0.8, 0.7, 0.6, 0.5, 0.4, 0.3, 0.2)
#: ``solve_ccc_edge`` keeps this far inside the edge's tolerance (m), so that a
#: dense sampling of its touch point never reads below -EDGE_TOL; its
#: bisection stops at 1e-7 kappa_max (lengths within ~1e-6 m of the touch).
_EDGE_AIM = 0.1 * EDGE_TOL


def solve_ccc_edge(path: PosePath, goal: complex, psi: float, el: Elementary,
                   into_of) -> PosePath | None:
    """
    Return an LRL or RLR like ``path`` that keeps off the crop edge, one turn gentler; or None.

    A three-turn word's sharp solution is rigid (three unknowns, the goal's
    three coordinates); capping one turn's peak at p < kappa_max frees one,
    and as p falls the turn widens and the path moves.  Where the sharp word
    crosses the crop edge (a headland edge nearly along the passes leaves an
    Omega-like turn little room), p is stepped down (_EDGE_PEAKS) until the
    solution (``_newton_2d`` on the first two deflections, continued from the
    last) keeps off it, ``into_of(path)`` (m into the crop) <= _EDGE_AIM, and
    then bisected back up to where it just touches: the shortest of the
    family on the headland side.  Each of the three turns is tried as the
    gentle one; the shortest wins.
    """
    best = None
    for which in range(3):
        found = _edge_continuation(path, which, goal, psi, el, into_of)
        if found is not None and (best is None or found.length < best.length):
            best = found
    return best


def _gentle_ccc(word, which, d1, d2, offset, p, el):
    """Return the deflections and peaks of a gentle three-turn word, or None off its signs."""
    d = (d1, d2, offset - d1 - d2)
    if not all(0.0 < s * x < _TWO_PI for s, x in zip(_CCC_SIGNS[word], d)):
        return None
    return d, tuple(p if i == which else el.kmax for i in range(3))


def _gentle_ccc_gap(word, which, v, offset, p, goal, el):
    """Return the gentle three-turn word's end minus the goal, or None off its signs."""
    got = _gentle_ccc(word, which, float(v[0]), float(v[1]), offset, p, el)
    if got is None:
        return None
    (d1, d2, d3), peaks = got
    e = [el.gentle_end(d, q) for d, q in zip((d1, d2, d3), peaks)]
    return (e[0] + complex(math.cos(d1), math.sin(d1)) * e[1]
            + complex(math.cos(d1 + d2), math.sin(d1 + d2)) * e[2] - goal)


def _edge_continuation(path, which, goal, psi, el, into_of):
    """Step turn ``which``'s peak down until off the edge, then bisect up (``solve_ccc_edge``)."""
    word = path.word
    offset = sum(path.pieces)  # d1 + d2 + d3 of the sharp solution: the turn count kept

    def solve(p, seed):
        x = _newton_2d(lambda v: _gentle_ccc_gap(word, which, v, offset, p, goal, el),
                       np.array(seed), np.array([1e-7, 1e-7]), 20, inside=lambda v: True,
                       better=lambda new, old: abs(new) < abs(old) or abs(new) < 1e-12)
        if x is None:
            return None
        got = _gentle_ccc(word, which, float(x[0]), float(x[1]), offset, p, el)
        if got is None:
            return None
        d, peaks = got
        length = sum(el.gentle_length(a, q) for a, q in zip(d, peaks))
        return PosePath(word, d, float(length), peaks)

    seed, bad, good = path.pieces[:2], el.kmax, None
    for f in _EDGE_PEAKS:
        got = solve(f * el.kmax, seed)
        if got is None:
            return None
        if into_of(got) <= _EDGE_AIM:
            good = (f * el.kmax, got)
            break
        bad, seed = f * el.kmax, got.pieces[:2]
    if good is None:
        return None
    while bad - good[0] > 1e-7 * el.kmax:
        mid = 0.5 * (bad + good[0])
        got = solve(mid, good[1].pieces[:2])
        if got is not None and into_of(got) <= _EDGE_AIM:
            good = (mid, got)
        else:
            bad = mid
    return good[1]


class _Ring(NamedTuple):
    """
    An annulus about ``centre`` that holds a polyline: inner <= |z - centre| <= outer, m.

    Where the polyline's points turn about the centre one way, piece by
    piece less than pi (a spiral or a circle, as the CCC curves), ``angles``
    are their angles about it, unwrapped and times ``turning`` (+-1) so
    that they rise, less ``offset``: piece i's points lie between angles i
    and i + 1 (``sectors_meeting``).  Empty where they do not.
    """

    centre: complex
    inner: float
    outer: float
    angles: tuple = ()
    turning: float = 1.0
    offset: float = 0.0

    @classmethod
    def about(cls, z: np.ndarray, centre: complex) -> '_Ring':
        """Return the ring about ``centre`` of the polyline z (complex): nearest and farthest."""
        p, step = z[:-1], np.diff(z)
        t = np.clip(((centre - p) * np.conj(step)).real / np.abs(step) ** 2, 0.0, 1.0)
        inner = float(np.abs(p + t * step - centre).min())
        theta = np.unwrap(np.angle(z - centre))
        turning = 1.0 if theta[-1] >= theta[0] else -1.0
        rise = np.diff(turning * theta)
        # A piece through (or next to) the centre spans no sector.
        star = inner > 0.0 and bool(np.all((rise > 0.0) & (rise < 0.5 * math.pi)))
        return cls(centre, inner, float(np.abs(z - centre).max()),
                   tuple((turning * theta).tolist()) if star else (), turning)

    def moved(self, goal: complex, turn: complex) -> '_Ring':
        """Return the ring of the polyline goal - turn z (a rigid motion of it)."""
        return _Ring(goal - turn * self.centre, self.inner, self.outer, self.angles, self.turning,
                     self.offset + math.atan2(-turn.imag, -turn.real))

    def pieces_near(self, z: np.ndarray, half: np.ndarray) -> np.ndarray:
        """
        Return the pieces of the polyline z (complex) that may have a point in the ring.

        A piece's points lie within half its length (``half``) of its nearer
        end, so no nearer to the centre than that end less ``half``, and no
        farther than its farther end.
        """
        r = np.abs(z - self.centre)
        tol = _RING_TOL * (1.0 + self.outer)
        return np.flatnonzero((np.maximum(r[:-1], r[1:]) >= self.inner - tol)
                              & (np.minimum(r[:-1], r[1:]) - half <= self.outer + tol))

    def sectors_meeting(self, lo: float, hi: float) -> set:
        """Return the pieces of the ring's polyline that may have points at angles in [lo, hi]."""
        th = self.angles
        a, b = sorted((self.turning * (lo - self.offset), self.turning * (hi - self.offset)))
        out: set = set()
        for n in range(math.floor((a - th[-1]) / _TWO_PI), math.ceil((b - th[0]) / _TWO_PI) + 1):
            x, y = a - n * _TWO_PI, b - n * _TWO_PI
            if y >= th[0] and x <= th[-1]:
                # Piece i spans angles i to i + 1: it meets [x, y] where
                # angle i <= y and angle i + 1 >= x.
                out.update(range(max(0, bisect_left(th, x) - 1),
                                 min(len(th) - 2, bisect_right(th, y) - 1) + 1))
        return out


#: Relative margin of the rings' tests, for rounding (a ring is 2.4 m across or more).
_RING_TOL = 1e-9
#: Margin of the lenses' angles, rad, for rounding.
_LENS_TOL = 1e-9


def _lens_pairs(ring_a: _Ring, ring_b: _Ring) -> list | None:
    """
    Return (pieces of A, pieces of B) per lens that may cross, of the rings' polylines; or None.

    A crossing lies in both rings, so in one of the two lenses where they
    overlap, one on either side of the line through the centres: its angle
    about either centre is within ``_lens_angles`` of that line, on that
    side, and the pieces holding it are those whose sectors meet those
    angles (``_Ring.sectors_meeting``): a few.  None where a ring has no
    sectors or the centres coincide.
    """
    gap = ring_b.centre - ring_a.centre
    dist = abs(gap)
    if not (ring_a.angles and ring_b.angles and dist > 0.0):
        return None
    t0, t1 = _lens_angles(dist, ring_a, ring_b)
    s0, s1 = _lens_angles(dist, ring_b, ring_a)
    base = math.atan2(gap.imag, gap.real)
    return [(sorted(ring_a.sectors_meeting(base + side * t0, base + side * t1)),
             sorted(ring_b.sectors_meeting(base + math.pi - side * s0,
                                           base + math.pi - side * s1)))
            for side in (1.0, -1.0)]


def _lens_angles(dist: float, ring: _Ring, other: _Ring) -> tuple:
    """
    Return [t0, t1], rad: the angles about ``ring``'s centre, from the other's, of their overlap.

    The law of cosines, cos t = (r^2 + D^2 - s^2) / (2 r D) for a point r
    from one centre and s from the other (D apart), over the rings' radii:
    it falls with s, and with r is convex or rising, so its extremes are at
    the corners or at r = sqrt(D^2 - s^2).  Widened by _LENS_TOL.
    """
    def cos_at(r, s):
        return (r * r + dist * dist - s * s) / (2.0 * r * dist)
    r0, r1, s0, s1 = ring.inner, ring.outer, other.inner, other.outer
    top = max(cos_at(r0, s0), cos_at(r1, s0))
    star = math.sqrt(max(0.0, dist * dist - s1 * s1))
    low = cos_at(star, s1) if r0 <= star <= r1 else min(cos_at(r0, s1), cos_at(r1, s1))
    return (max(0.0, math.acos(max(-1.0, min(1.0, top))) - _LENS_TOL),
            min(math.pi, math.acos(max(-1.0, min(1.0, low))) + _LENS_TOL))


class _CccGrid(NamedTuple):
    """
    The goal-independent part of ``ccc_brackets``' grid, rows LRL and RLR.

    ``d`` the outer deflections, ``length`` their turns' lengths (one row),
    ``a`` the middle turn's centre from the start, A(d1), and ``back``
    exp(-i d3) (end3 + conj(omega2)), so that B(d3) = goal - exp(i psi)
    back; half the lengths of both polylines' pieces, the rings that hold A
    and ``back``, and the points of both as plain complex numbers.
    """

    d: np.ndarray
    back: np.ndarray
    length: np.ndarray
    a: np.ndarray
    a_half: np.ndarray
    back_half: np.ndarray
    a_rings: tuple
    back_rings: tuple
    a_points: tuple
    back_points: tuple


def _half_pieces(z: np.ndarray) -> np.ndarray:
    """Return half the lengths of the pieces of polylines z (complex, one a row)."""
    return 0.5 * np.abs(np.diff(z, axis=1))


def ccc_brackets(goal: complex, psi: float, el: Elementary) -> list:
    """
    Return the Brackets of LRL and RLR: crossings of two curves of the middle centre.

    The middle turn (a deflection of at least d_lim, so its start and end lie
    on the circle about its centre) must have one centre seen from both ends:
    A(d1) = end1 + exp(i d1) omega2 from the start, B(d3) = goal -
    exp(i (psi - d3)) (end3 + conj(omega2)) from the goal.  The two curves are
    intersected as polylines (``_polyline_crossings``); a right turn's ends
    are a left one's mirrored.
    """
    grid = el.ccc_grid
    turn = complex(math.cos(psi), math.sin(psi))
    d, length = grid.d, grid.length
    out = []
    for w, word in enumerate(('LRL', 'RLR')):
        ring_a, ring_b = grid.a_rings[w], grid.back_rings[w].moved(goal, turn)
        # Rings whose discs are apart hold no crossing: the goal is too far for three turns.
        if abs(ring_a.centre - ring_b.centre) > (ring_a.outer + ring_b.outer) * (1.0 + _RING_TOL):
            continue
        for i, j, u, v in _polyline_crossings(grid, w, ring_a, ring_b, goal, turn):
            p, q = d[w, i] + u * (d[w, i + 1] - d[w, i]), d[w, j] + v * (d[w, j + 1] - d[w, j])
            mid = _wrap1(psi - q - p, _CCC_SIGNS[word][1])
            approx = float(length[i] + length[j] + el.length(mid))
            out.append(Bracket(approx, word, float(p), float(q)))
    return out


def refine_ccc(br: Bracket, goal: complex, psi: float, el: Elementary) -> PosePath | None:
    """Solve a CCC bracket by Newton's method; None if it is no such path."""
    s1, s2, s3 = _CCC_SIGNS[br.word]
    om2 = el.omega if s2 > 0 else el.omega.conjugate()
    x = _newton_ccc((br.lo, br.hi), goal, psi, om2, el)
    if x is None:
        return None
    p, q = x
    if not (0.0 < s1 * p < _TWO_PI and 0.0 < s3 * q < _TWO_PI):
        return None
    mid = _wrap1(psi - q - p, s2)
    if abs(mid) < el.d_lim:
        return None
    return PosePath(br.word, (p, mid, q), float(el.length(p) + el.length(mid) + el.length(q)))


def _newton_ccc(x, goal, psi, om2, el):
    """
    Refine a crossing of the CCC curves, A(d1) = B(d3), by Newton's method.

    Returns (d1, d3), or None if it does not converge to 1e-13 m.
    """
    p, q = float(x[0]), float(x[1])
    for _ in range(20):
        e1, de1 = el.end_and_slope(p)
        e3, de3 = el.end_and_slope(q)
        r1 = complex(math.cos(p), math.sin(p))
        r3 = complex(math.cos(psi - q), math.sin(psi - q))
        tail = e3 + om2.conjugate()
        gap = e1 + r1 * om2 - goal + r3 * tail
        if abs(gap) < 1e-13:
            return p, q
        jp = de1 + 1j * r1 * om2
        jq = -1j * r3 * tail + r3 * de3
        det = jp.real * jq.imag - jp.imag * jq.real
        if det == 0.0:
            return None
        p -= (gap.real * jq.imag - gap.imag * jq.real) / det
        q -= (jp.real * gap.imag - jp.imag * gap.real) / det
    return None


def _polyline_crossings(grid: '_CccGrid', w: int, ring_a: _Ring, ring_b: _Ring,
                        goal: complex, turn: complex) -> list:
    """
    Return (i, j, u, v): piece i of A(d1) crosses piece j of B(d3) at fractions u, v (row w).

    A crossing is a point of both curves, so of both rings: only the pieces
    of each that may reach it are paired (``_lens_pairs``, or where the
    rings have no sectors those of each that reach the other's ring), and
    solved in plain floats: a few of the grid's, where a numpy call would
    cost more than a pair.
    """
    blocks = _lens_pairs(ring_a, ring_b)
    if blocks is None:
        b = goal - turn * grid.back[w]
        blocks = [(ring_b.pieces_near(grid.a[w], grid.a_half[w]).tolist(),
                   ring_a.pieces_near(b, grid.back_half[w]).tolist())]
    za, back = grid.a_points[w], grid.back_points[w]
    out: dict = {}
    for near_a, near_b in blocks:
        if len(near_a) * len(near_b) > _PLAIN_PAIRS:
            for i, j, u, v in _crossings_at(grid.a[w], goal - turn * grid.back[w], near_a, near_b):
                out.setdefault((i, j), (u, v))
            continue
        for i in near_a:
            pa, da = za[i], za[i + 1] - za[i]
            for j in near_b:
                pb = goal - turn * back[j]
                db, r = goal - turn * back[j + 1] - pb, pb - pa
                den = da.real * db.imag - da.imag * db.real
                if den == 0.0:
                    continue
                u = (r.real * db.imag - r.imag * db.real) / den
                v = (r.real * da.imag - r.imag * da.real) / den
                if 0.0 <= u <= 1.0 and 0.0 <= v <= 1.0:
                    out.setdefault((i, j), (u, v))
    # The lenses may share pieces (rings nearly touching): each crossing once, in order.
    return [(i, j, *out[i, j]) for i, j in sorted(out)]


#: Most pairs of pieces ``_polyline_crossings`` solves in plain floats (more: one numpy pass).
_PLAIN_PAIRS = 32


def _crossings_at(za: np.ndarray, zb: np.ndarray, near_a: list, near_b: list) -> list:
    """Return ``_polyline_crossings``' crossings of pieces near_a of za and near_b of zb, numpy."""
    ia, jb = np.array(near_a), np.array(near_b)
    pa, pb = za[ia][:, None], zb[jb]
    da, db, r = za[ia + 1][:, None] - pa, zb[jb + 1] - pb, pb - pa

    def cross(p, q):
        return p.real * q.imag - p.imag * q.real
    den = cross(da, db)
    with np.errstate(divide='ignore', invalid='ignore'):
        u = cross(r, db) / den
        v = cross(r, da) / den
    i, j = np.nonzero((den != 0.0) & (u >= 0.0) & (u <= 1.0) & (v >= 0.0) & (v <= 1.0))
    return list(zip(ia[i].tolist(), jb[j].tolist(), u[i, j].tolist(), v[i, j].tolist()))


def dip_half(d: float, kd: float, el: Elementary) -> tuple | None:
    """
    Return a left turn of deflection d > 0 from curvature 0 to kd >= 0, or None.

    Rise 0 -> p, arc of p, fall p -> kd, both transitions as short as sigma
    allows; they turn (2 p^2 - kd^2) pi / (4 sigma), so the peak is
    p = min(kappa_max, sqrt((4 sigma d / pi + kd^2) / 2)) and the arc takes
    the rest.  None where p would fall below kd (d too small for the dip).
    """
    sigma = el.dip_sigma
    p = min(el.kmax, math.sqrt((4.0 * sigma * d / math.pi + kd * kd) / 2.0))
    if p <= kd or d <= 0.0:
        return None
    rise = Segment(p * math.pi / (2.0 * sigma), 0.0, p)
    fall = Segment((p - kd) * math.pi / (2.0 * sigma), p, kd)
    rest = d - rise.heading_change - fall.heading_change
    return (rise, arc(max(0.0, rest / p), p), fall)


def dip_segments(word: str, d1: float, kd: float, d2: float, el: Elementary) -> tuple | None:
    """
    Return the segments of a dip word (LDL, RDR), or None where it does not exist.

    ``d1`` and ``d2`` are the halves' deflections as magnitudes, ``kd`` the
    dip's curvature magnitude.
    Two turns the same way whose curvature dips to kd between them instead
    of falling to 0 on a straight: the second half is a dip half driven
    backwards (``Segment.reversed``).  kd = 0 is LSL (RSR) with no straight.
    """
    sign = 1.0 if word == 'LDL' else -1.0
    first, second = dip_half(d1, kd, el), dip_half(d2, kd, el)
    if first is None or second is None:
        return None
    segs = first + tuple(seg.reversed() for seg in reversed(second))
    segs = tuple(seg for seg in segs if seg.length > 0.0)
    return segs if sign > 0 else tuple(seg.mirrored() for seg in segs)


def _dip_pieces(d: float, kd: float, el: Elementary) -> tuple | None:
    """
    Return (peak, rise, arc, fall) lengths of ``dip_half``'s turn in plain floats, or None.

    The same numbers as ``dip_half`` without building Segments: the dip's
    Newton evaluates its end a few hundred times per goal.
    """
    sigma = el.dip_sigma
    p = min(el.kmax, math.sqrt((4.0 * sigma * d / math.pi + kd * kd) / 2.0))
    if p <= kd or d <= 0.0:
        return None
    rise, fall = p * math.pi / (2.0 * sigma), (p - kd) * math.pi / (2.0 * sigma)
    rest = d - 0.5 * p * rise - 0.5 * (p + kd) * fall
    return p, rise, max(0.0, rest / p), fall


def _dip_end(d1: float, kd: float, d2: float, el: Elementary) -> complex | None:
    """
    Return the end of the left dip word (``dip_segments``) as a complex number, or None.

    Its four transitions' ends by one Gauss-Legendre quadrature (one numpy
    call; each turns by well under the quadrature's one-panel phase), its two
    arcs by their chords, chained in plain floats.
    """
    first, second = _dip_pieces(d1, kd, el), _dip_pieces(d2, kd, el)
    if first is None or second is None:
        return None
    p1, r1, a1, f1 = first
    p2, r2, a2, f2 = second
    # Driving order: rise 0 -> p1, arc p1, fall p1 -> kd, rise kd -> p2, arc p2, fall p2 -> 0.
    pieces = ((r1, 0.0, p1), (a1, p1, p1), (f1, p1, kd), (f2, kd, p2), (a2, p2, p2),
              (r2, p2, 0.0))
    heads, rows, theta = [], [], 0.0
    for length, k1, k2 in pieces:
        heads.append(theta)
        if k1 != k2:
            rows.append((0.5 * (k1 + k2) * length, -0.5 * (k2 - k1) * length / math.pi, theta))
        theta += 0.5 * (k1 + k2) * length
    z = np.exp(1j * (np.array(rows) @ _DIP_BASIS)) @ GAUSS_WEIGHTS
    end, t = 0j, 0
    for (length, k1, k2), h in zip(pieces, heads):
        if k1 != k2:
            end += complex(z[t]) * (0.5 * length)
            t += 1
        elif length > 0.0:
            end += chord(length, k1) * complex(math.cos(h + 0.5 * k1 * length),
                                               math.sin(h + 0.5 * k1 * length))
    return end


#: Phase at the Gauss nodes of a transition = (mean turn, -(half change) L / pi, start) @ this.
_DIP_BASIS = np.vstack((_U, np.sin(np.pi * _U), np.ones_like(_U)))


def _dip_gap(word, x, total, goal, el):
    """Return the dip word's end minus the goal (complex), or None where it does not exist."""
    end = _dip_end(float(x[0]), float(x[1]), total - float(x[0]), el)
    if end is None:
        return None
    return (end if word == 'LDL' else end.conjugate()) - goal


def solve_dip(word: str, goal: complex, psi: float, el: Elementary) -> list:
    """
    Return the dip word's PosePath to ``goal`` at heading ``psi`` (at most one).

    Unknowns: the first half's deflection d1 (the second's is the rest of the
    total, pi +- 45 deg) and the dip curvature kd.  Seeded on a coarse grid
    and refined by Newton's method to 1e-12 m.  This fills the gap of the
    elementary words between the tightest single turn and the turn with a
    straight of zero length (the families' dip, generalised to a stagger and
    an angle).
    """
    sign = 1.0 if word == 'LDL' else -1.0
    total = abs(_wrap1(psi, int(sign)))
    seeds = []
    for f in (0.2, 0.5, 0.8):
        for r in (0.1, 0.5, 0.85):
            x = (f * total, r * el.kmax)
            gap = _dip_gap(word, x, total, goal, el)
            if gap is not None:
                seeds.append((abs(gap), x))
    seeds.sort(key=lambda t: t[0])
    for _, x in seeds[:2]:
        x = _newton_dip(word, np.array(x), total, goal, el)
        if x is not None:
            d1, kd = float(x[0]), float(x[1])
            segs = dip_segments(word, d1, kd, total - d1, el)
            assert segs is not None
            return [PosePath(word, (sign * d1, kd, sign * (total - d1)),
                             float(sum(seg.length for seg in segs)))]
    return []


def _newton_dip(word, x, total, goal, el):
    """Refine (d1, kd) of a dip word by Newton's method; None unless it converges, kd >= 0."""
    x = _newton_2d(lambda v: _dip_gap(word, v, total, goal, el), x,
                   np.array([1e-7, 1e-7 * el.kmax]), 30,
                   inside=lambda v: 0.0 < v[0] < total and -0.5 * el.kmax < v[1] < el.kmax,
                   better=lambda new, old: True)
    return x if x is not None and x[1] >= 0.0 else None


def candidates(goal: complex, psi: float, el: Elementary):
    """
    Yield solved words, shortest first, refining only as many as are asked for.

    The brackets of all six words are ordered by their approximate length;
    every bracket within _APPROX_SLACK of the shortest unrefined one is
    refined before the shortest solution so far is handed out, so the order
    is exact up to the grid.  The dip word of the goal's side (LDL to the
    left) is tried when the same-side word with a straight (LSL) has no
    solution (refined first) that turns by less than a full circle more than
    the goal's heading: it is where that straight would be negative.  Its
    bracket's length is a true lower bound, the elementary turn through the
    same heading (the quickest turn within the bounds).  An LSR or RSL whose
    straight would be negative becomes a gentle bracket (``solve_gentle``),
    refined in its turn.  The free three-turn solve (``solve_ccc_free``, the
    costliest) runs only before a candidate longer than _FREE_TRIGGER times
    the Dubins length within 1/kappa_max (a lower bound of any path) would
    be handed out, or when none is left.
    """
    brackets = sorted(csc_brackets(goal, psi, el) + ccc_brackets(goal, psi, el),
                      key=lambda b: b.approx)
    same = 'LSL' if goal.imag > 0.0 else 'RSR'
    solved = [p for p in (refine_csc(b, goal, psi, el) for b in brackets if b.word == same)
              if isinstance(p, PosePath)]
    brackets = [b for b in brackets if b.word != same]
    # The dip fills in where the same-side word's straight would be negative:
    # then LSL has no solution but ones that turn a full circle more.
    total = abs(_wrap1(psi, 1 if goal.imag > 0.0 else -1))
    if not any(abs(abs(q.pieces[0]) + abs(q.pieces[2]) - total) < 1e-9 for q in solved):
        brackets.append(Bracket(float(el.length(total)), 'LDL' if goal.imag > 0.0 else 'RDR',
                                0.0, 0.0))
        brackets.sort(key=lambda b: b.approx)
    solved.sort(key=lambda q: q.length)
    lower = dubins_pose_length(goal.real, goal.imag, psi, 1.0 / el.kmax)[0]
    free_done = False
    seen: list = []
    while True:
        while brackets and (not solved or brackets[0].approx
                            <= solved[0].length * (1.0 + _APPROX_SLACK)):
            for path in _refine(brackets.pop(0), goal, psi, el):
                if isinstance(path, Bracket):
                    brackets.append(path)
                    brackets.sort(key=lambda b: b.approx)
                # Two brackets may refine to one solution; keep it once.
                elif not any(_same(q, path) for q in seen + solved):
                    solved.append(path)
            solved.sort(key=lambda q: q.length)
        if not free_done and (not solved or solved[0].length > _FREE_TRIGGER * lower):
            free_done = True
            solved += [q for q in solve_ccc_free(goal, psi, el)
                       if not any(_same(q, r) for r in seen + solved)]
            solved.sort(key=lambda q: q.length)
            continue
        if not solved:
            return
        seen.append(solved.pop(0))
        yield seen[-1]


def _refine(br: Bracket, goal: complex, psi: float, el: Elementary) -> list:
    """Return the solutions of one bracket (none or one, or a gentle Bracket) by its method."""
    if br.word in ('LDL', 'RDR'):
        return solve_dip(br.word, goal, psi, el)
    if br.gentle:
        gentle = solve_gentle(br.word, br.lo, goal, psi, el)
        return [] if gentle is None else [gentle]
    refine = refine_csc if WORDS[br.word][1] is None else refine_ccc
    path = refine(br, goal, psi, el)
    return [] if path is None else [path]


def _same(p: PosePath, q: PosePath) -> bool:
    """Tell whether two solved words are one path (their pieces within 1e-9)."""
    return p.word == q.word and max(abs(u - v) for u, v in zip(p.pieces, q.pieces)) < 1e-9


def solve_words(goal: complex, psi: float, el: Elementary) -> list:
    """Return every solution of the six words, and of the dip word, shortest first."""
    return list(candidates(goal, psi, el))


def path_segments(path: PosePath, el: Elementary) -> tuple:
    """Return the segments of a solved word in driving order."""
    a, mid, b = path.pieces
    if path.word in ('LDL', 'RDR'):
        segs = dip_segments(path.word, abs(a), mid, abs(b), el)
        assert segs is not None
        return segs
    middle = (straight(mid),) if WORDS[path.word][1] is None else el.segments(mid)
    if len(path.peaks) == 3:
        return tuple(seg for d, p in zip(path.pieces, path.peaks)
                     for seg in el.gentle_segments(d, p))
    if path.peaks:
        return (el.gentle_segments(a, path.peaks[0]) + middle
                + el.gentle_segments(b, path.peaks[1]))
    return el.segments(a) + middle + el.segments(b)


@dataclass(frozen=True)
class CropEdge:
    """
    The crop edge as a line through ``a`` and ``b`` (turn frame, m).

    The headland is the side the pass end drives into (its heading +x).
    """

    ax: float
    ay: float
    bx: float
    by: float

    def vector(self) -> tuple:
        """
        Return (sign, norm, dx, dy): the edge's vector, its length and which side is the headland.

        ``side`` is sign ((p - a) x (b - a)) / norm.  ValueError if the edge
        runs along the passes (it has no headland side).
        """
        dx, dy = self.bx - self.ax, self.by - self.ay
        if dy == 0.0:
            raise ValueError('the crop edge must not run along the passes')
        # The pass end heads into the headland: (1, 0) decides the sign.
        return (1.0 if dy >= 0.0 else -1.0), math.hypot(dx, dy), dx, dy

    def side(self, x, y):
        """Return the signed distance of points from the edge, m, >= 0 on the headland side."""
        sign, norm, dx, dy = self.vector()
        return sign * ((np.asarray(x) - self.ax) * dy - (np.asarray(y) - self.ay) * dx) / norm


def edge_through(goal_x: float, goal_y: float) -> CropEdge:
    """Return the default crop edge: the line through the pass end and the next pass's start."""
    return CropEdge(0.0, 0.0, goal_x, goal_y)


def extreme_points(turn: Turn, direction: float) -> np.ndarray:
    """
    Return the arc lengths where the distance along a normal to ``direction`` can peak.

    The distance of the path from a line of heading ``direction`` (rad) is
    stationary where the path runs parallel to it, heading = direction + n pi;
    heading is monotonic inside every segment, so those points, the joints
    and the ends are all its extremes.  Arcs have them in closed form,
    transitions by a bracketed Newton's method on eq. (4) (``_heading_root``).
    """
    found = list(turn.segment_starts)
    headings = [0.0]
    for seg in turn.segments[:-1]:
        headings.append(headings[-1] + seg.heading_change)
    found += [found[i] + u for i, u in _parallel_at(turn.segments, headings, direction)]
    return np.array(found)


def _parallel_at(segs, headings, direction: float):
    """
    Yield (segment index, arc length from its start) where heading = direction + n pi.

    ``headings`` are the segments' start headings.  Arcs have the points in
    closed form, transitions by ``_heading_root``; a straight has none.
    """
    for i, (seg, theta) in enumerate(zip(segs, headings)):
        t1 = theta + seg.heading_change
        lo, hi = min(theta, t1), max(theta, t1)
        for n in range(math.ceil((lo - direction) / math.pi),
                       math.floor((hi - direction) / math.pi) + 1):
            target = direction + n * math.pi - theta
            if seg.k1 == seg.k2:
                if seg.k1 != 0.0:
                    yield i, target / seg.k1
                continue
            u = _heading_root(0.5 * (seg.k1 + seg.k2), 0.5 * (seg.k2 - seg.k1), seg.length,
                              target)
            if u is not None:
                yield i, u


def _heading_root(mean: float, half: float, length: float, target: float) -> float | None:
    """
    Return where a transition has turned by ``target`` (0 < u < length), or None if nowhere.

    Its heading mean u - half L / pi sin(pi u / L) is monotonic (its
    derivative, the curvature, keeps one sign), so Newton's method inside a
    bracket that every step narrows (bisection where a step would leave it)
    converges to the root to rounding, as Brent's method did to 1e-14 m,
    in a few plain-float steps instead of a scipy call.
    """
    w = math.pi / length

    def f(u):
        return mean * u - half / w * math.sin(w * u) - target
    f_lo, f_hi = f(0.0), f(length)
    if not f_lo * f_hi < 0.0:
        return None
    # Within 1e-15 of the length a step is rounding (Brent's method stopped at 1e-14 m).
    return _bracketed_newton(lambda u: (f(u), mean - half * math.cos(w * u)),
                             length * f_lo / (f_lo - f_hi), 0.0, length, f_lo,
                             1e-15 * length, 0.0)


def _bracketed_newton(value_and_slope, x: float, lo: float, hi: float, f_lo: float,
                      atol: float, rtol: float) -> float:
    """
    Return the root in [lo, hi] of the function ``value_and_slope`` gives with its slope.

    Newton's method from ``x`` inside a bracket (``f_lo``: the value's sign
    at ``lo``) that every step narrows; a step that would leave it bisects
    instead.  A step under ``atol + rtol |x|`` is rounding: it converges to
    that, like the Brent's method it replaces, in a few plain-float steps.
    """
    for _ in range(100):
        f, slope = value_and_slope(x)
        if f == 0.0:
            return x
        if (f < 0.0) == (f_lo < 0.0):
            lo = x
        else:
            hi = x
        step = x - f / slope if slope != 0.0 else 0.5 * (lo + hi)
        tol = atol + rtol * abs(x)
        if abs(step - x) <= tol:
            return step if lo <= step <= hi else x
        if not lo < step < hi:
            step = 0.5 * (lo + hi)
        if hi - lo <= tol:
            return step
        x = step
    return x


def _depth_and_incursion(segs: tuple, joints: Joints, edge: CropEdge) -> tuple:
    """
    Return (headland depth, how far into the crop), m, of a candidate, in plain floats.

    The depth is the largest x (extremes where the heading is pi/2 + n pi),
    the incursion the deepest point on the crop's side of the edge (extremes
    where the path runs parallel to it, ``_extremes``), 0 if none.  From the
    segments and joints: a candidate that loses is never built as a Turn nor
    evaluated in numpy, where a call's fixed cost is most of the price.
    """
    direction = math.atan2(edge.by - edge.ay, edge.bx - edge.ax)
    depth = max(0.0, max(z.real for z in _extremes(segs, joints, 0.5 * math.pi)))
    sign, norm, dx, dy = edge.vector()
    scale = sign / norm
    side = min(scale * ((z.real - edge.ax) * dy - (z.imag - edge.ay) * dx)
               for z in _extremes(segs, joints, direction))
    return depth, max(0.0, -side)


def _extremes(segs: tuple, joints: Joints, direction: float) -> list:
    """Return the positions (complex) of ``extreme_points``: joints, heading = direction + n pi."""
    found = [complex(x, y) for x, y in zip(joints.x, joints.y)]
    for i, u in _parallel_at(segs, joints.heading, direction):
        seg, theta = segs[i], joints.heading[i]
        if seg.k1 == seg.k2:
            mid = theta + 0.5 * seg.k1 * u
            rise = chord(u, seg.k1) * complex(math.cos(mid), math.sin(mid))
        else:
            rise = _rise_to(seg, u, theta)
        found.append(complex(joints.x[i], joints.y[i]) + rise)
    return found


def _rise_to(seg: Segment, u: float, theta0: float) -> complex:
    """
    Return a transition's displacement after arc length u from its start at heading theta0.

    Eqs. (7)-(8) by the composite Gauss-Legendre rule of ``curves`` (as many
    panels as its phase needs), in plain floats for one point.
    """
    mean, half, w = 0.5 * (seg.k1 + seg.k2), 0.5 * (seg.k2 - seg.k1), math.pi / seg.length
    panels = max(1, math.ceil(max(abs(seg.k1), abs(seg.k2)) * seg.length / MAX_PANEL_PHASE))
    z = 0j
    for k in range(panels):
        for node, weight in zip(_NODES, _WEIGHTS):
            t = u * (k + node) / panels
            phase = theta0 + mean * t - half / w * math.sin(w * t)
            z += weight * complex(math.cos(phase), math.sin(phase))
    return z * (0.5 * u / panels)


#: The Gauss-Legendre rule of ``curves`` on [0, 1] as plain floats (``_rise_to``).
_NODES = [float(v) for v in 0.5 * (GAUSS_NODES + 1.0)]
_WEIGHTS = [float(v) for v in GAUSS_WEIGHTS]


def loops(turn: Turn, joints: Joints | None = None) -> bool:
    """
    Tell whether the turn's path, sampled every LOOP_SPACING m as a polyline, crosses itself.

    Where pieces i and j of the polyline cross (the first such pair), the
    pieces between close a simple polygon whose corner at the crossing turns
    by less than pi, so its tangent turns by more than pi between them (the
    turning-tangent theorem: a simple polygon's exterior angles sum to
    2 pi).  A piece's chord runs within the heading range over it, at most
    kappa_peak * spacing from its start's; so only the pairs whose start
    headings differ by more than pi less twice that can cross, and are
    tested, and none where the heading's range over the whole turn is at
    most pi (a path turning by at most pi cannot loop) or where no two
    segments both turn and lie close enough for such pieces
    (``_segments_apart``).  ``joints`` are ``chain(turn.segments)`` where the
    caller has them.
    """
    segs = turn.segments
    joints = chain(segs) if joints is None else joints
    if max(joints.heading) - min(joints.heading) <= math.pi * (1.0 + 1e-12):
        return False
    n = max(2, math.ceil(turn.length / LOOP_SPACING) + 1)
    spacing = turn.length / (n - 1)
    reach = math.pi - 2.0 * peak_curvature(segs) * spacing - 1e-9
    if _segments_apart(segs, joints, reach, spacing):
        return False
    s = np.linspace(0.0, turn.length, n)
    heading = _headings(turn, np.array(joints.heading), s)
    i, j = np.nonzero(np.triu(np.abs(heading[None, :-1] - heading[:-1, None]) > reach, 2))
    if i.size == 0:
        return False
    smp = turn.at_s(s)
    return _pieces_cross(smp.x + 1j * smp.y, i, j)


def _segments_apart(segs: tuple, joints: Joints, reach: float, spacing: float) -> bool:
    """
    Tell whether no two parts of the turn can hold pieces of ``loops``' polyline that cross.

    Pieces that cross start within 2 ``spacing`` of each other (each is a
    chord at most ``spacing`` long through the crossing), and their start
    headings differ by more than ``reach``.  The turn is cut into parts at
    most _APART_PART long (``_parts``); a part's headings lie between its
    ends', and each of its points is within half its length of one of its
    two ends.  Where every pair of parts is too far apart, or of headings
    too close, for both, no pieces can cross: most turns need no samples.
    """
    pos, heading, half = _parts(segs, joints)
    lo = [u if u < v else v for u, v in zip(heading, heading[1:])]
    hi = [v if u < v else u for u, v in zip(heading, heading[1:])]
    # A pair turned by more than reach has a part starting below top - reach
    # and one ending above bottom + reach: only those few are paired, in
    # plain floats (a part of a monotonic heading's turn is one or the other
    # only near its ends).
    top, bottom = max(hi), min(lo)
    early = [i for i, x in enumerate(lo) if top - x > reach]
    late = [j for j, x in enumerate(hi) if x - bottom > reach]
    for i in early:
        for j in late:
            if max(hi[j] - lo[i], hi[i] - lo[j]) <= reach:
                continue
            near = min(abs(pos[i] - pos[j]), abs(pos[i] - pos[j + 1]),
                       abs(pos[i + 1] - pos[j]), abs(pos[i + 1] - pos[j + 1]))
            if near - half[i] - half[j] <= 2.0 * spacing + 1e-9:
                return False
    return True


#: Longest part of a segment in ``_segments_apart``'s test, m.
_APART_PART = 1.0


def _parts(segs: tuple, joints: Joints) -> tuple:
    """
    Return (ends as complex, headings there, half lengths) of the turn cut into short parts.

    Segments are cut into equal parts at most _APART_PART m long, their
    inner cuts in closed form on arcs and straights (chords) and by
    ``_rise_to`` on transitions, the joints as they are.  Plain lists:
    ``_segments_apart`` pairs a few of them.
    """
    pos, heading, half = [complex(joints.x[0], joints.y[0])], [joints.heading[0]], []
    for k, (seg, theta) in enumerate(zip(segs, joints.heading)):
        n = max(1, math.ceil(seg.length / _APART_PART))
        start = complex(joints.x[k], joints.y[k])
        for m in range(1, n):
            u = seg.length * m / n
            if seg.k1 == seg.k2:
                mid = theta + 0.5 * seg.k1 * u
                pos.append(start + chord(u, seg.k1) * complex(math.cos(mid), math.sin(mid)))
                heading.append(theta + seg.k1 * u)
            else:
                pos.append(start + _rise_to(seg, u, theta))
                heading.append(theta + 0.5 * (seg.k1 + seg.k2) * u - 0.5 * (seg.k2 - seg.k1)
                               * seg.length / math.pi * math.sin(math.pi * u / seg.length))
        pos.append(complex(joints.x[k + 1], joints.y[k + 1]))
        heading.append(joints.heading[k + 1])
        half += [0.5 * seg.length / n] * n
    return pos, heading, half


def _headings(turn: Turn, joints: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Return the turn's heading at arc lengths ``s`` (eq. 4), its joints' headings given."""
    starts = turn.segment_starts
    index = np.clip(np.searchsorted(starts, s, side='right') - 1, 0, len(turn.segments) - 1)
    length, k1, k2 = (np.array(v)[index] for v in zip(*(
        (seg.length, seg.k1, seg.k2) for seg in turn.segments)))
    u = s - starts[index]
    mean, half = 0.5 * (k1 + k2), 0.5 * (k2 - k1)
    w = np.pi / np.where(k1 != k2, length, 1.0)
    return joints[index] + mean * u - half / w * np.sin(w * u)


def _pieces_cross(z: np.ndarray, i: np.ndarray, j: np.ndarray) -> bool:
    """Tell whether piece i of the polyline z (complex) crosses piece j, for any pair given."""
    da, r = np.diff(z), z[j] - z[i]
    a, b = da[i], da[j]
    den = a.real * b.imag - a.imag * b.real
    with np.errstate(divide='ignore', invalid='ignore'):
        u = (r.real * b.imag - r.imag * b.real) / den
        w = (r.real * a.imag - r.imag * a.real) / den
    return bool(np.any((den != 0.0) & (u > 0.0) & (u < 1.0) & (w > 0.0) & (w < 1.0)))


def _check_goal(request: TurnRequest, x: float, y: float, yaw: float) -> float:
    """Validate the goal; return its heading wrapped to [0, 2 pi)."""
    for name, value in (('x', x), ('y', y), ('yaw', yaw)):
        require_finite(f'next-pass start {name}', value)
    psi = math.fmod(yaw, _TWO_PI) % _TWO_PI
    off = psi - math.pi
    if abs(off) > MAX_HEADING_OFFSET * (1.0 + 1e-12):
        raise ValueError(f'the next pass must head back within pi +- 45 deg of the pass, got '
                         f'yaw {yaw!r} rad ({math.degrees(off):+.4g} deg from pi)')
    dist = math.hypot(x, y)
    if dist < MIN_GOAL_DISTANCE:
        raise ValueError(f'the next pass starts {dist:.3g} m from the pass end; it must be at '
                         f'least {MIN_GOAL_DISTANCE} m away')
    if dist > 50.0 * request.rmin * (1.0 + 1e-9):
        raise ValueError(f'the next pass must start within 50 Rmin = '
                         f'{50.0 * request.rmin:.6g} m of the pass end, got {dist:.6g} m')
    if y == 0.0:
        raise ValueError('the next pass must start to one side of the pass (y != 0); '
                         f'got ({x!r}, {y!r})')
    return psi


def _is_aligned(x: float, y: float, psi: float) -> bool:
    """Tell whether the goal is the aligned next pass (0, +-W, pi) that plan_turn plans."""
    return x == 0.0 and psi == math.pi


def plan_pose_turn(request: TurnRequest, x: float, y: float, yaw: float,
                   edge: CropEdge | None = None, fits=None) -> Turn:
    """
    Plan the shortest smooth forward turn from the pass end to the pose (x, y, yaw).

    The pose is the next pass's start in the turn frame (m, m, rad); yaw is
    taken modulo 2 pi and must be within pi +- 45 deg.  ``request`` (type
    'auto') gives Rmin, the speed, the machine, its limits and the headland
    depth; its width, skip and side are replaced by the pose.  The aligned
    pose (0, +-W, pi) is the auto turn of width W, planned by ``plan_turn``;
    its min speed is used only there.  ``edge`` is the crop edge (default the
    line through the pass end and the pose), never crossed.  ``fits``, if
    given, is a further test of a candidate (``Turn`` -> None if it fits, or
    the reason it does not: a field boundary's, ``headland.fit_pose_turn``);
    an aligned turn that fails it gives way to the words.

    Raises ValueError with the reason when no candidate fits: the heading or
    the distance out of range, every candidate crossing the crop edge or
    deeper than the headland allows.
    """
    if request.kind != 'auto':
        raise ValueError(f"a pose-to-pose turn is of type 'auto', got {request.kind!r}")
    x, y, yaw = float(x), float(y), float(yaw)
    psi = _check_goal(request, x, y, yaw)
    reasons: list = []
    if edge is None and _is_aligned(x, y, psi):
        side = 'left' if y > 0.0 else 'right'
        turn = plan_turn(replace(request, width=abs(y), skip=1, side=side))
        why = None if fits is None else fits(turn)
        if why is None:
            return turn
        reasons.append(f'{turn.family} {turn.length:.4g} m: {why}')
    edge = edge_through(x, y) if edge is None else edge
    if edge.side(x, y) < -EDGE_TOL:
        raise ValueError(f'the next pass at ({x:.6g}, {y:.6g}) starts {-edge.side(x, y):.3g} m '
                         'inside the crop; it must start on the crop edge or the headland')
    # Its heading must point into the crop: the side of a point one metre on.
    if edge.side(x + math.cos(psi), y + math.sin(psi)) >= edge.side(x, y):
        raise ValueError(f'the next pass at ({x:.6g}, {y:.6g}) heading {yaw:.6g} rad would '
                         'start out of the crop, into the headland')
    # Within the design rate (turn.design_rate_fraction of the machine's), as auto.
    limits = None if request.limits is None else design_limits(request)
    bounds, el = elementary_turns(request.rmin, request.speed, request.vehicle, limits)
    tried: list = []
    crossing: list = []
    looping = None
    for path in candidates(complex(x, y), psi, el):
        segs, joints = _chain_of(path, el)
        depth, into = _depth_and_incursion(segs, joints, edge)
        tried.append(Candidate(path.word, path.length, depth))
        if into > EDGE_TOL:
            reasons.append(f'{path.word} {path.length:.4g} m crosses the crop edge by '
                           f'{into:.3g} m')
            if path.word in _CCC_SIGNS and not path.peaks:
                crossing.append(path)
            continue
        if request.max_depth is not None and depth > request.max_depth * (1.0 + 1e-12):
            reasons.append(f'{path.word} {path.length:.4g} m needs a headland depth of '
                           f'{depth:.4g} m, over the limit of '
                           f'{request.max_depth:.4g} m')
            continue
        # Built once, with the candidates tried so far: what it returns if it wins.
        turn = _turn(path, segs, joints, request.speed, bounds, tuple(tried))
        why = None if fits is None else fits(turn)
        if why is not None:
            reasons.append(f'{path.word} {path.length:.4g} m: {why}')
            continue
        # A loop only where no candidate is loop-free, even a longer one.
        if loops(turn, joints):
            looping = looping or turn
            continue
        return turn
    # No sharp word keeps off the crop edge: a three-turn word one of whose
    # turns is gentler may (solve_ccc_edge), shortest first.
    for path in crossing:
        kept = _edge_turn(path, complex(x, y), psi, el, request, bounds, edge, fits, tried)
        if kept is not None:
            return kept
    if looping is not None:
        return replace(looping, info=replace(looping.info, candidates=tuple(tried)))
    if not tried:
        raise ValueError(f'internal: no word reaches ({x!r}, {y!r}, {yaw!r})')
    raise ValueError(f'no forward turn within the limits reaches ({x:.6g}, {y:.6g}, '
                     f'{yaw:.6g} rad) without crossing the crop edge or the headland depth'
                     + ('' if fits is None else ' or leaving the field') + ': '
                     + '; '.join(reasons))


def _edge_turn(path, goal, psi, el, request, bounds, edge, fits, tried) -> Turn | None:
    """Return ``solve_ccc_edge``'s turn for a word that crossed the edge if it fits, or None."""
    def into_of(q):
        return _depth_and_incursion(*_chain_of(q, el), edge)[1]
    gentle = solve_ccc_edge(path, goal, psi, el, into_of)
    if gentle is None:
        return None
    segs, joints = _chain_of(gentle, el)
    depth, into = _depth_and_incursion(segs, joints, edge)
    tried.append(Candidate(f'{gentle.word}-edge', gentle.length, depth))
    turn = _turn(gentle, segs, joints, request.speed, bounds, tuple(tried))
    if (into > EDGE_TOL or loops(turn, joints)
            or (request.max_depth is not None and depth > request.max_depth * (1.0 + 1e-12))
            or (fits is not None and fits(turn) is not None)):
        return None
    return turn


@lru_cache(maxsize=64)
def elementary_turns(rmin: float, speed: float, vehicle: Vehicle | None,
                     limits: SteeringLimits | None) -> tuple:
    """
    Return (curvature bounds, Elementary) the pose words are planned within, for a machine.

    The bounds are ``limits.curvature_bounds``'; with a rate limit, the rises
    from and falls to 0 go to the limit itself, as auto's do (the
    conservative sigma is the worst wheel's gain at full lock held all along
    the transition, 0.82 of the limit on the paper's machine), at
    ``elementary_sigma``, and the dips keep the conservative one.  A plain
    function of the machine and its limits, cached as the request's
    invariant it is (with the elementary turns' grids, ``Elementary``'s
    cached tables): a planner plans for one machine, goal after goal.
    """
    bounds = curvature_bounds(rmin, speed, vehicle, limits)
    if limits is None or limits.max_rate is None:
        return bounds, Elementary.of(bounds)
    sharp = elementary_sigma(vehicle or Vehicle(), bounds.kappa_max, speed, limits.max_rate)
    dip_sigma, bounds = bounds.sigma, replace(
        bounds, sigma=max(sharp, bounds.sigma),
        sigma_source='max steering rate on the rises from and falls to 0')
    return bounds, Elementary.of(bounds, dip_sigma)


#: Peaks of the rises 0 -> p (fractions of kappa_max) whose gains are compared
#: for ``elementary_sigma``: the largest is refined between its neighbours.
_RISE_FRACTIONS = np.linspace(0.125, 1.0, 8)


def elementary_sigma(vehicle: Vehicle, kappa_max: float, speed: float,
                     max_rate: float) -> float:
    """
    Return the curvature rate (1/m^2) at which no rise 0 -> p <= kappa_max exceeds the rate limit.

    A transition 0 -> p of curvature rate sigma peaks at the wheel steering
    rate v sigma G(0, p) (``limits.transition_rate_gains``), so every rise and
    fall of an elementary turn (peak p <= kappa_max) is within ``max_rate``
    at max_rate / (v max_p G(0, p)).  The gains are compared on a grid of p
    and the largest refined (bounded Brent) unless it is at kappa_max, where
    G peaks for the paper's machine (the inner wheel's gain grows with the
    curvature).  A plain function of the machine: cached, as the request's
    invariant it is.
    """
    peaks = kappa_max * _RISE_FRACTIONS

    def gain(p):
        return float(transition_rate_gains(vehicle, [0.0], [float(p)])[0][0])
    gains = transition_rate_gains(vehicle, np.zeros(len(peaks)), peaks)[0]
    i = int(np.argmax(gains))
    top = float(gains[i])
    if i < len(peaks) - 1:
        lo = 0.0 if i == 0 else float(peaks[i - 1])
        res = minimize_scalar(lambda p: -gain(p), bounds=(lo, float(peaks[i + 1])),
                              method='bounded', options={'xatol': 1e-10 * kappa_max})
        top = max(top, -float(res.fun))
    # A hair inside the limit, as auto's searches aim (limit_violations allows 1e-9).
    return max_rate * (1.0 - 1e-10) / (speed * top)


def _chain_of(path: PosePath, el: Elementary) -> tuple:
    """Return (segments of positive length, their joints) of a solved word."""
    segs = tuple(seg for seg in path_segments(path, el) if seg.length > 0.0)
    return segs, chain(segs)


def _turn(path: PosePath, segs: tuple, joints: Joints, speed: float, bounds,
          tried: tuple) -> Turn:
    """Build the Turn of a solved word (``_chain_of``), its joints named P1, P2, ... and E."""
    starts = joints.s
    points = {'P0': 0.0, **{f'P{i}': float(s) for i, s in enumerate(starts[1:-1], 1)},
              'E': float(starts[-1])}
    info = TurnInfo(kappa_peak=peak_curvature(segs), bounds=bounds, family=f'pose-{path.word}',
                    candidates=tried)
    return Turn.from_chain(f'auto:pose-{path.word}', segs, points, speed, info, joints)


def plan_between(request: TurnRequest, pass_end: Pose2D, next_start: Pose2D) -> Turn:
    """
    Plan the turn from ``pass_end`` to ``next_start``, two poses in one fixed frame.

    The next pass's start is taken into the pass end's frame (the turn frame)
    and planned there by ``plan_pose_turn``; ValueError says why not.
    """
    x, y, yaw = pass_end.to_local(next_start.x, next_start.y, next_start.yaw)
    return plan_pose_turn(request, float(x), float(y), float(yaw))
