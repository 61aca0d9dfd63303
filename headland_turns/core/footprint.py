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
The machine's footprint and the area it sweeps along a turn.

The turn is planned for the reference point OT only; the tractor's body and
its implement reach further.  The footprint is a set of rectangles:

- the ``Body``: length ``ahead`` of and ``behind`` OT along the heading, and
  its ``width``, centred on the path;
- a ``Mounted`` implement, rigid on the tractor: its centre ``offset`` metres
  behind OT, ``width`` across, ``depth`` along the heading;
- a ``Trailed`` implement: the hitch ``hitch`` metres behind the rear axle
  (``Machine.rear_axle`` behind OT: LTR for model II, 0 for model I), a
  drawbar of length L = ``drawbar`` to the implement's own axle, and its
  rectangle (``width`` x ``depth``) centred on that axle.

Trailer kinematics (the hitch is dragged).  With a = the hitch's distance
behind OT, theta the tractor's heading, kappa the path's curvature and
theta_t the implement's heading, psi = theta - theta_t obeys

    d theta_t / ds = (sin psi - a kappa cos psi) / L,
    d psi / ds     = kappa - (sin psi - a kappa cos psi) / L.

``trailer`` integrates it exactly per sample: between two samples the hitch is
moved along the chord joining them, and along a straight the relative angle
of a dragged axle is a tractrix, tan(psi/2) = tan(psi_0/2) exp(-c/L) after a
chord of length c.  The error is that of replacing the hitch's path by its
chords, bounded like the footprint's below (test_footprint checks it against
solve_ivp on the equation above).  On a straight (kappa = 0) the same law
says the implement's lateral offset from the tractor's line, L sin psi,
decays exponentially with length constant L: that sets the run-in it needs
(``run_in_length``).  It off-tracks inside turns: on an arc of radius R its
axle settles on a radius sqrt(R^2 + a^2 - L^2).

The swept area.  Between two samples each rectangle moves by a small rigid
motion.  Every point the moving rectangle covers that it did not cover at the
first sample was crossed by one of its edges, so the swept area is the
rectangle at every sample plus, for every edge and every pair of consecutive
samples, the quadrilateral that edge sweeps: its two positions joined by the
chords of its end points (``pair_pieces``).  Where the edge turns about a
point of itself (the inner tip of a wide implement about the turn's centre)
that quadrilateral is a bow tie and becomes its two triangles.  The union of
these pieces is the swept area up to how far any point's path bows away from
its chord between samples, and that is bounded by the sampling step ds:

    chord error <= max |p''| ds^2 / 8,  |p''| <= kappa + (|dkappa/ds| + kappa^2) b

for a point p at distance b from OT (p = r + R(theta) b, differentiated
twice).  ``segment_steps`` picks each segment's ds from its peak curvature
and curvature rate and the footprint's farthest point so that the error is
at most ``tol`` (1 cm by default): the pieces may miss at most ``tol`` of the
true swept area, and they never add more than ``tol`` either (a piece's
points are all on or between chords).  The bound holds point by point, so
each segment takes its own: straights one step (a translation's pieces are
exact), arcs two to three times the transitions' step; and their joints
(where a classical turn's curvature jumps) are samples.  For a trailed
implement's points the hitch's own bound (b = a) is added to the same bound
with the implement's heading rate, |d theta_t/ds| <= sqrt(1 + a^2 kappa^2) / L,
and its rate's rate in place of the path's curvature and curvature rate, and
its farthest point measured from the hitch (``chord_bounds``).  (The convex
hull of consecutive footprints is exact for a translation but overfills by a
first-order amount where a rectangle turns about a point near it: 13 cm at
ds = 0.27 m for a 16 m implement in the paper's U-turn, hence the edge
pieces.)  Building every piece is the costly
part: the boundary measures the lines that hold the swept area's boundary
instead (``outlines``), and ``pair_covers`` gives one conservative box per
group of steps (the box around its rectangles, grown by ``tol``) so that
only the steps whose cover is near a ring or past it are built as pieces.
"""

from dataclasses import dataclass
import math

import numpy as np
import shapely

from headland_turns.core.steering import PAPER_LTR, Vehicle
from headland_turns.core.turn import Turn
from headland_turns.core.validation import require_non_negative, require_positive

#: Default bound on the swept area's error from sampling, m.
SWEEP_TOL = 0.01
#: Body overhangs past the axles and the tyres' width past the track, m: the
#: default body around the paper's small tractor (Vehicle()).
FRONT_OVERHANG, REAR_OVERHANG, TYRE_WIDTH = 0.6, 0.5, 0.4
#: Steps per cover in the boundary's first test.
COVER_GROUP = 4
#: At most this many samples per turn: a finer sampling would take seconds.
MAX_SAMPLES = 20_000
#: A trailed implement is on the next pass's line within these at the crop edge.
LATERAL_TOL, HEADING_TOL = 0.05, math.radians(0.5)
#: Edge pieces with less area than this (m^2) are an edge sliding along itself.
_SLIVER = 1e-10


@dataclass(frozen=True)
class Body:
    """The tractor's body: ``ahead`` and ``behind`` OT along the heading, ``width`` across, m."""

    ahead: float
    behind: float
    width: float

    def __post_init__(self):
        require_non_negative('body length ahead of the reference point', self.ahead)
        require_non_negative('body length behind the reference point', self.behind)
        require_positive('body width', self.width)
        if self.ahead + self.behind <= 0.0:
            raise ValueError('the body needs a length > 0: ahead + behind of the '
                             f'reference point, got {self.ahead!r} + {self.behind!r} m')


@dataclass(frozen=True)
class Mounted:
    """A rigid implement: ``width`` across, ``depth`` along, its centre ``offset`` behind OT, m."""

    width: float
    offset: float
    depth: float = 1.0

    def __post_init__(self):
        require_positive('implement width', self.width)
        require_positive('implement depth', self.depth)
        _require_real('implement offset', self.offset)


@dataclass(frozen=True)
class Trailed:
    """
    A trailed implement, m: ``width`` across, ``depth`` along, centred on its axle.

    ``hitch`` is how far the hitch point is behind the tractor's rear axle
    and ``drawbar`` the length L from the hitch to the implement's axle.
    """

    width: float
    drawbar: float
    hitch: float = 0.5
    depth: float = 1.0

    def __post_init__(self):
        require_positive('implement width', self.width)
        require_positive('drawbar length', self.drawbar)
        require_non_negative('hitch distance behind the rear axle', self.hitch)
        require_positive('implement depth', self.depth)


@dataclass(frozen=True)
class Machine:
    """The footprint: the body, an implement or None, and the rear axle's distance behind OT, m."""

    body: Body
    implement: Mounted | Trailed | None = None
    rear_axle: float = PAPER_LTR

    def __post_init__(self):
        if not isinstance(self.body, Body):
            raise ValueError(f'body must be a Body, got {self.body!r}')
        if self.implement is not None and not isinstance(self.implement, (Mounted, Trailed)):
            raise ValueError(f'implement must be Mounted, Trailed or None, got '
                             f'{self.implement!r}')
        require_non_negative('rear axle distance behind the reference point', self.rear_axle)

    @property
    def trailed(self) -> bool:
        """Tell whether the implement is trailed."""
        return isinstance(self.implement, Trailed)

    @property
    def hitch_offset(self) -> float:
        """Return a, the trailed implement's hitch distance behind OT, m."""
        if not isinstance(self.implement, Trailed):
            raise ValueError('only a trailed implement has a hitch')
        return self.rear_axle + self.implement.hitch


def _require_real(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f'{name} must be a finite real number, m, got {value!r}')


def default_body(vehicle: Vehicle | None = None) -> Body:
    """
    Return a body around ``vehicle``'s axles (default the paper's), m.

    FRONT_OVERHANG past the front axle, REAR_OVERHANG past the rear axle, and
    the wider track plus TYRE_WIDTH across: 1.25 m ahead, 1.3 m behind and
    2.05 m wide for the paper's machine.
    """
    v = Vehicle() if vehicle is None else vehicle
    return Body(v.ltf + FRONT_OVERHANG, _rear_axle(v) + REAR_OVERHANG,
                max(v.btf, v.btr) + TYRE_WIDTH)


def _rear_axle(vehicle: Vehicle) -> float:
    # Vehicle fills LTR in on construction; None only before that.
    return 0.0 if vehicle.ltr is None else float(vehicle.ltr)


def machine_for(vehicle: Vehicle | None = None, implement=None,
                body: Body | None = None) -> Machine:
    """Return the footprint of ``vehicle`` (default the paper's), ``implement`` and ``body``."""
    v = Vehicle() if vehicle is None else vehicle
    return Machine(default_body(v) if body is None else body, implement, _rear_axle(v))


# --- rectangles and their sweeps ---------------------------------------------------

def rectangle_corners(x, y, heading, behind: float, width: float, depth: float) -> np.ndarray:
    """
    Return the corners, shape (n, 4, 2), of a rectangle on each pose.

    The rectangle is ``width`` across and ``depth`` along the heading, its
    centre ``behind`` metres behind the pose along the heading; corners go
    front-left, rear-left, rear-right, front-right (counter-clockwise).
    """
    heading = np.asarray(heading)
    return _corners_on(x, y, np.cos(heading), np.sin(heading), behind, width, depth)


def _corners_on(x, y, c, s, behind: float, width: float, depth: float) -> np.ndarray:
    """``rectangle_corners`` given the heading's cosine ``c`` and sine ``s``."""
    along = np.array([0.5, -0.5, -0.5, 0.5]) * depth - behind
    across = np.array([0.5, 0.5, -0.5, -0.5]) * width
    # Local (along, across) rotated by the heading: (c a - s b, s a + c b).
    local = np.array((np.concatenate((along, across)), np.concatenate((-across, along))))
    out = np.stack((c, s), axis=-1) @ local
    out = out.reshape(-1, 2, 4).transpose(0, 2, 1)
    out[..., 0] += np.asarray(x)[:, None]
    out[..., 1] += np.asarray(y)[:, None]
    return out


def polygons(rings: np.ndarray) -> np.ndarray:
    """
    Return shapely polygons of rings with the same number of vertices, shape (k, m, 2).

    One ``from_ragged_array`` call over the closed rings: about four times
    faster than ``shapely.polygons`` for the small polygons of a sweep.
    """
    k, m = rings.shape[:2]
    if k == 0:
        return np.empty(0, dtype=object)
    closed = np.concatenate((rings, rings[:, :1]), axis=1).reshape(-1, 2)
    return shapely.from_ragged_array(shapely.GeometryType.POLYGON, closed,
                                     (np.arange(0, k * (m + 1) + 1, m + 1), np.arange(k + 1)))


def _cross(a, b):
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def _crossing(p, p2, q, q2):
    """Return (mask, point) where the segments p-p2 and q-q2 cross properly."""
    r, d = p2 - p, q2 - q
    den = _cross(r, d)
    safe = np.where(den == 0.0, 1.0, den)
    t = _cross(q - p, d) / safe
    u = _cross(q - p, r) / safe
    mask = (den != 0.0) & (t > 0.0) & (t < 1.0) & (u > 0.0) & (u < 1.0)
    return mask, p + t[..., None] * r


def _edge_pieces(a: np.ndarray, b: np.ndarray):
    """
    Return (quadrilaterals (m, 4, 2), triangles (k, 3, 2)) the edges sweep from ``a`` to ``b``.

    ``a`` and ``b`` (p, 4, 2) are the rectangle's corners at the start and
    the end of p sampling steps.  Edge j joins corners j and j+1 and sweeps
    the quadrilateral v0 v1 v2 v3 = A_j A_j+1 B_j+1 B_j.  If two opposite
    sides of it cross at X it is a bow tie (the edge turned about X: sides
    v0v1 and v2v3; or its ends' chords cross: v1v2 and v3v0), and it is the
    two triangles meeting at X.  Slivers of no area (an edge sliding along
    itself) are dropped: the rectangles at the samples cover them.
    """
    nxt = [1, 2, 3, 0]
    quads = np.stack((a, a[:, nxt], b[:, nxt], b), axis=2).reshape(-1, 4, 2)
    v0, v1, v2, v3 = (quads[:, k] for k in range(4))
    turned, x = _crossing(v0, v1, v3, v2)
    chords, y = _crossing(v1, v2, v0, v3)
    plain = ~(turned | chords)
    q = quads[plain]
    area = 0.5 * np.abs(_cross(q[:, 2] - q[:, 0], q[:, 3] - q[:, 1]))
    tri = np.concatenate([
        np.stack((v0[turned], x[turned], v3[turned]), axis=1),
        np.stack((x[turned], v1[turned], v2[turned]), axis=1),
        np.stack((v0[chords], v1[chords], y[chords]), axis=1),
        np.stack((y[chords], v2[chords], v3[chords]), axis=1)])
    tri_area = 0.5 * np.abs(_cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]))
    return q[area > _SLIVER], tri[tri_area > _SLIVER]


def pair_pieces(corners: np.ndarray, pairs=None) -> np.ndarray:
    """
    Return the polygons whose union is the area a rectangle sweeps over some steps.

    ``corners`` (n, 4, 2) are its corners at consecutive samples and
    ``pairs`` the steps i (from sample i to i + 1; default all).  The result
    is a numpy array of shapely polygons: the rectangle at both ends of every
    step, then the quadrilaterals and triangles its edges sweep (module
    docstring).
    """
    pairs = np.arange(len(corners) - 1) if pairs is None else np.asarray(pairs, dtype=int)
    rects = corners[np.union1d(pairs, pairs + 1)] if len(corners) > 1 else corners
    quads, tris = _edge_pieces(corners[pairs], corners[pairs + 1])
    return np.concatenate((polygons(rects), polygons(quads), polygons(tris)))


def pair_covers(corners: np.ndarray, tol: float, starts=None, group: int = 1) -> np.ndarray:
    """
    Return covers (k, 4, 2): one rectangle around the area swept over some steps.

    Cover j holds the steps starts[j] .. starts[j] + group - 1 (default: every
    ``group``-th step from 0): the box, in the axes of the rectangle at
    sample i = starts[j], around its corners at samples i .. i + group, grown
    by tol on every side.  Every point's path bows at most tol from its
    chords, and a step's chords lie in the convex hull of the rectangle at
    both its ends, so those steps' swept area is inside: a cheap,
    conservative test (``boundary``) before the exact pieces, as tight as the
    swept area itself for a straight step.
    """
    n = len(corners)
    starts = (np.arange(0, n - 1, group) if starts is None
              else np.asarray(starts, dtype=int))
    a = corners[starts]
    pts = corners[np.minimum(starts[:, None] + np.arange(group + 1), n - 1)].reshape(
        len(starts), 4 * (group + 1), 2)
    u = a[:, 0] - a[:, 1]
    v = a[:, 0] - a[:, 3]
    u = u / np.sqrt((u * u).sum(axis=-1))[:, None]
    v = v / np.sqrt((v * v).sum(axis=-1))[:, None]
    pu = pts[..., 0] * u[:, None, 0] + pts[..., 1] * u[:, None, 1]
    pv = pts[..., 0] * v[:, None, 0] + pts[..., 1] * v[:, None, 1]
    lo_u, hi_u = pu.min(axis=1) - tol, pu.max(axis=1) + tol
    lo_v, hi_v = pv.min(axis=1) - tol, pv.max(axis=1) + tol
    cu = np.stack((hi_u, lo_u, lo_u, hi_u), axis=1)[..., None]
    cv = np.stack((hi_v, hi_v, lo_v, lo_v), axis=1)[..., None]
    return cu * u[:, None] + cv * v[:, None]


def outline(corners: np.ndarray) -> shapely.MultiLineString:
    """
    Return lines holding the boundary of a rectangle's swept area.

    The boundary of the union of ``pair_pieces`` lies on the rectangles'
    edges at the samples and on the chords of its corners' paths (every
    piece's side is one or the other, a bow tie's halves included), and all
    of these lie in the swept area: so the swept area's distance to any
    geometry outside it is the distance to these lines, one GEOS call
    instead of a union.  Four lines: one goes round the rectangle at every
    sample in turn, joining them by the first corner's chords, and the other
    three are the other corners' paths.
    """
    return outlines([corners])[0]


def outlines(parts, lean=()) -> np.ndarray:
    """
    Return ``outline`` of each rectangle's corners in ``parts`` (all sampled alike), one array.

    Every part's lines are made in one ``from_ragged_array`` call, the
    multi-lines directly from the coordinates (a third of the time of
    making lines and then gathering them): making geometries costs per
    geometry, and GEOS indexes a long line's segments in short runs anyway.
    The parts whose indices are in ``lean`` take ``_lean_lines`` instead of
    ``_round_lines``: the same swept area's boundary without the front and
    rear edges inside it.
    """
    lines = [_lean_lines(corners) if i in lean else _round_lines(corners)
             for i, corners in enumerate(parts)]
    sizes = np.concatenate([size for _, size in lines])
    return shapely.from_ragged_array(
        shapely.GeometryType.MULTILINESTRING, np.concatenate([xy for xy, _ in lines]),
        (np.concatenate(([0], np.cumsum(sizes))), np.cumsum([0] + [len(s) for _, s in lines])))


def _round_lines(corners: np.ndarray) -> tuple:
    """
    Return (coordinates, points per line) of a rectangle's swept area's ``outline``.

    Four lines: one goes round the rectangle at every sample in turn,
    joining them by the first corner's chords, and the other three are the
    other corners' paths.
    """
    n = len(corners)
    rounds = np.concatenate((corners, corners[:, :1]), axis=1).reshape(5 * n, 2)
    paths = corners[:, 1:].transpose(1, 0, 2).reshape(3 * n, 2)
    return np.concatenate((rounds, paths)), np.array([5 * n, n, n, n])


def _lean_lines(corners: np.ndarray) -> tuple:
    """
    Return (coordinates, points per line) of ``outline`` without its buried front and rear edges.

    The lines: the four corners' paths; each side edge (corners 0-1, 2-3)
    at every sample, joined by its ends' chords (a zigzag); and each front
    and rear edge that is not buried (``_buried_edges``) on its own.  Those
    edges are as long as the implement is wide, and every run of
    ``_round_lines`` holds one, so its box reaches the fence on both sides
    of the swept area and GEOS's nearest-line search compares it with all
    that fence: without them the search takes a third less time along a
    fence that follows the swept area.
    """
    n = len(corners)
    ends = corners[:, [3, 0, 1, 2]].reshape(n, 2, 2, 2)    # sample, front/rear, start/stop
    edges = ends[~_buried_edges(ends.transpose(1, 2, 3, 0)).T]
    paths = corners.transpose(1, 0, 2).reshape(4 * n, 2)
    # Side edges (sample, side, end): every other sample run backwards.
    zigzag = corners.reshape(n, 2, 2, 2).copy()
    zigzag[1::2] = zigzag[1::2, :, ::-1]
    sides = zigzag.transpose(1, 0, 2, 3).reshape(4 * n, 2)
    return (np.concatenate((paths, sides, edges.reshape(-1, 2))),
            np.concatenate(([n] * 4 + [2 * n] * 2, np.full(len(edges), 2))).astype(int))


def _buried_edges(ends: np.ndarray) -> np.ndarray:
    """
    Tell which edges lie inside the swept area but for their end points, (e, n).

    ``ends`` (e, 2, 2, n): edge, its start and stop, x/y, sample; each edge
    runs counter-clockwise round its rectangle, which lies on its left.  If
    at the sample before or after both ends of the same edge are strictly
    on its right, the piece the edge sweeps over that step (a
    quadrilateral, or the triangle of a bow tie whose side it is) covers
    its right side: every point of it but its ends, which the corners'
    paths hold, is inside the swept area and none is on its boundary.  (A
    piece dropped as a sliver, ``_SLIVER``, is at most _SLIVER / the edge's
    length thick.)  Edges that turn about a point of themselves or slide
    along their line are kept.
    """
    x0, y0, x1, y1 = ends[:, 0, 0], ends[:, 0, 1], ends[:, 1, 0], ends[:, 1, 1]
    # The edge's normal to its right, (dy, -dx), and its level along it.
    nx, ny = y1 - y0, x0 - x1
    level = nx * x0 + ny * y0

    def beyond(i, j):
        """Tell whether both ends of the edge at samples ``j`` are right of it at ``i``."""
        return ((nx[:, i] * x0[:, j] + ny[:, i] * y0[:, j] > level[:, i])
                & (nx[:, i] * x1[:, j] + ny[:, i] * y1[:, j] > level[:, i]))
    out = np.zeros(nx.shape, dtype=bool)
    out[:, :-1] = beyond(slice(0, -1), slice(1, None))
    out[:, 1:] |= beyond(slice(1, None), slice(0, -1))
    return out


# --- the trailer ---------------------------------------------------------------------

def trailer(hx, hy, heading0: float, drawbar: float):
    """
    Return the implement's axle x, y and heading (arrays) behind hitch positions ``hx, hy``.

    The implement starts aligned at ``heading0`` (behind the hitch) and is
    dragged along the chords between consecutive hitch positions: after a
    chord of length c in direction beta its angle to the chord,
    psi = beta - theta_t, is 2 atan(tan(psi/2) exp(-c/L)) (the tractrix).
    A sequential recurrence, so plain floats in one loop.
    """
    length = require_positive('drawbar length', drawbar)
    hx, hy = np.asarray(hx, dtype=float), np.asarray(hy, dtype=float)
    th = _dragged_heading(hx, hy, heading0, length)
    return hx - length * np.cos(th), hy - length * np.sin(th), th


def _dragged_heading(hx: np.ndarray, hy: np.ndarray, heading0: float, length: float):
    """Return the heading (unwrapped) of an axle ``length`` behind hitch positions, ``trailer``."""
    dx, dy = np.diff(hx), np.diff(hy)
    betas = np.arctan2(dy, dx).tolist()
    decay = np.exp(-np.hypot(dx, dy) / length).tolist()
    theta = float(heading0)
    out = [theta]
    pi, two_pi = math.pi, 2.0 * math.pi
    for beta, k in zip(betas, decay):
        psi = (beta - theta + pi) % two_pi - pi
        theta = beta - 2.0 * math.atan(math.tan(0.5 * psi) * k)
        out.append(theta)
    return np.unwrap(np.array(out))


def run_in_length(psi: float, drawbar: float, lateral_tol: float = LATERAL_TOL,
                  heading_tol: float = HEADING_TOL) -> float:
    """
    Return the straight the hitch must drive for the implement to settle, m.

    On a straight with the hitch on the tractor's line, psi (the tractor's
    heading minus the implement's) obeys d psi/ds = -sin(psi)/L, so
    tan(psi/2) = tan(psi_0/2) exp(-s/L): the implement's heading error psi
    and its axle's lateral offset L sin(psi) decay with length constant L.
    Both are within tolerance once |psi| <= psi_tol = min(heading_tol,
    asin(lateral_tol / L)), after

        s = L ln(tan(|psi_0|/2) / tan(psi_tol/2))   (0 if already within).
    """
    length = require_positive('drawbar length', drawbar)
    tol = heading_tol if lateral_tol >= length else min(heading_tol,
                                                        math.asin(lateral_tol / length))
    if abs(psi) <= tol:
        return 0.0
    return length * math.log(math.tan(0.5 * abs(psi)) / math.tan(0.5 * tol))


# --- the sweep along a turn ------------------------------------------------------------

@dataclass(frozen=True)
class PathSamples:
    """OT's poses at the samples: arc length ``s``, ``x``, ``y``, ``heading`` (arrays)."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray


@dataclass(frozen=True)
class Sweep:
    """
    What the machine sweeps along a turn.

    ``body_corners`` and ``implement_corners`` (n, 4, 2) are the rectangles
    at the samples (the latter empty without an implement); ``path`` the
    samples; ``step`` the smallest sampling step (segments where the
    footprint moves less are sampled further apart) and ``tol`` the
    chord-error bound the sampling keeps, m; ``trailer_heading`` the implement's
    heading at the samples
    (trailed only, else None) and ``peak_hitch_angle`` the largest
    |theta - theta_t| there, rad.  ``pieces`` and ``pair_pieces`` give the
    polygons whose union is each swept area.
    """

    body_corners: np.ndarray
    implement_corners: np.ndarray
    path: PathSamples
    step: float
    tol: float
    trailer_heading: np.ndarray | None = None
    peak_hitch_angle: float = 0.0

    @property
    def parts(self) -> tuple:
        """Return (name, corners) of every rigid part: the body, then any implement."""
        out: list = [('body', self.body_corners)]
        if len(self.implement_corners):
            out.append(('implement', self.implement_corners))
        return tuple(out)

    def pieces(self, part: str | None = None) -> np.ndarray:
        """Return the polygons of one part's swept area (default: every part's)."""
        return np.concatenate([pair_pieces(c) for name, c in self.parts
                               if part is None or name == part])

    def outlines(self) -> np.ndarray:
        """
        Return ``outlines`` of every part, a trailed implement's without its buried edges.

        A trailed implement is sampled for the trailer's chord bound, about
        twice as densely as a rigid part, and is wide: most of its front and
        rear edges are buried, and leaving them out takes a quarter to a
        third off the boundary's GEOS search where the fence follows the
        swept area (bench_footprint).  For the body and a mounted implement
        the test costs about what it saves, and a wide one turning about a
        point of itself keeps most of its edges.
        """
        parts = [corners for _, corners in self.parts]
        return outlines(parts, (1,) if self.trailer_heading is not None else ())


def reach(machine: Machine) -> float:
    """Return the distance from OT (trailed: the hitch) of the footprint's farthest point, m."""
    out = _rigid_reach(machine)
    imp = machine.implement
    if isinstance(imp, Trailed):
        out = max(out, machine.hitch_offset,
                  math.hypot(imp.drawbar + 0.5 * imp.depth, 0.5 * imp.width))
    return out


def _rigid_reach(machine: Machine) -> float:
    """Return the distance from OT of the farthest point of the parts rigid on the tractor, m."""
    b = machine.body
    out = math.hypot(max(b.ahead, b.behind), 0.5 * b.width)
    imp = machine.implement
    if isinstance(imp, Mounted):
        out = max(out, math.hypot(abs(imp.offset) + 0.5 * imp.depth, 0.5 * imp.width))
    return out


def chord_bounds(kappa, sigma, machine: Machine) -> np.ndarray:
    """
    Return the bound on |p''| of every footprint point where OT's |kappa|, |dkappa/ds| <= these.

    ``kappa`` and ``sigma`` are arrays (one pair per stretch of path, 1/m
    and 1/m^2).  A point rigid on the tractor at b from OT: kappa + (sigma
    + kappa^2) b.  A trailed implement's point, b_t from the hitch (a behind
    OT): the hitch's own kappa + (sigma + kappa^2) a plus (sigma_t + k_t^2)
    b_t, with k_t = sqrt(1 + a^2 kappa^2) / L and sigma_t = (a sigma +
    sqrt(1 + a^2 kappa^2)(kappa + k_t)) / L its heading's rate and rate's
    rate: the hitch moves and the implement turns about it, so the two add.
    (d theta_t/ds = (sin psi - a kappa cos psi) / L differentiated is
    ((cos psi + a kappa sin psi) psi' - a kappa' cos psi) / L; the factor of
    psi' is at most sqrt(1 + a^2 kappa^2) by Cauchy-Schwarz, and |psi'| =
    |kappa - d theta_t/ds| <= kappa + k_t.)
    """
    kappa, sigma = np.abs(np.asarray(kappa, float)), np.abs(np.asarray(sigma, float))
    bound = kappa + (sigma + kappa * kappa) * _rigid_reach(machine)
    imp = machine.implement
    if isinstance(imp, Trailed):
        a, length = machine.hitch_offset, imp.drawbar
        b_t = math.hypot(length + 0.5 * imp.depth, 0.5 * imp.width)
        k_t = np.sqrt(1.0 + (a * kappa) ** 2) / length
        sigma_t = a * sigma / length + k_t * (kappa + k_t)
        bound = np.maximum(bound, kappa + (sigma + kappa * kappa) * a
                           + (sigma_t + k_t * k_t) * b_t)
    return bound


def _steps_for(bound, tol: float) -> np.ndarray:
    """Return the step sqrt(8 tol / bound) (inf where the bound is 0), m."""
    bound = np.asarray(bound, float)
    return np.where(bound > 0.0, np.sqrt(8.0 * tol / np.where(bound > 0.0, bound, 1.0)),
                    math.inf)


def segment_steps(turn: Turn, machine: Machine, tol: float = SWEEP_TOL) -> tuple:
    """
    Return (a step per segment, the run-on's step) that keep the chord error <= ``tol``, m.

    Each segment is sampled by its own peak curvature and curvature rate
    (``chord_bounds``): the bound on |p''| holds point by point, so a
    segment's samples only need the bound over that segment, and a turn's
    long arcs (no curvature rate) take steps two to three times longer than
    its transitions.  The run-on (trailed only) is straight for OT.
    """
    tol = require_positive('swept-area tolerance', tol)
    segs = turn.segments
    kappa = [max(abs(s.k1), abs(s.k2)) for s in segs]
    sigma = [abs(s.k2 - s.k1) * math.pi / (2.0 * s.length) if s.is_transition else 0.0
             for s in segs]
    steps = _steps_for(chord_bounds(kappa + [0.0], sigma + [0.0], machine), tol)
    return steps[:-1], float(steps[-1])


def sampling_step(turn: Turn, machine: Machine, tol: float = SWEEP_TOL) -> float:
    """
    Return the smallest of ``segment_steps``: one step that keeps the chord error <= ``tol``, m.

    ds = sqrt(8 tol / (kappa + (sigma + kappa^2) b)) with kappa and sigma a
    segment's peak curvature and curvature rate and b the footprint's reach
    (a trailed implement: ``chord_bounds``), the smallest over the segments
    (and a trailed implement's run-on).
    """
    steps, run_on = segment_steps(turn, machine, tol)
    return float(min(steps.min(), run_on if machine.trailed else math.inf))


def sample_path(turn: Turn, step, run_on: float = 0.0,
                run_on_step: float | None = None) -> PathSamples:
    """
    Sample OT along ``turn`` at most ``step`` apart, every joint included.

    ``step`` is one step or one per segment (``segment_steps``); ``run_on``
    (m) continues straight on along the next pass past the end, for a
    trailed implement still following the tractor, at most ``run_on_step``
    apart (default the smallest ``step``).
    """
    starts = turn.segment_starts
    total = turn.length + run_on
    steps = np.broadcast_to(np.asarray(step, dtype=float), (len(starts) - 1,))
    lengths = np.diff(starts)
    finite = np.isfinite(steps)
    n = np.ones(len(steps), dtype=int)
    n[finite] = np.maximum(1, np.ceil(lengths[finite] / steps[finite])).astype(int)
    run_step = float(steps.min()) if run_on_step is None else run_on_step
    n_run = (max(1, math.ceil(run_on / run_step)) if math.isfinite(run_step) else 1
             ) if run_on > 0.0 else 0
    if n.sum() + n_run > MAX_SAMPLES:
        raise ValueError(f'sweeping the {total:.6g} m turn every {steps.min():.3g} m needs '
                         f'{n.sum() + n_run:,} samples, over {MAX_SAMPLES:,}; give a larger '
                         'swept-area tolerance')
    # Sample k of segment j: its start plus k / n_j of its length.
    seg = np.repeat(np.arange(len(n)), n)
    k = np.arange(n.sum()) - np.repeat(np.cumsum(n) - n, n)
    s = np.append(starts[seg] + k / n[seg] * lengths[seg], starts[-1])
    smp = turn.at_s(s)
    s, x, y, heading = smp.s, smp.x, smp.y, smp.heading
    if n_run:
        ds = np.arange(1, n_run + 1) * (run_on / n_run)
        xe, ye, he = turn.end_pose
        s = np.concatenate((s, turn.length + ds))
        x = np.concatenate((x, xe + ds * math.cos(he)))
        y = np.concatenate((y, ye + ds * math.sin(he)))
        heading = np.concatenate((heading, np.full(n_run, he)))
    return PathSamples(s, x, y, heading)


def trailer_run_on(machine: Machine) -> float:
    """Return how far OT drives on past the turn's end until a trailed axle is there, m."""
    if not isinstance(machine.implement, Trailed):
        return 0.0
    return machine.hitch_offset + machine.implement.drawbar


def _trailer_on(path: PathSamples, machine: Machine):
    """Return the trailed implement's axle x, y and heading along ``path``."""
    imp = machine.implement
    assert isinstance(imp, Trailed), 'only a trailed implement follows a hitch'
    return trailer(*_hitch_on(path, machine), float(path.heading[0]), imp.drawbar)


def _hitch_on(path: PathSamples, machine: Machine) -> tuple[np.ndarray, np.ndarray]:
    """Return the hitch point's x, y along ``path`` (hitch_offset behind OT), m."""
    a = machine.hitch_offset
    return path.x - a * np.cos(path.heading), path.y - a * np.sin(path.heading)


def _trailed_path(turn: Turn, machine: Machine, tol: float) -> tuple:
    """
    Return (OT's samples, the implement's axle x, y and heading there, the smallest step).

    Curved segments take ``segment_steps``.  On a straight (and the run-on)
    OT and the hitch move straight, the tractrix is exact over any chord of
    it, and the implement's heading rate is |sin psi| / L and its rate's
    rate |sin psi cos psi| / L^2 with |psi| falling from where the straight
    begins: so each straight is first one step, the implement followed
    along every sample, and then the straight is cut into the steps the
    bound (k + k^2) b_t / L^2, k = min(1, |psi| at the step's start), allows
    (``_straight_fractions``; long where the implement has settled), OT and
    the implement placed on them in closed form.
    """
    imp = machine.implement
    assert isinstance(imp, Trailed), 'only a trailed implement follows a hitch'
    steps, _ = segment_steps(turn, machine, tol)
    straight = np.array([s.k1 == 0.0 and s.k2 == 0.0 for s in turn.segments])
    path = sample_path(turn, np.where(straight, math.inf, steps), trailer_run_on(machine),
                       math.inf)
    length = imp.drawbar
    hx, hy = _hitch_on(path, machine)
    th = _dragged_heading(hx, hy, float(path.heading[0]), length)
    curved = steps[~straight]
    ds = float(curved.min()) if len(curved) else math.inf
    b_t = math.hypot(length + 0.5 * imp.depth, 0.5 * imp.width)
    # The straights' steps (one each, and the run-on's), cut by the implement's settling.
    counts = np.ones(len(path.s) - 1, dtype=int)
    cuts = {}
    for j in _straight_steps(turn, path.s, straight):
        cuts[j], shortest = _straight_fractions(
            float(path.s[j + 1] - path.s[j]), abs(_wrap(float(path.heading[j] - th[j]))),
            length, b_t, tol)
        counts[j] = len(cuts[j])
        ds = min(ds, shortest)
    if not any(len(f) > 1 for f in cuts.values()):
        return path, (hx - length * np.cos(th), hy - length * np.sin(th), th), ds
    # Sample at fraction u of step i, then the last sample.
    i = np.repeat(np.arange(len(counts)), counts)
    u = np.zeros(len(i))
    first = np.cumsum(counts) - counts
    for j, f in cuts.items():
        u[first[j]:first[j] + len(f)] = f
    # OT's arc length and position and the hitch's, all interpolated in one go.
    v = np.stack((path.s, path.x, path.y, hx, hy))
    step = v[:, i + 1] - v[:, i]
    s, x, y, gx, gy = np.concatenate((v[:, i] + u * step, v[:, -1:]), axis=1)
    dx, dy = step[3], step[4]
    psi = np.angle(np.exp(1j * (np.arctan2(dy, dx) - th[i])))
    swing = psi - 2.0 * np.arctan(np.tan(0.5 * psi) * np.exp(-u * np.hypot(dx, dy) / length))
    heading = np.append(th[i] + np.where(u > 0.0, swing, 0.0), th[-1])
    out = PathSamples(s, x, y, np.append(path.heading[i], path.heading[-1]))
    return out, (gx - length * np.cos(heading), gy - length * np.sin(heading), heading), ds


def _straight_steps(turn: Turn, s: np.ndarray, straight: np.ndarray) -> list:
    """Return the steps i (sample i to i + 1, arc lengths ``s``) on a straight or the run-on."""
    seg = np.searchsorted(turn.segment_starts, s[:-1], side='right') - 1
    flat = np.append(straight, True)[np.minimum(seg, len(straight))] & (np.diff(s) > 0.0)
    return np.flatnonzero(flat).tolist()


def _wrap(angle: float) -> float:
    """Return ``angle`` wrapped into [-pi, pi), rad."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _straight_fractions(run: float, psi: float, drawbar: float, reach_t: float,
                        tol: float) -> tuple:
    """
    Return (fractions of a straight ``run`` m where samples go, the step at its start), m.

    The implement's angle to the straight falls as tan(|psi|/2) exp(-s/L)
    from ``psi`` at its start; each step is the longest the chord bound
    (k + k^2) b_t / L^2 allows with k = min(1, the angle at the step's start),
    so the first is the shortest the bound asks for.
    """
    out, at, first = [0.0], 0.0, None
    half = math.tan(0.5 * min(psi, math.pi - 1e-12))
    while True:
        k = min(1.0, 2.0 * math.atan(half * math.exp(-at / drawbar)))
        bound = (k + k * k) * reach_t / drawbar ** 2
        step = math.sqrt(8.0 * tol / bound) if bound > 0.0 else math.inf
        first = step if first is None else first
        if at + step >= run:
            return np.array(out) / run, first
        at += step
        out.append(at)


def trailer_end_angle(turn: Turn, machine: Machine, tol: float = SWEEP_TOL) -> float:
    """Return psi = theta - theta_t where ``turn`` ends, for a trailed implement, rad."""
    path = sample_path(turn, sampling_step(turn, machine, tol))
    return float(path.heading[-1] - _trailer_on(path, machine)[2][-1])


def sweep(turn: Turn, machine: Machine, tol: float = SWEEP_TOL,
          step: float | None = None) -> Sweep:
    """
    Return what ``machine`` sweeps along ``turn`` (the turn frame).

    ``step`` overrides the sampling (one step everywhere; tests use a finer
    one); by default each segment takes its own ``segment_steps(turn,
    machine, tol)``.  A trailed implement starts aligned behind the tractor
    and is followed until its axle reaches the turn's end line (OT drives
    ``trailer_run_on`` further on the next pass).
    """
    tol = require_positive('swept-area tolerance', tol)
    run_on = trailer_run_on(machine)
    trailed = None
    if step is None and isinstance(machine.implement, Trailed):
        path, trailed, ds = _trailed_path(turn, machine, tol)
    elif step is None:
        steps, _ = segment_steps(turn, machine, tol)
        ds = float(steps.min())
        path = sample_path(turn, steps)
    else:
        ds = require_positive('step', step)
        path = sample_path(turn, ds, run_on)
    b = machine.body
    c, s = np.cos(path.heading), np.sin(path.heading)
    body = _corners_on(path.x, path.y, c, s, 0.5 * (b.behind - b.ahead), b.width,
                       b.ahead + b.behind)
    imp = machine.implement
    trailer_heading, hitch_angle = None, 0.0
    if isinstance(imp, Mounted):
        corners = _corners_on(path.x, path.y, c, s, imp.offset, imp.width, imp.depth)
    elif isinstance(imp, Trailed):
        ax, ay, trailer_heading = _trailer_on(path, machine) if trailed is None else trailed
        corners = rectangle_corners(ax, ay, trailer_heading, 0.0, imp.width, imp.depth)
        hitch_angle = float(np.max(np.abs(path.heading - trailer_heading)))
    else:
        corners = np.empty((0, 4, 2))
    return Sweep(body, corners, path, ds, tol, trailer_heading, hitch_angle)
