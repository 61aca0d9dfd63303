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
Swaths parallel to an AB line, clipped to the headland-shrunk boundary (pipeline step 2).

The worked area is the field shrunk by the headland width h (``shapely``
``buffer(-h)``: the edge moves h inwards and every obstacle grows by h, so
the headland runs round both).  Swaths are straight lines parallel to the AB
line, W (the working width) apart, the first W/2 inside the worked area's
extreme: the implement's outer edge runs along it.  Each line is clipped to
the worked area; its two ends are where it meets the shrunk boundary, so where
the headland edge is oblique to the passes neighbouring swaths end staggered.

The AB line is given by two points A, B (m, the local frame), or taken as
the outline's longest edge.  Offsets are measured along the AB line's left
normal n = (-sin a, cos a), a the AB heading.
"""

from dataclasses import dataclass
import math

import numpy as np
import shapely

from headland_turns.core.validation import require_positive

#: Swath pieces shorter than this are not worth a pass, m.
MIN_SWATH = 1.0


@dataclass(frozen=True)
class Swath:
    """
    One swath: from ``start`` to ``end`` (x, y, m), along ``heading`` (rad, A to B).

    ``offset`` is its distance left of the AB line, m; ``dropped`` the length
    of any other pieces of its line inside the worked area (an obstacle split
    it) that this swath does not work, m.
    """

    index: int
    offset: float
    start: tuple
    end: tuple
    heading: float
    dropped: float = 0.0

    @property
    def length(self) -> float:
        """Return the swath's length, m."""
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])


@dataclass(frozen=True)
class SwathPlan:
    """The worked area (``inner``: the shrunk boundary), the AB line's heading, the swaths."""

    inner: shapely.Polygon
    heading: float
    width: float
    headland: float
    swaths: tuple


def longest_edge(polygon: shapely.Polygon) -> tuple:
    """Return the outline's longest edge as ((x, y), (x, y)), m: the default AB line."""
    xy = np.asarray(polygon.exterior.coords)
    lengths = np.hypot(*np.diff(xy, axis=0).T)
    i = int(np.argmax(lengths))
    return tuple(map(float, xy[i])), tuple(map(float, xy[i + 1]))


def shrink(polygon: shapely.Polygon, headland: float) -> shapely.Polygon:
    """
    Return the worked area: ``polygon`` shrunk by the ``headland`` width, m.

    ValueError unless it leaves one piece (a headland that splits the field
    in two, or swallows it, cannot be worked as one set of swaths).
    """
    if not isinstance(polygon, shapely.Polygon) or polygon.is_empty or not polygon.is_valid:
        raise ValueError(f'the field must be a valid, non-empty Polygon, got {polygon!r}')
    headland = require_positive('headland width', headland)
    inner = polygon.buffer(-headland, quad_segs=16, join_style='mitre', mitre_limit=10.0)
    if inner.is_empty:
        raise ValueError(f'a headland of {headland:g} m leaves nothing of the field to work: '
                         'give a narrower headland')
    if not isinstance(inner, shapely.Polygon):
        sizes = ', '.join(f'{g.area:.0f}' for g in inner.geoms)
        raise ValueError(f'a headland of {headland:g} m splits the field into '
                         f'{len(inner.geoms)} pieces ({sizes} m^2); give a narrower headland '
                         'or a field per piece')
    return inner


def plan_swaths(polygon: shapely.Polygon, width: float, headland: float,
                ab: tuple | None = None) -> SwathPlan:
    """
    Return the swaths of ``polygon`` (m) W = ``width`` apart along the AB line ``ab``.

    ``ab`` is ((xa, ya), (xb, yb)), m (default the longest edge); ``headland``
    the headland width, m.  Swaths are ordered by offset, from the AB line's
    right to its left.  ValueError on a bad input or when no swath fits.
    """
    width = require_positive('working width', width)
    inner = shrink(polygon, headland)
    a, b = longest_edge(polygon) if ab is None else _ab(ab)
    heading = math.atan2(b[1] - a[1], b[0] - a[0])
    u = np.array([math.cos(heading), math.sin(heading)])
    n = np.array([-u[1], u[0]])
    xy = np.asarray(inner.exterior.coords) - a
    lo, hi = float((xy @ n).min()), float((xy @ n).max())
    along_lo, along_hi = float((xy @ u).min()) - 1.0, float((xy @ u).max()) + 1.0
    count = math.floor((hi - lo) / width + 1e-9)
    if count < 1:
        raise ValueError(f'the worked area is {hi - lo:.3g} m across the AB line, less than one '
                         f'working width of {width:g} m')
    # Centred: the leftover across the field is split between its two sides.
    first = lo + 0.5 * (hi - lo - count * width) + 0.5 * width
    swaths: list = []
    for k in range(count):
        off = first + k * width
        p0 = np.asarray(a) + n * off + u * along_lo
        p1 = np.asarray(a) + n * off + u * along_hi
        piece, dropped = _longest_piece(inner.intersection(shapely.LineString([p0, p1])))
        if piece is None:
            continue
        c = np.asarray(piece.coords)
        along = (c - a) @ u
        s, e = c[int(np.argmin(along))], c[int(np.argmax(along))]
        swaths.append(Swath(len(swaths), off, (float(s[0]), float(s[1])),
                            (float(e[0]), float(e[1])), heading, dropped))
    if not swaths:
        raise ValueError('no swath of the worked area is longer than '
                         f'{MIN_SWATH:g} m')
    return SwathPlan(inner, heading, width, float(headland), tuple(swaths))


def _ab(ab) -> tuple:
    try:
        (xa, ya), (xb, yb) = ab
        a, b = (float(xa), float(ya)), (float(xb), float(yb))
    except (TypeError, ValueError):
        raise ValueError(f'the AB line is two points ((xa, ya), (xb, yb)), m, got {ab!r}') \
            from None
    if not all(map(math.isfinite, a + b)) or math.hypot(b[0] - a[0], b[1] - a[1]) < 1e-6:
        raise ValueError(f'the AB line needs two distinct finite points, m, got {ab!r}')
    return a, b


def _longest_piece(geometry) -> tuple:
    """Return the longest line of a clipped swath (or None) and the others' total length."""
    lines = [g for g in getattr(geometry, 'geoms', [geometry])
             if isinstance(g, shapely.LineString) and not g.is_empty]
    if not lines:
        return None, 0.0
    lines.sort(key=lambda g: g.length, reverse=True)
    if lines[0].length < MIN_SWATH:
        return None, 0.0
    return lines[0], float(sum(g.length for g in lines[1:]))
