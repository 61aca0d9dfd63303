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

"""The whole-field pipeline, step by step: projection, swaths, passes (pure, no ROS)."""

import json
import math
import pathlib

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
import shapely
from shapely import affinity

from headland_turns.core.field_plan import parse_ab, plan_field, read_field_file
from headland_turns.core.geodesy import (
    field_from_geojson, LocalFrame, polygon_to_geojson)
from headland_turns.core.passes import order_passes, turn_goals
from headland_turns.core.swaths import longest_edge, plan_swaths, shrink

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHIPPED = ROOT / 'config' / 'fields' / 'lublin_oblique.geojson'
FRAME = LocalFrame(22.5631, 51.2462)


def _geojson(poly):
    return polygon_to_geojson(poly, FRAME, 'test')


# -- step 1: WGS84 to the local frame ----------------------------------------------

@settings(max_examples=10, deadline=None)
@given(st.floats(-179.0, 179.0), st.floats(-80.0, 80.0),
       st.lists(st.tuples(st.floats(-2000.0, 2000.0), st.floats(-2000.0, 2000.0)),
                min_size=1, max_size=20))
def test_projection_round_trip_is_within_a_millimetre(lon0, lat0, points):
    frame = LocalFrame(lon0, lat0)
    x, y = np.array(points).T
    lon, lat = frame.to_wgs84(x, y)
    x2, y2 = frame.to_local(lon, lat)
    assert np.max(np.hypot(x2 - x, y2 - y)) < 1e-3


def test_the_local_frame_is_east_north_and_metric():
    # REP-103: x east, y north.  One second of latitude is about 30.9 m here.
    x, y = FRAME.to_local([FRAME.lon0, FRAME.lon0, FRAME.lon0 + 0.001],
                          [FRAME.lat0, FRAME.lat0 + 1.0 / 3600.0, FRAME.lat0])
    assert abs(x[0]) < 1e-9 and abs(y[0]) < 1e-9
    assert abs(x[1]) < 1e-6 and 30.85 < y[1] < 30.95
    east = 0.001 * math.radians(1.0) * 6378137.0 * math.cos(math.radians(FRAME.lat0))
    assert y[2] < 0.01 and abs(x[2] - east) < 0.2


def test_a_field_keeps_its_area_and_shape_through_the_projection():
    poly = shapely.Polygon([(0, 0), (250, 0), (230, 150), (20, 140)],
                           [[(100, 50), (102, 50), (102, 52), (100, 52)]])
    local = field_from_geojson(_geojson(poly), FRAME)
    assert abs(local.polygon.area - poly.area) < 0.05
    assert local.polygon.symmetric_difference(poly).area < 0.05
    assert len(local.polygon.interiors) == 1


def test_the_shipped_field_is_irregular_with_an_obstacle_and_in_europe():
    obj = read_field_file(SHIPPED)
    local = field_from_geojson(obj)
    assert -25.0 < local.frame.lon0 < 40.0
    assert 35.0 < local.frame.lat0 < 71.0
    poly = local.polygon
    assert len(poly.interiors) == 1
    assert 3.0e4 < poly.area < 4.5e4          # about 250 m x 150 m
    assert poly.area < 0.95 * poly.minimum_rotated_rectangle.area   # not a rectangle


@pytest.mark.parametrize('bad, words', [
    ({'type': 'Point', 'coordinates': [1, 2]}, 'Polygon'),
    ({'type': 'Polygon', 'coordinates': [[[0, 0], [1, 0], [1, 1]]]}, 'closed ring'),
    ({'type': 'Polygon', 'coordinates': [[[500000, 5e6], [500100, 5e6], [500100, 5.0001e6],
                                          [500000, 5e6]]]}, 'degrees'),
    # Valid, but 2 deg across: too large for one local frame.
    ({'type': 'Polygon', 'coordinates': [[[0, 0], [2, 0], [2, 2], [0, 0]]]}, 'less than 1 deg'),
])
def test_a_bad_field_is_refused_saying_why(bad, words):
    with pytest.raises(ValueError, match=words):
        field_from_geojson(bad)


def test_a_bad_frame_and_bad_coordinates_are_refused():
    with pytest.raises(ValueError, match='latitude'):
        LocalFrame(10.0, 89.0)
    with pytest.raises(ValueError, match='finite'):
        FRAME.to_local([float('nan')], [50.0])
    with pytest.raises(ValueError, match='finite'):
        FRAME.to_wgs84([float('inf')], [0.0])


# -- step 2: swaths --------------------------------------------------------------------

def _random_field(draw_angle, stretch, skew, cut):
    poly = shapely.Polygon([(0, 0), (200 * stretch, 0), (200 * stretch + skew, 90),
                            (cut, 100)])
    return affinity.rotate(poly, draw_angle, origin=(0, 0))


FIELDS = st.builds(_random_field, st.floats(-180.0, 180.0), st.floats(0.6, 1.5),
                   st.floats(-60.0, 60.0), st.floats(-50.0, 50.0))


@settings(max_examples=25, deadline=None)
@given(FIELDS, st.floats(2.0, 20.0), st.floats(3.0, 25.0))
def test_swaths_are_parallel_to_the_ab_line_w_apart_inside_the_shrunk_boundary(
        poly, width, headland):
    plan = plan_swaths(poly, width, headland)
    a, b = longest_edge(poly)
    ab = math.atan2(b[1] - a[1], b[0] - a[0])
    inner = poly.buffer(-headland)
    u = np.array([math.cos(ab), math.sin(ab)])
    n = np.array([-u[1], u[0]])
    offsets = []
    for sw in plan.swaths:
        d = np.subtract(sw.end, sw.start)
        assert abs(math.atan2(d[1], d[0]) - ab) < 1e-9 or sw.length < 1e-6
        # Parallel, and on its own offset from the AB line.
        for p in (sw.start, sw.end):
            assert abs((np.subtract(p, a)) @ n - sw.offset) < 1e-6
            # Each end is on the shrunk boundary, and the swath inside it.
            assert inner.boundary.distance(shapely.Point(p)) < 1e-6
        assert inner.buffer(1e-6).contains(shapely.LineString([sw.start, sw.end]))
        offsets.append(sw.offset)
    gaps = np.diff(offsets)
    assert np.allclose(gaps[gaps < 1.5 * width], width, atol=1e-9)
    # The first and last swath are half a width from the worked area's extreme.
    across = np.asarray(inner.exterior.coords) - a
    lo, hi = (across @ n).min(), (across @ n).max()
    assert offsets[0] - lo >= 0.5 * width - 1e-6 and hi - offsets[-1] >= 0.5 * width - 1e-6
    assert (hi - lo) - (offsets[-1] - offsets[0]) < 2.0 * width + 1e-6


def test_a_given_ab_line_sets_the_swaths_direction():
    poly = shapely.Polygon([(0, 0), (200, 0), (200, 100), (0, 100)])
    plan = plan_swaths(poly, 6.0, 10.0, ((0.0, 0.0), (1.0, 1.0)))
    assert plan.heading == pytest.approx(math.pi / 4)
    for sw in plan.swaths:
        d = np.subtract(sw.end, sw.start)
        assert math.atan2(d[1], d[0]) == pytest.approx(math.pi / 4, abs=1e-9)


def test_an_obstacle_in_the_headland_pulls_the_swath_ends_back_round_it():
    plan = plan_field(read_field_file(SHIPPED), 8.0, 12.0)
    field = plan.field.polygon
    pole = shapely.Polygon(field.interiors[0])
    for p in plan.passes:
        for pose in (p.start, p.end):
            point = shapely.Point(pose.x, pose.y)
            assert pole.distance(point) >= 12.0 - 1e-6
            assert field.exterior.distance(point) >= 12.0 - 1e-6
    assert any(abs(pole.exterior.distance(shapely.Point(p.end.x, p.end.y)) - 12.0) < 1e-6
               or abs(pole.exterior.distance(shapely.Point(p.start.x, p.start.y)) - 12.0) < 1e-6
               for p in plan.passes)


@pytest.mark.parametrize('kwargs, words', [
    ({'width': 0.0}, 'working width'),
    ({'headland': -1.0}, 'headland width'),
    ({'headland': 80.0}, 'leaves nothing'),
    ({'width': 500.0}, 'less than one working width'),
    ({'ab': ((0.0, 0.0), (0.0, 0.0))}, 'two distinct'),
    ({'ab': 'north'}, 'two points'),
])
def test_bad_swath_inputs_are_refused_saying_why(kwargs, words):
    poly = shapely.Polygon([(0, 0), (200, 0), (200, 100), (0, 100)])
    args = dict(width=6.0, headland=10.0, ab=None) | kwargs
    with pytest.raises(ValueError, match=words):
        plan_swaths(poly, args['width'], args['headland'], args['ab'])


def test_a_headland_that_splits_the_field_is_refused():
    dumbbell = shapely.Polygon([(0, 0), (100, 0), (100, 45), (120, 45), (120, 0), (220, 0),
                                (220, 100), (120, 100), (120, 55), (100, 55), (100, 100),
                                (0, 100)])
    with pytest.raises(ValueError, match='splits the field into 2'):
        shrink(dumbbell, 10.0)


# -- step 3: passes and next-pass starts -------------------------------------------------

@settings(max_examples=25, deadline=None)
@given(FIELDS, st.floats(2.0, 20.0), st.floats(3.0, 25.0), st.booleans())
def test_passes_alternate_and_each_next_pass_starts_on_the_shrunk_boundary(
        poly, width, headland, reverse):
    plan = plan_swaths(poly, width, headland)
    passes = order_passes(plan, reverse_first=reverse)
    goals = turn_goals(passes)
    assert len(goals) == len(passes) - 1
    inner = plan.inner
    for k, p in enumerate(passes):
        forward = (k % 2 == 0) != reverse
        expected = plan.heading if forward else plan.heading + math.pi
        assert math.cos(p.end.yaw - expected) == pytest.approx(1.0)
        assert math.hypot(p.end.x - p.start.x, p.end.y - p.start.y) == pytest.approx(p.length)
    for g, this, nxt in zip(goals, passes[:-1], passes[1:]):
        assert g.pass_end == this.end and g.next_start == nxt.start
        assert inner.boundary.distance(shapely.Point(g.next_start.x, g.next_start.y)) < 1e-6
        assert inner.boundary.distance(shapely.Point(g.pass_end.x, g.pass_end.y)) < 1e-6
        # The next pass heads back, beside this one: in the turn frame (stagger, +-gap, pi).
        assert abs(g.heading) == pytest.approx(math.pi)
        gap = abs(plan.swaths[nxt.swath].offset - plan.swaths[this.swath].offset)
        assert abs(g.lateral) == pytest.approx(gap)
        x, y, _ = g.pass_end.to_local(g.next_start.x, g.next_start.y, 0.0)
        assert (float(x), float(y)) == pytest.approx((g.stagger, g.lateral))


def test_an_oblique_headland_staggers_the_next_pass_start():
    # Headland edges at 60 deg to the passes: every next pass starts W / tan(60 deg) off.
    shift = 80.0 / math.tan(math.radians(60.0))
    poly = shapely.Polygon([(0, 0), (150, 0), (150 + shift, 80), (shift, 80)])
    goals = turn_goals(order_passes(plan_swaths(poly, 8.0, 12.0)))
    expected = 8.0 / math.tan(math.radians(60.0))
    for g in goals:
        assert abs(g.stagger) == pytest.approx(expected, abs=1e-6)
        assert abs(g.lateral) == pytest.approx(8.0)
    # Alternately beyond and short of the pass end, as the two ends lean.
    assert {round(math.copysign(1.0, g.stagger)) for g in goals} == {-1, 1}


def test_a_subset_of_swaths_and_bad_subsets():
    plan = plan_swaths(shapely.Polygon([(0, 0), (200, 0), (200, 100), (0, 100)]), 8.0, 10.0)
    passes = order_passes(plan, 2, 3)
    assert [p.swath for p in passes] == [2, 3, 4]
    for first, count in ((len(plan.swaths), None), (0, 0), (1, len(plan.swaths)), (-1, 1)):
        with pytest.raises(ValueError, match='swath'):
            order_passes(plan, first, count)


def test_the_ab_line_text_and_the_whole_pipeline_from_a_file(tmp_path):
    assert parse_ab('') is None
    assert parse_ab('0,0, 10,5') == ((0.0, 0.0), (10.0, 5.0))
    with pytest.raises(ValueError, match='xa,ya,xb,yb'):
        parse_ab('1,2,3')
    with pytest.raises(ValueError, match='cannot read'):
        read_field_file(tmp_path / 'none.geojson')
    (tmp_path / 'bad.geojson').write_text('{', encoding='utf-8')
    with pytest.raises(ValueError, match='not JSON'):
        read_field_file(tmp_path / 'bad.geojson')
    plan = plan_field(json.loads(SHIPPED.read_text(encoding='utf-8')), 8.0, 12.0)
    assert len(plan.passes) == len(plan.swaths.swaths) >= 10
    assert len({round(g.stagger, 3) for g in plan.goals}) > 1      # oblique: staggered


def test_the_headland_angle_field_has_its_ends_at_that_angle_to_the_passes():
    from headland_turns.tools.whole_field import oblique_field
    for angle in (45.0, 60.0, 90.0, 120.0):
        local = field_from_geojson(oblique_field(angle))
        xy = np.asarray(shapely.geometry.polygon.orient(local.polygon).exterior.coords)
        # RFC 7946 order: the south edge (the AB line, east), then the east end.
        edges = np.diff(xy, axis=0)
        directions = np.degrees(np.arctan2(edges[:, 1], edges[:, 0]))
        longest = np.argmax(np.hypot(*edges.T))
        assert min(directions[longest] % 180.0, 180.0 - directions[longest] % 180.0) < 1e-4
        # The two other edges, the headland ends (80 / sin(angle) long).
        ends = np.argsort(np.hypot(*edges.T))[:2]
        assert all(abs(directions[i] % 180.0 - angle) < 1e-4 for i in ends)
        assert local.polygon.area == pytest.approx(150.0 * 80.0, rel=1e-6)
    with pytest.raises(ValueError, match='headland angle'):
        oblique_field(10.0)
