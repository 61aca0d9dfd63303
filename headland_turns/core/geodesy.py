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
A field's WGS84 outline in a local metric frame (step 1 of the whole-field pipeline).

Farm data (GeoJSON exports, ISO 11783-10 task files) give a field's
boundary in WGS84 longitude and latitude, degrees.  Turns are planned in
metres, so the outline is projected onto a transverse Mercator plane
tangent at the field (``LocalFrame``: its origin is the centre of the
outline's bounding box, scale 1 there, on the WGS84 ellipsoid).  Its axes are
those of REP-103/105: x east, y north, z up, so the frame is a local ENU
``map`` frame; over a field of a few hundred metres the projection's scale
differs from 1 by less than 1e-8 and the grid's convergence is zero on the
central meridian, so distances and headings are those on the ground.

pyproj is imported only when a projection is made: the planner node and the
rest of the core never pay for it.
"""

from dataclasses import dataclass, field

import numpy as np
import shapely

from headland_turns.core.boundary import boundary_polygon_from_geojson
from headland_turns.core.validation import require_within


@dataclass(frozen=True)
class LocalFrame:
    """A local metric frame: a transverse Mercator plane centred on (``lon0``, ``lat0``), deg."""

    lon0: float
    lat0: float
    # The two pyproj transformers, made on first use (each costs ~0.1 s to make).
    _cache: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    def __post_init__(self):
        object.__setattr__(self, 'lon0', require_within('origin longitude', self.lon0,
                                                        -180.0, 180.0, 'deg'))
        # Near the poles a local east-north frame is of no use for a field.
        object.__setattr__(self, 'lat0', require_within('origin latitude', self.lat0,
                                                        -85.0, 85.0, 'deg'))

    @property
    def proj(self) -> str:
        """Return the PROJ string of the plane: tmerc at the origin, scale 1, metres, ENU."""
        return (f'+proj=tmerc +lat_0={self.lat0!r} +lon_0={self.lon0!r} +k=1 +x_0=0 +y_0=0 '
                '+ellps=WGS84 +units=m +no_defs')

    def _transformer(self, inverse: bool):
        if inverse not in self._cache:
            from pyproj import Transformer   # only here: a projection is rarely needed
            src, dst = ('EPSG:4326', self.proj) if not inverse else (self.proj, 'EPSG:4326')
            self._cache[inverse] = Transformer.from_crs(src, dst, always_xy=True)
        return self._cache[inverse]

    def to_local(self, lon, lat) -> tuple:
        """Return x east and y north (m, arrays) of WGS84 ``lon``, ``lat`` (deg)."""
        lon, lat = _lon_lat(lon, lat)
        x, y = self._transformer(False).transform(lon, lat)
        return np.asarray(x, dtype=float), np.asarray(y, dtype=float)

    def to_wgs84(self, x, y) -> tuple:
        """Return WGS84 longitude and latitude (deg, arrays) of local ``x``, ``y`` (m)."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        if not (np.isfinite(x).all() and np.isfinite(y).all()):
            raise ValueError('local coordinates must be finite, m')
        lon, lat = self._transformer(True).transform(x, y)
        return np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)


def _lon_lat(lon, lat) -> tuple:
    lon, lat = np.asarray(lon, dtype=float), np.asarray(lat, dtype=float)
    if not (np.isfinite(lon).all() and np.isfinite(lat).all()):
        raise ValueError('longitude and latitude must be finite, deg')
    if (np.abs(lon) > 180.0).any() or (np.abs(lat) > 90.0).any():
        raise ValueError('WGS84 positions are [longitude, latitude] in degrees, longitude in '
                         f'[-180, 180] and latitude in [-90, 90]; got longitudes '
                         f'{lon.min():g}..{lon.max():g} and latitudes {lat.min():g}..'
                         f'{lat.max():g} (metres, or latitude first?)')
    return lon, lat


@dataclass(frozen=True)
class LocalField:
    """A field in its local frame: ``polygon`` (m; holes: obstacles), ``frame``, ``name``."""

    polygon: shapely.Polygon
    frame: LocalFrame
    name: str = ''


def frame_of(polygon_deg: shapely.Polygon) -> LocalFrame:
    """Return the local frame centred on a WGS84 polygon's bounding box."""
    lon0, lat0, lon1, lat1 = polygon_deg.bounds
    if lon1 - lon0 > 1.0 or lat1 - lat0 > 1.0:
        raise ValueError(f'the field spans {lon1 - lon0:.3g} deg of longitude and '
                         f'{lat1 - lat0:.3g} deg of latitude; a field in one local frame must '
                         'span less than 1 deg (about 100 km)')
    return LocalFrame(0.5 * (lon0 + lon1), 0.5 * (lat0 + lat1))


def field_from_geojson(obj, frame: LocalFrame | None = None) -> LocalField:
    """
    Return a WGS84 GeoJSON Polygon (or a Feature, or a one-Feature collection) in metres.

    The positions are [longitude, latitude] in degrees (RFC 7946); the
    first ring is the field's edge, the others obstacles.  ``frame``
    defaults to the one centred on the field.  ValueError says what is
    wrong: not a Polygon, rings not closed, positions out of range, or an
    outline that is not a valid polygon once projected.
    """
    name = ''
    if isinstance(obj, dict):
        feature = obj
        if obj.get('type') == 'FeatureCollection' and isinstance(obj.get('features'), list) \
                and len(obj['features']) == 1:
            feature = obj['features'][0]
        props = feature.get('properties') if isinstance(feature, dict) else None
        if isinstance(props, dict):
            name = str(props.get('name', ''))
    poly_deg = boundary_polygon_from_geojson(obj)
    coords = shapely.get_coordinates(poly_deg)
    _lon_lat(coords[:, 0], coords[:, 1])
    frame = frame_of(poly_deg) if frame is None else frame
    transformer = frame._transformer(False)

    def project(xy):
        x, y = transformer.transform(xy[:, 0], xy[:, 1])
        return np.column_stack((x, y))

    poly = shapely.transform(poly_deg, project)
    if not poly.is_valid:
        raise ValueError(f'the field outline is not a valid polygon: '
                         f'{shapely.is_valid_reason(poly)}')
    return LocalField(poly, frame, name)


def polygon_to_geojson(polygon: shapely.Polygon, frame: LocalFrame, name: str = '') -> dict:
    """Return a local polygon (m) as a WGS84 GeoJSON Feature (RFC 7946: outer ring CCW)."""
    poly = shapely.geometry.polygon.orient(polygon, sign=1.0)
    rings = []
    for ring in [poly.exterior, *poly.interiors]:
        xy = np.asarray(ring.coords)
        lon, lat = frame.to_wgs84(xy[:, 0], xy[:, 1])
        rings.append([[round(float(a), 9), round(float(b), 9)] for a, b in zip(lon, lat)])
    return {'type': 'Feature', 'properties': {'name': name},
            'geometry': {'type': 'Polygon', 'coordinates': rings}}
