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
Families of smooth symmetric headland turns sized by the machine's limits.

Every family is built from the paper's pieces (eqs. 3-8): trigonometric
transition curves, circular arcs and straights, so that curvature and its rate
are continuous everywhere.  Each is a half path from the pass end P0 to the
apex H, where the heading is pi/2; the whole turn is the half and its mirror
image through H (``mirror_half``), so it ends at (0, W) with heading pi.  The
halves here turn left (the next pass on the left); a right turn mirrors them.

With |kappa| <= kappa_max and |dkappa/dl| <= sigma (``limits``), a transition
changing curvature by dk is at least |dk| pi / (2 sigma) long; every family
uses that shortest length, so the turns are as tight as the limits allow.

- ``u-arc``: transition 0 -> kp, arc kp, transition kp -> 0, straight L3, with
  kp = min(kappa_max, sqrt(sigma)).  The paper's U-turn (Table 1) with its
  transitions as short as the rate limit allows and an arc of full curvature
  between them.  W >= W_uarc (L3 = 0); L3 = (W - W_uarc) / 2 in closed form.
- ``dip``: transition 0 -> kp, arc kp, transition kp -> r kp ending at H, so
  the curvature dips to r kp at the apex.  r = 1 is the semicircle, r = 0 the
  ``u-arc`` with L3 = 0: it spans W_semi <= W <= W_uarc without a straight.
- ``semicircle``: transition 0 -> kp and an arc of kp to H, no straight.  At
  kp = min(kappa_max, sqrt(2 sigma)) it is the tightest semicircle with
  transitions at its ends (W_semi: 2.005 Rmin for the paper's machine at its
  speed and a 1 rad/s steering rate, 2.115 Rmin at the paper's own
  sharpness); a smaller peak curvature kp widens it to any W >= W_semi.
- ``omega-lobe``: the generalised Omega-turn (Table 2, Figure 4): a lobe
  swinging away from the next pass (transition 0 -> -kl, arc -kl, transition
  -kl -> 0, turning by -phi), then the loop: transition 0 -> kp and an arc of
  kp to H.  The lobe is the tightest one the limits allow for its swing-out
  phi (kl = min(kappa_max, sqrt(2 sigma phi / pi))), the loop transition is
  sized by sigma, not by phi.  At phi = 0 it is the semicircle, and W falls
  strictly as phi grows, so it spans 0 < W <= W_semi.  Headings stay within
  [-phi, pi/2] on the half with phi < pi/2, so x never decreases there: the
  turn never goes behind the pass-end line.
- ``u`` and ``omega``: the paper's own turns (Tables 1 and 2, solved by
  ``width``), admitted when they happen to respect the bounds; with bounds
  None they are built unchecked, for a caller that checks them exactly
  (the auto planner checks their wheel rates, not their curvature rate).

Each family's free parameter for a working width is found in closed form
(u-arc, u) or by Brent's method on a strictly monotonic W(parameter).
"""

from dataclasses import dataclass, field, replace
import math

import numpy as np

from headland_turns.core import manoeuvres, width as width_solve
from headland_turns.core.curves import arc, Segment, straight
from headland_turns.core.limits import CurvatureBounds, within_bounds
from headland_turns.core.solvers import brentq
from headland_turns.core.turn import chain, Joints, mirror_points, Turn, TurnInfo
from headland_turns.core.validation import require_choice

#: Families in the order the planner tries them; on equal length the earlier
#: one wins, so that the paper's U-turn keeps its name when it is the shortest.
FAMILIES = ('u', 'omega', 'u-arc', 'dip', 'semicircle', 'omega-lobe')
#: The paper's turns, whose shape Rmin and W fix (no curvature rate to choose).
PAPER_FAMILIES = ('u', 'omega')

#: Brent tolerances: parameters to ~1e-15, widths then to ~1e-12 m.
_XTOL = 1e-15
_RTOL = 4.0 * np.finfo(float).eps
#: Swing-out angles searched for the Omega lobe; W(phi) crosses 0 below about
#: 1.05 rad (the classical Omega-turn's 60 deg) for every ratio of the bounds.
_PHI_BRACKET = (1.2, 1.45, 1.55)


@dataclass(frozen=True)
class Half:
    """
    The first half of a symmetric turn, P0 to H, turning left.

    ``points`` lists (name, s) of its characteristic points from P0 to H;
    ``info`` is what was solved for it (``TurnInfo``, without the family);
    ``x_h`` and ``y_h`` are the apex, so the working width is 2 y_h and the
    headland depth x_h.
    """

    family: str
    segments: tuple
    points: tuple
    info: TurnInfo
    x_h: float
    y_h: float
    #: ``chain(segments)``, kept so that building the turn does not take the
    #: quadrature again (None: the turn chains them).
    joints: Joints | None = field(default=None, repr=False, compare=False)

    @property
    def width(self) -> float:
        """Return the working width the whole turn reaches, 2 y_H, m."""
        return 2.0 * self.y_h

    @property
    def depth(self) -> float:
        """Return the headland depth, x_H (x never decreases on the half), m."""
        return self.x_h

    @property
    def length(self) -> float:
        """Return the arc length of the whole turn, m."""
        return 2.0 * sum(seg.length for seg in self.segments)

    def turn(self, speed: float, side: str = 'left', kind: str | None = None) -> Turn:
        """Build the whole turn at ``speed`` towards ``side`` (left-native)."""
        require_choice('side', side, ('left', 'right'))
        half_length = sum(seg.length for seg in self.segments)
        turn = Turn.from_half(kind or self.family, self.segments,
                              mirror_points(list(self.points), half_length), speed,
                              replace(self.info, family=self.family), self.joints)
        return turn if side == 'left' else turn.mirrored()


def _half(family, segments, info, names=None) -> Half:
    """
    Make a Half, dropping empty segments and naming a point at every joint.

    ``names`` name the end of each segment (the last is H); without them the
    joints are numbered P1, P2, ... after the empty segments are dropped.
    """
    if names is None:
        segments = tuple(seg for seg in segments if seg.length > 0.0)
        names = [f'P{i}' for i in range(1, len(segments))] + ['H']
    else:
        kept = [(n, seg) for n, seg in zip(names, segments) if seg.length > 0.0]
        names = [n for n, _ in kept[:-1]] + ['H']
        segments = tuple(seg for _, seg in kept)
    joints = chain(segments)
    points = tuple(zip(['P0', *names], joints.s))
    x, y, _ = joints.end
    return Half(family, segments, points, info, float(x), float(y), joints)


def _transition(k1, k2, bounds):
    """Return the shortest transition k1 -> k2 that respects sigma."""
    return Segment(bounds.transition_length(k2 - k1), k1, k2)


def _solve(f, lo, hi, target):
    """Return the root of f(p) = target in [lo, hi] (f monotonic) by Brent's method."""
    return brentq(lambda p: f(p) - target, lo, hi, xtol=_XTOL, rtol=_RTOL, maxiter=200)


# --- u-arc --------------------------------------------------------------------

def u_arc_segments(bounds: CurvatureBounds, l3: float) -> tuple:
    """Segments of the u-arc half: rise, full-curvature arc, fall, straight L3."""
    kp = min(bounds.kappa_max, math.sqrt(bounds.sigma))
    rise = _transition(0.0, kp, bounds)
    arc_length = max(0.0, (math.pi / 2 - kp * rise.length) / kp)
    return rise, arc(arc_length, kp), _transition(kp, 0.0, bounds), straight(l3)


def u_arc_min_width(bounds: CurvatureBounds) -> float:
    """Return W_uarc, the u-arc's working width with L3 = 0, m."""
    return 2.0 * chain(u_arc_segments(bounds, 0.0)[:3]).y[-1]


def u_arc(bounds: CurvatureBounds, width: float) -> Half | None:
    """Return the u-arc half for ``width``, or None below W_uarc."""
    curve = u_arc_segments(bounds, 0.0)[:3]
    y_c = chain(curve).y[-1]
    l3 = 0.5 * width - y_c
    if l3 < 0.0:
        return None
    kp = curve[0].k2
    return _half('u-arc', curve + (straight(l3),), TurnInfo(l3=l3, kappa_peak=kp))


# --- dip ------------------------------------------------------------------------

def dip_segments(bounds: CurvatureBounds, r: float) -> tuple:
    """Segments of the dip half: the curvature falls to r kp at the apex, 0 <= r <= 1."""
    kp = min(bounds.kappa_max, math.sqrt(2.0 * bounds.sigma / (2.0 - r * r)))
    kd = r * kp
    rise = _transition(0.0, kp, bounds)
    fall = (Segment(bounds.transition_length(kp - kd), kp, kd),) if r < 1.0 else ()
    turned = 0.5 * kp * rise.length + sum(seg.heading_change for seg in fall)
    return (rise, arc(max(0.0, (math.pi / 2 - turned) / kp), kp)) + fall


def dip(bounds: CurvatureBounds, width: float) -> Half | None:
    """Return the dip half for ``width``, or None outside [W_semi, W_uarc]."""
    def w(r):
        return 2.0 * chain(dip_segments(bounds, r)).y[-1]
    w_uarc, w_semi = w(0.0), w(1.0)
    if not w_semi <= width <= w_uarc:
        return None
    r = _solve(w, 0.0, 1.0, width)
    segs = dip_segments(bounds, r)
    return _half('dip', segs, TurnInfo(dip_ratio=r, kappa_peak=segs[0].k2,
                                       kappa_apex=segs[-1].k2))


# --- semicircle -------------------------------------------------------------------

def semicircle_segments(bounds: CurvatureBounds, kp: float) -> tuple:
    """Segments of the semicircle half of peak curvature kp <= sqrt(2 sigma)."""
    rise = _transition(0.0, kp, bounds)
    return rise, arc(max(0.0, (math.pi / 2 - 0.5 * kp * rise.length) / kp), kp)


def semicircle_peak(bounds: CurvatureBounds) -> float:
    """Return the peak curvature of the tightest semicircle, min(kappa_max, sqrt(2 sigma))."""
    return min(bounds.kappa_max, math.sqrt(2.0 * bounds.sigma))


def semicircle_min_width(bounds: CurvatureBounds) -> float:
    """Return W_semi, the tightest semicircle's working width, m."""
    return 2.0 * chain(semicircle_segments(bounds, semicircle_peak(bounds))).y[-1]


def semicircle(bounds: CurvatureBounds, width: float) -> Half | None:
    """
    Return the semicircle half for ``width``, or None below W_semi.

    Curvature <= kp while the heading turns pi/2 gives y_H >= 1/kp, so
    kp = 2/W brackets the root from below.
    """
    kp_s = semicircle_peak(bounds)

    def w(kp):
        return 2.0 * chain(semicircle_segments(bounds, kp)).y[-1]
    if width < w(kp_s):
        return None
    lo = min(2.0 / width, kp_s)
    # At kp = 2/W the width is >= W only in exact arithmetic: when the
    # transitions are short it can land an ulp below, and then lo is the root.
    if lo == kp_s or w(lo) <= width:
        kp = lo
    else:
        kp = _solve(w, lo, kp_s, width)
    return _half('semicircle', semicircle_segments(bounds, kp), TurnInfo(kappa_peak=kp))


# --- omega-lobe -------------------------------------------------------------------

def omega_lobe_segments(bounds: CurvatureBounds, phi: float) -> tuple:
    """Segments of the generalised Omega half with swing-out phi (rad), 0 <= phi < pi/2."""
    km, sigma = bounds.kappa_max, bounds.sigma
    segs: tuple = ()
    kl = min(km, math.sqrt(2.0 * sigma * phi / math.pi))
    if kl > 0.0:
        out = _transition(0.0, -kl, bounds)
        lobe_arc = arc(max(0.0, (phi - kl * out.length) / kl), -kl)
        segs = (out, lobe_arc, _transition(-kl, 0.0, bounds))
    kp = min(km, math.sqrt(sigma * (2.0 + 4.0 * phi / math.pi)))
    rise = _transition(0.0, kp, bounds)
    loop = arc(max(0.0, (math.pi / 2 + phi - 0.5 * kp * rise.length) / kp), kp)
    return segs + (rise, loop)


def omega_lobe(bounds: CurvatureBounds, width: float) -> Half | None:
    """Return the generalised Omega half for ``width``, or None above W_semi."""
    def w(phi):
        return 2.0 * chain(omega_lobe_segments(bounds, phi)).y[-1]
    if width > w(0.0):
        return None
    for hi in _PHI_BRACKET:
        if w(hi) < width:
            break
    else:
        raise ValueError(f'internal: the Omega lobe does not reach W = {width!r} m '
                         f'with bounds {bounds}')
    phi = _solve(w, 0.0, hi, width)
    segs = omega_lobe_segments(bounds, phi)
    return _half('omega-lobe', segs, TurnInfo(phi=phi, kappa_lobe=-segs[0].k2 if phi else 0.0,
                                              kappa_peak=segs[-1].k2))


# --- the paper's turns --------------------------------------------------------------

def paper_u(bounds: CurvatureBounds | None, width: float, rmin: float) -> Half | None:
    """Return the paper's modified U-turn if it reaches ``width`` within the bounds (None: any)."""
    if width < width_solve.u_turn_min_width(rmin):
        return None
    l3 = width_solve.u_turn_l3(width, rmin)
    segs = manoeuvres.u_turn_half(rmin, l3)
    if bounds is not None and not within_bounds(segs, bounds):
        return None
    return _half('u', segs, TurnInfo(l3=l3, rmin=rmin), names=('P1', 'P2', 'H'))


def paper_omega(bounds: CurvatureBounds | None, width: float, rmin: float) -> Half | None:
    """Return the paper's modified Omega-turn, turned left, if within the bounds (None: any)."""
    if width >= 2.0 * rmin:
        return None
    theta = width_solve.omega_theta(width, rmin)
    segs = tuple(seg.mirrored() for seg in manoeuvres.omega_turn_half(rmin, theta))
    if bounds is not None and not within_bounds(segs, bounds):
        return None
    return _half('omega', segs, TurnInfo(theta=theta, rmin=rmin),
                 names=('P1', 'P2', 'P3', 'H'))


def family_half(family: str, bounds: CurvatureBounds, width: float,
                rmin: float) -> Half | None:
    """Return the half of one family for ``width``, or None where it does not exist."""
    require_choice('turn family', family, FAMILIES)
    if family == 'u':
        return paper_u(bounds, width, rmin)
    if family == 'omega':
        return paper_omega(bounds, width, rmin)
    return {'u-arc': u_arc, 'dip': dip, 'semicircle': semicircle,
            'omega-lobe': omega_lobe}[family](bounds, width)
