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
The field's boundary: where the machine may go, and how far it keeps from its edge.

A ``Boundary`` is a polygon in the turn frame (pass end at the origin,
heading +x): its exterior ring the field's edge (fence, ditch), its holes the
obstacles inside (poles, ponds, trees), and a clearance ``margin`` every
swept area must keep from them.  It is validated once and its geometries are
prepared once, so that checking a turn's swept pieces (``footprint``) is a
few vectorised shapely calls, made once per sweep and shared by ``fits``
and ``clearance`` (``_assess``):

- the distance from the rings to the lines that hold every part's swept
  area's boundary (``Sweep.outlines``): one ``shortest_line`` from the
  rings' prepared edge index to all parts at once.  It is the swept area's
  clearance when the swept area is inside, and it is inside when that
  distance is > 0, one of its points is inside the polygon and no ring lies
  wholly inside it (only a ring whose bounding box is inside the swept area's
  can be; one vertex of each such ring is tested against the swept area: the
  covers of groups of steps, ``footprint.pair_covers``, then the exact
  pieces, ``footprint.pair_pieces``, of a cover that holds one);
- ``fits``: every part inside, its clearance at least the margin;
- ``clearance``: the signed distance of a turn's swept areas to the
  boundary and its worst point.  Inside, the distance above.  Outside,
  minus how far the swept area reaches past the boundary: the covers, then
  the exact pieces of the steps whose cover is not inside the polygon; the
  largest distance to the polygon over the parts of the pieces outside it,
  taken at their vertices (densified every ``DENSIFY`` m) and at the centres
  of their largest inscribed circles (so that a pole swept over deep inside
  a piece counts its full depth).

``boundary_from_geojson`` reads a GeoJSON Polygon (RFC 7946, section 3.1.6)
given as parsed JSON, its coordinates in metres in the turn frame.
"""

from dataclasses import dataclass, field
import math

import numpy as np
import shapely

from headland_turns.core.footprint import (
    COVER_GROUP, pair_covers, pair_pieces, polygons, Sweep)
from headland_turns.core.validation import require_non_negative

#: Spacing of the points where an outside part's depth is measured, m.
DENSIFY = 0.05
#: Largest inscribed circles are found to this tolerance, m.
_INSCRIBED_TOL = 0.01


@dataclass(frozen=True)
class Clearance:
    """
    Signed clearance of a swept area from the boundary, m, and its worst point.

    ``distance`` >= 0 is the gap to the nearest ring (``x``, ``y`` the
    swept area's point nearest to it); < 0 means the swept area reaches
    -distance past the boundary, deepest at (``x``, ``y``).
    """

    distance: float
    x: float
    y: float


@dataclass(frozen=True)
class Boundary:
    """
    The field polygon (holes: obstacles) and the clearance ``margin``, m.

    Raises ValueError unless the polygon is a valid shapely Polygon with
    finite coordinates and the pass end (the origin) strictly inside it.
    """

    polygon: shapely.Polygon
    margin: float = 0.0
    _rings: shapely.Geometry = field(init=False, repr=False, compare=False)
    _field: shapely.Geometry = field(init=False, repr=False, compare=False)
    _ring_points: np.ndarray = field(init=False, repr=False, compare=False)
    _ring_boxes: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self):
        poly = self.polygon
        if not isinstance(poly, shapely.Polygon) or poly.is_empty:
            raise ValueError(f'the field boundary must be a non-empty Polygon, got {poly!r}')
        if not np.isfinite(shapely.get_coordinates(poly)).all():
            raise ValueError('the field boundary has a coordinate that is not finite')
        if not poly.is_valid:
            raise ValueError(f'the field boundary is not a valid polygon: '
                             f'{shapely.is_valid_reason(poly)}')
        if not poly.contains(shapely.Point(0.0, 0.0)):
            raise ValueError('the pass end (0, 0) must be inside the field boundary (and '
                             'outside its obstacles); the boundary is in the turn frame: the '
                             'pass end at the origin, heading +x, the crop at x < 0')
        margin = require_non_negative('boundary clearance margin', self.margin)
        object.__setattr__(self, 'margin', margin)
        rings = poly.boundary
        # Prepared copies (an index of their edges) for the many tests per
        # turn; the caller's polygon is left as it was.
        whole = shapely.transform(poly, lambda xy: xy)
        for geometry in (rings, whole):
            shapely.prepare(geometry)
        object.__setattr__(self, '_rings', rings)
        object.__setattr__(self, '_field', whole)
        # One vertex of every ring: a ring the footprint passes wholly over
        # has this vertex inside the swept area (``_assess``).
        object.__setattr__(self, '_ring_points', np.array(
            [poly.exterior.coords[0]] + [hole.coords[0] for hole in poly.interiors]))
        # Each ring's bounding box (x0, y0, x1, y1): a ring wholly inside a
        # swept area has its box inside the swept area's (``_holds``).
        object.__setattr__(self, '_ring_boxes', shapely.bounds(
            [poly.exterior] + list(poly.interiors)).reshape(-1, 4))

    def fits(self, swept: Sweep) -> bool:
        """
        Tell whether every swept area keeps the margin inside the polygon (obstacles outside).

        Every part must be inside and its distance to the rings at least the
        margin (``_assess``: one exact measurement of every part, which the
        clearance report then reuses).
        """
        return all(a.inside and a.distance >= self.margin for a in self._assess(swept))

    def clearance(self, swept: Sweep, part: str | None = None) -> Clearance:
        """
        Return the signed clearance of every swept area, or of one part's (``Clearance``).

        A part inside the boundary takes the distance ``_assess`` measured
        (shared with ``fits``).  For a part that reaches outside, the pieces
        of the steps whose cover is not inside are measured for how far they
        reach past the boundary.
        """
        found = []
        for (name, corners), a in zip(swept.parts, self._assess(swept)):
            if part is not None and name != part:
                continue
            found.append(Clearance(a.distance, a.x, a.y) if a.inside else
                         self._outside(corners, swept.tol, a))
        return min(found, key=lambda c: c.distance)

    def _assess(self, swept: Sweep) -> tuple:
        """
        Return an ``_Assessed`` per part of ``swept``, measured once per sweep and boundary.

        The swept area S of a part is connected, its boundary lies on the
        lines of ``Sweep.outlines`` and those lines lie in S.  So the
        distance d from the rings to those lines (one prepared GEOS call for
        all parts) is S's distance to the rings unless a ring lies wholly
        inside S; and if d > 0, one point of S is inside the polygon and no
        ring has a vertex in S, then S is inside: a boundary of S outside
        the polygon would need a ring crossing S's boundary or lying inside
        S.  The vertex test is a bounding box, then the covers of groups of
        steps, then the exact pieces of the groups that hold a vertex.
        """
        cache = swept.__dict__.setdefault('_assessed', {})
        hit = cache.get(id(self))
        if hit is not None and hit[0] is self:
            return hit[1]
        parts = [corners for _, corners in swept.parts]
        lines = shapely.shortest_line(self._rings, swept.outlines())
        ends = shapely.get_coordinates(lines).reshape(-1, 2, 2)
        dist = shapely.length(lines)
        start = np.array([corners[0, 0] for corners in parts])
        inside = (dist > 0.0) & shapely.contains_xy(self._field, start[:, 0], start[:, 1])
        out = tuple(_Assessed(float(d), float(e[1, 0]), float(e[1, 1]), bool(
            ok and not _holds(corners, swept.tol, self._ring_points, self._ring_boxes)))
            for d, e, ok, corners in zip(dist, ends, inside, parts))
        cache[id(self)] = (self, out)
        return out

    def _outside(self, corners, tol, assessed) -> Clearance:
        """Return the clearance of a part not inside: how far its pieces reach past, or 0."""
        steps = _uncovered(corners, tol, self._field)
        if len(steps):
            pieces = pair_pieces(corners, steps)
            outside = pieces[~shapely.contains(self._field, pieces)]
            if len(outside):
                return self._depth(outside)
        # Nothing reaches past: the swept area touches a ring.
        return Clearance(assessed.distance, assessed.x, assessed.y)

    def _depth(self, outside) -> Clearance:
        """Return minus the deepest reach past the boundary of pieces that cross it."""
        beyond = shapely.difference(outside, self.polygon)
        try:
            merged = shapely.union_all(beyond)
        except shapely.errors.GEOSException:
            # GEOS's floating overlay can fail on many nearly coincident
            # slivers; snap rounding to 1e-9 m is robust and changes nothing here.
            merged = shapely.union_all(beyond, grid_size=1e-9)
        parts = shapely.get_parts(merged)
        parts = parts[~shapely.is_empty(parts) & (shapely.area(parts) > 0.0)]
        points = shapely.get_coordinates(shapely.segmentize(parts, DENSIFY))
        centres = shapely.get_point(shapely.maximum_inscribed_circle(parts, _INSCRIBED_TOL), 0)
        points = np.concatenate((points, shapely.get_coordinates(centres)))
        depth = shapely.distance(self._field, shapely.points(points))
        i = int(np.argmax(depth))
        return Clearance(-float(depth[i]), float(points[i, 0]), float(points[i, 1]))

    def free_depth(self) -> float:
        """Return how far the boundary leaves free ahead of the pass end along +x, m."""
        ray = shapely.LineString([(0.0, 0.0), (_far(self.polygon), 0.0)])
        hits = shapely.get_coordinates(shapely.intersection(ray, self._rings))
        return float(hits[:, 0].min()) if len(hits) else math.inf


@dataclass(frozen=True)
class _Assessed:
    """One part's distance to the rings, its nearest point and whether it is inside."""

    distance: float
    x: float
    y: float
    inside: bool


def _holds(corners, tol: float, points, boxes) -> bool:
    """
    Tell whether any of ``points`` (k, 2) is in the area the rectangle ``corners`` sweeps.

    Point i is a vertex of a ring whose bounding box is ``boxes[i]`` (x0,
    y0, x1, y1), and the question is whether that ring lies wholly inside
    the swept area: so a ring whose box is not inside the corners' bounding
    box grown by tol (which holds the swept area) is not, whatever its
    vertex (the field's own edge around the turn, always).  Each group of
    steps' cover (``footprint.pair_covers``, a convex box) holds its steps'
    swept area: only the steps of a cover that holds a point are built as
    pieces.
    """
    xs, ys = corners[..., 0], corners[..., 1]
    # Per coordinate: numpy's reductions over a short last axis are slow.
    x0, x1, y0, y1 = xs.min() - tol, xs.max() + tol, ys.min() - tol, ys.max() + tol
    points = points[(boxes[:, 0] >= x0) & (boxes[:, 1] >= y0) & (boxes[:, 2] <= x1)
                    & (boxes[:, 3] <= y1)]
    if not len(points):
        return False
    if len(corners) < 2:
        return bool(shapely.intersects_xy(polygons(corners[:1])[0], points[:, 0],
                                          points[:, 1]).any())
    covers = pair_covers(corners, tol, group=COVER_GROUP)
    edge = np.roll(covers, -1, axis=1) - covers
    rel = points[:, None, None, :] - covers[None]
    # Inside a counter-clockwise box: left of (or on) every edge.
    held = ((edge[None, ..., 0] * rel[..., 1] - edge[None, ..., 1] * rel[..., 0]) >= 0.0).all(
        axis=2).any(axis=0)
    if not held.any():
        return False
    pieces = pair_pieces(corners, _group_steps(np.flatnonzero(held), len(corners) - 1))
    return bool(shapely.intersects_xy(pieces[:, None], points[:, 0], points[:, 1]).any())


def _uncovered(corners, tol: float, target) -> np.ndarray:
    """
    Return the steps whose cover (``footprint.pair_covers``) is not inside ``target``.

    Covers of COVER_GROUP steps first, then single steps' only in the
    groups whose cover is not inside.
    """
    groups = pair_covers(corners, tol, group=COVER_GROUP)
    failed = np.flatnonzero(~shapely.contains(target, polygons(groups)))
    steps = _group_steps(failed, len(corners) - 1)
    if not len(steps):
        return steps
    return steps[~shapely.contains(target, polygons(pair_covers(corners, tol, steps)))]


def _group_steps(groups, n: int) -> np.ndarray:
    """Return the steps (< n) of COVER_GROUP-step groups."""
    steps = (np.asarray(groups, dtype=int)[:, None] * COVER_GROUP
             + np.arange(COVER_GROUP)).ravel()
    return steps[steps < n]


def _far(poly) -> float:
    x0, y0, x1, y1 = poly.bounds
    return 2.0 * (abs(x0) + abs(x1) + abs(y0) + abs(y1)) + 1.0


def _ring(name: str, positions) -> np.ndarray:
    """Return a GeoJSON linear ring as an (n, 2) array, validated."""
    if not isinstance(positions, list) or not positions:
        raise ValueError(f'{name} must be a list of positions [x, y], got {positions!r}')
    rows = []
    for i, p in enumerate(positions):
        if (not isinstance(p, list) or len(p) not in (2, 3) or any(
                isinstance(c, bool) or not isinstance(c, (int, float)) for c in p)):
            raise ValueError(f'{name}, position {i}: must be [x, y] in metres, got {p!r}')
        if not all(math.isfinite(c) for c in p):
            raise ValueError(f'{name}, position {i}: coordinates must be finite, got {p!r}')
        rows.append((float(p[0]), float(p[1])))
    xy = np.array(rows)
    if len(xy) < 4 or not np.array_equal(xy[0], xy[-1]):
        raise ValueError(f'{name} must be a closed ring: at least 4 positions, the last equal '
                         f'to the first (RFC 7946), got {len(xy)} positions'
                         + ('' if len(xy) < 2 or np.array_equal(xy[0], xy[-1]) else
                            f' from {rows[0]} to {rows[-1]}'))
    if len(np.unique(xy[:-1], axis=0)) < 3:
        raise ValueError(f'{name} needs at least 3 distinct points')
    return xy


def boundary_polygon_from_geojson(obj) -> shapely.Polygon:
    """
    Return the Polygon of a parsed GeoJSON Polygon, or of a Feature holding one.

    Rings are closed lists of [x, y] positions (metres; a third coordinate
    is ignored); the first is the field's edge, the others obstacles.
    Raises ValueError saying what is wrong.
    """
    if isinstance(obj, dict) and obj.get('type') == 'Feature':
        obj = obj.get('geometry')
    if isinstance(obj, dict) and obj.get('type') == 'FeatureCollection':
        feats = obj.get('features')
        if not isinstance(feats, list) or len(feats) != 1:
            raise ValueError('a FeatureCollection boundary must hold exactly one Feature, '
                             f'got {len(feats) if isinstance(feats, list) else feats!r}')
        return boundary_polygon_from_geojson(feats[0])
    if not isinstance(obj, dict) or obj.get('type') != 'Polygon':
        kind = obj.get('type') if isinstance(obj, dict) else type(obj).__name__
        raise ValueError(f"the field boundary must be a GeoJSON Polygon (or a Feature with "
                         f"one), got {kind!r}")
    rings = obj.get('coordinates')
    if not isinstance(rings, list) or not rings:
        raise ValueError('a GeoJSON Polygon needs "coordinates": a list of rings, the first '
                         'the exterior')
    outer = _ring('the boundary exterior ring', rings[0])
    holes = [_ring(f'obstacle ring {i}', r) for i, r in enumerate(rings[1:], 1)]
    return shapely.Polygon(outer, holes)


def boundary_from_geojson(obj, margin: float = 0.0) -> Boundary:
    """Return the validated ``Boundary`` of a parsed GeoJSON Polygon with ``margin``, m."""
    return Boundary(boundary_polygon_from_geojson(obj), margin)


def _xy(point) -> str:
    return f'({float(point[0]):.6g}, {float(point[1]):.6g})'


def split_rings(points) -> list:
    """
    Return the rings of a polygon given as one list of points, (N, 2) m, as (n, 2) arrays.

    The convention of ``field_boundary`` (a ``geometry_msgs/PolygonStamped``
    has no holes): the outer ring comes first; a ring is closed explicitly by
    repeating its first point, and the points after that closing point are
    the next ring (an obstacle, a hole), closed the same way (so no ring may
    pass through its first point before it closes).  Points whose first
    never repeats are one ring, closed implicitly (a plain polygon).
    The rings come back without their closing point.  Raises ValueError for
    a non-finite coordinate, a ring left open after the first, or a ring of
    fewer than 3 distinct points.
    """
    xy = np.asarray(points, dtype=float)
    if xy.ndim != 2 or xy.shape[1] != 2:
        raise ValueError(f'field boundary points must be (x, y) pairs, got shape {xy.shape}')
    bad = np.flatnonzero(~np.isfinite(xy).all(axis=1))
    if len(bad):
        raise ValueError(f'field boundary point {bad[0]} is not finite: {tuple(xy[bad[0]])}')
    rings: list = []
    start = 0
    while start < len(xy):
        again = np.flatnonzero((xy[start + 1:] == xy[start]).all(axis=1))
        if not len(again):
            if rings:
                raise ValueError(
                    f'field boundary ring {len(rings)} (points {start}..{len(xy) - 1}) is not '
                    f'closed: after the outer ring every ring must end by repeating its first '
                    f'point {_xy(xy[start])}')
            end = len(xy)
        else:
            end = start + 1 + int(again[0])
        ring = xy[start:end]
        if len(np.unique(ring, axis=0)) < 3:
            raise ValueError(f'field boundary ring {len(rings)} (points {start}..'
                             f'{min(end, len(xy) - 1)}) has {len(np.unique(ring, axis=0))} '
                             'distinct points; a ring needs at least 3 (and ends where its '
                             'first point repeats)')
        rings.append(ring)
        start = end + 1
    if not rings:
        raise ValueError('the field boundary has no points; it needs at least 3')
    return rings


def field_polygon_from_points(points) -> shapely.Polygon:
    """
    Return the field polygon of one list of points (``split_rings``): outer ring, then holes.

    Raises ValueError saying which ring is wrong: too few points, crossing
    itself, an obstacle not inside the outer ring, or obstacles that
    overlap (any other reason the polygon is not valid).
    """
    rings = split_rings(points)
    for i, ring in enumerate(rings):
        if not shapely.LinearRing(ring).is_simple:
            what = 'the outer ring' if i == 0 else 'an obstacle'
            raise ValueError(f'field boundary ring {i} ({what}, {len(ring)} points from '
                             f'{_xy(ring[0])}) crosses itself')
    outer = shapely.Polygon(rings[0])
    for i, ring in enumerate(rings[1:], 1):
        if not outer.contains(shapely.Polygon(ring)):
            raise ValueError(f'field boundary ring {i} (an obstacle, first point '
                             f'{_xy(ring[0])}) is not inside the outer ring')
    polygon = shapely.Polygon(rings[0], rings[1:])
    if not polygon.is_valid:
        raise ValueError(f'the field boundary is not a valid polygon (do obstacles overlap or '
                         f'touch?): {shapely.is_valid_reason(polygon)}')
    return polygon


def boundary_seen_from(pass_end, ring, margin: float = 0.0) -> Boundary:
    """
    Return the field boundary (a fixed frame) in ``pass_end``'s turn frame.

    ``pass_end`` is a ``frames.Pose2D`` in the same fixed frame; ``ring``
    is the field polygon (obstacles as holes, ``field_polygon_from_points``)
    or its outer edge alone ((N, 2) m, closed or not).  ValueError as for
    ``Boundary``.
    """
    if isinstance(ring, shapely.Polygon):
        def local(xy):
            x, y, _ = pass_end.to_local(xy[:, 0], xy[:, 1], 0.0)
            return np.column_stack((x, y))
        return Boundary(shapely.transform(ring, local), margin)
    ring = np.asarray(ring, dtype=float)
    if ring.ndim != 2 or ring.shape[1] != 2 or len(ring) < 3:
        raise ValueError(f'a field boundary needs at least 3 points (x, y), got {len(ring)}')
    x, y, _ = pass_end.to_local(ring[:, 0], ring[:, 1], 0.0)
    return Boundary(shapely.Polygon(np.column_stack((x, y))), margin)
