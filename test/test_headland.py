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
The field boundary and the choice of the turn that fits it (issue 14).

The property tests check the planner's answer independently of its own
check: the footprint's rectangles at ten times its samples (the trailed
implement integrated by solve_ivp, not by the planner's tractrix update),
tested with shapely's ``contains`` and ``distance`` against the polygon.
"""

import json
import math
import os
import re

from hypothesis import assume, event, given, HealthCheck, settings, strategies as st
import numpy as np
import pytest
import shapely

from headland_turns.core import footprint as fp
from headland_turns.core.boundary import (
    Boundary, boundary_from_geojson, boundary_polygon_from_geojson, boundary_seen_from,
    field_polygon_from_points, split_rings)
from headland_turns.core.frames import Pose2D
from headland_turns.core.headland import candidate_turns, fit_turn
from headland_turns.core.limits import SteeringLimits
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.tools import cli
from paper import RMIN, SPEED
from test_footprint import _ivp_trailer

BIG = shapely.box(-200.0, -200.0, 200.0, 200.0)


def _corners(x, y, heading, behind, width, depth):
    """Return the rectangle's corners, written here again so that the check is independent."""
    local = np.array([[0.5 * depth - behind, 0.5 * width], [-0.5 * depth - behind, 0.5 * width],
                      [-0.5 * depth - behind, -0.5 * width], [0.5 * depth - behind, -0.5 * width]])
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    return np.stack((x[:, None] + c * local[:, 0] - s * local[:, 1],
                     y[:, None] + s * local[:, 0] + c * local[:, 1]), axis=-1)


def _dense_rectangles(turn, machine, factor=10):
    """Every footprint rectangle at ``factor`` times the planner's samples (shapely polygons)."""
    step = fp.sampling_step(turn, machine) / factor
    b = machine.body
    imp = machine.implement
    if isinstance(imp, fp.Trailed):
        run_on = machine.hitch_offset + imp.drawbar
        s, ax, ay, th, heading = _ivp_trailer(turn, machine.hitch_offset, imp.drawbar, run_on)
        keep = np.unique(np.concatenate((np.arange(0, len(s), max(1, int(
            len(s) * step / s[-1]) or 1)), [len(s) - 1])))
        s, ax, ay, th = s[keep], ax[keep], ay[keep], th[keep]
    else:
        s = np.union1d(np.linspace(0.0, turn.length, max(2, math.ceil(turn.length / step) + 1)),
                       turn.segment_starts)
    inside = np.minimum(s, turn.length)
    smp = turn.at_s(inside)
    xe, ye, he = turn.end_pose
    extra = s - inside
    x = smp.x + extra * math.cos(he)
    y = smp.y + extra * math.sin(he)
    heading = np.where(extra > 0.0, he, smp.heading)
    rects = [_corners(x, y, heading, 0.5 * (b.behind - b.ahead), b.width, b.ahead + b.behind)]
    if isinstance(imp, fp.Mounted):
        rects.append(_corners(x, y, heading, imp.offset, imp.width, imp.depth))
    elif isinstance(imp, fp.Trailed):
        rects.append(_corners(ax, ay, th, 0.0, imp.width, imp.depth))
    return shapely.polygons(np.concatenate(rects))


def _dense_clearance(turn, machine, polygon):
    """Signed clearance of the dense rectangles: distance to the rings, or -1 if outside."""
    rects = _dense_rectangles(turn, machine)
    if not shapely.contains(polygon, rects).all():
        return -1.0
    return float(shapely.distance(polygon.boundary, shapely.multipolygons(rects)))


# --- random fields -------------------------------------------------------------------

@st.composite
def fields(draw, span):
    """Draw a field around the turn: crop behind, a wavy fence ahead, obstacles inside."""
    x_fence = draw(st.floats(3.0, 45.0))
    y_lo = -draw(st.floats(1.0, 15.0))
    y_hi = span + draw(st.floats(1.0, 15.0))
    ys = np.linspace(y_hi, y_lo, draw(st.integers(2, 6)))
    wave = [x_fence + draw(st.floats(-3.0, 3.0)) for _ in ys]
    shell = [(-60.0, y_lo), (-60.0, y_hi)] + list(zip(wave, ys))
    holes = []
    for _ in range(draw(st.integers(0, 2))):
        cx, cy = draw(st.floats(-8.0, 30.0)), draw(st.floats(y_lo, y_hi))
        r = draw(st.floats(0.2, 1.0))
        holes.append(np.asarray(shapely.Point(cx, cy).buffer(r, quad_segs=4).exterior.coords))
    poly = shapely.Polygon(shell, holes)
    assume(poly.is_valid and poly.contains(shapely.Point(0.0, 0.0)))
    return poly


implements = st.one_of(
    st.none(),
    st.builds(fp.Mounted, st.floats(1.0, 16.0), st.floats(0.0, 4.0), st.floats(0.5, 2.0)),
    st.builds(fp.Trailed, st.floats(1.0, 12.0), st.floats(2.0, 6.0), st.floats(0.0, 1.0),
              st.floats(0.5, 2.0)))


#: HEADLAND_EXAMPLES=300 searches harder (a local run, not CI).
EXAMPLES = int(os.environ.get('HEADLAND_EXAMPLES', '25'))


@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much])
@given(data=st.data(), span=st.floats(3.0, 24.0), implement=implements,
       margin=st.sampled_from([0.0, 0.2, 0.5]), side=st.sampled_from(['left', 'right']))
def test_a_returned_turn_fits_and_a_refused_one_fits_no_candidate(data, span, implement,
                                                                  margin, side):
    polygon = data.draw(fields(span))
    if side == 'right':
        polygon = shapely.affinity.scale(polygon, 1.0, -1.0, origin=(0, 0))
    boundary = Boundary(polygon, margin)
    machine = fp.machine_for(None, implement)
    req = TurnRequest('auto', span, RMIN, SPEED, side)
    tol = fp.SWEEP_TOL
    try:
        fit = fit_turn(req, machine, boundary)
    except ValueError as exc:
        event('refused')
        assert re.search(r'-?\d+\.\d+ m (outside the boundary|from the boundary) at '
                         r'\(-?\d+\.\d+, -?\d+\.\d+\)', str(exc)), str(exc)
        for turn, _, _ in candidate_turns(req, machine, boundary):
            dense = _dense_clearance(turn, machine, polygon)
            assert dense < margin + tol, (turn.kind, dense)
        return
    event(f'fits, after {len(fit.tried) - 1} refused')
    dense = _dense_clearance(fit.turn, machine, polygon)
    assert dense >= margin - tol, (fit.turn.kind, dense, fit.clearance)
    assert fit.clearance.distance >= margin
    # Measured as a fitted sweep, the same as searched from nothing.
    assert boundary.clearance(fit.sweep).distance == fit.clearance.distance
    # The planner's clearance and the dense one agree to the tolerance.
    assert fit.clearance.distance == pytest.approx(dense, abs=2 * tol)
    # Nothing shorter fitted: every candidate tried before it was refused.
    assert [t.fits for t in fit.tried] == [False] * (len(fit.tried) - 1) + [True]


# --- choices and refusals ---------------------------------------------------------------

def _mounted(width):
    return fp.machine_for(None, fp.Mounted(width, 1.5, 1.0))


def test_a_pole_the_u_turns_implement_sweeps_makes_it_take_the_semicircle():
    req = TurnRequest('u', 30.0, RMIN, SPEED)
    machine = _mounted(30.0)
    u, semi = (fp.sweep(t, machine) for t in (plan_turn(req), next(
        t for t, _, _ in candidate_turns(req, machine, Boundary(BIG))
        if t.kind == 'auto:semicircle')))
    # A spot behind the line that the U-turn's implement sweeps and the semicircle's does not.
    only_u = shapely.union_all(u.pieces('implement')).difference(
        shapely.union_all(semi.pieces('implement')).buffer(1.0)).intersection(
        shapely.box(-50, -50, -3, 50))
    pole = only_u.representative_point().buffer(0.3)
    field = shapely.Polygon(BIG.exterior.coords, [pole.exterior.coords])
    fit = fit_turn(req, machine, Boundary(field, 0.2))
    assert fit.turn.kind == 'auto:semicircle'
    assert [(t.kind, t.fits) for t in fit.tried] == [('u', False), ('auto:semicircle', True)]
    assert fit.tried[0].clearance.distance < 0.0
    assert fit.clearance.distance >= 0.2
    assert _dense_clearance(fit.turn, machine, field) >= 0.2 - fp.SWEEP_TOL
    # Without the report (the node's way) the same turn, the same clearance;
    # the U-turn's reach past the boundary is simply not searched for.
    quiet = fit_turn(req, machine, Boundary(field, 0.2), report=False)
    assert quiet.turn.segments == fit.turn.segments and quiet.clearance == fit.clearance
    assert [(t.kind, t.fits, t.clearance) for t in quiet.tried] == [
        ('u', False, None), ('auto:semicircle', True, fit.clearance)]


@pytest.mark.parametrize('fit', ['width', 'pose'])
def test_a_refusal_without_the_report_still_says_how_far_out_and_where(fit):
    from headland_turns.core.headland import fit_pose_turn
    field = Boundary(shapely.box(-50.0, -20.0, 6.0, 40.0), 0.2)
    machine = _mounted(16.0)
    req = TurnRequest('auto', 16.0, RMIN, SPEED)
    messages = []
    for report in (True, False):
        with pytest.raises(ValueError) as err:
            if fit == 'width':
                fit_turn(req, machine, field, report=report)
            else:
                fit_pose_turn(req, (-2.0, 16.0, math.pi), machine, field, report=report)
        messages.append(str(err.value))
    assert messages[0] == messages[1]
    assert re.search(r'\d+\.\d+ m outside the boundary at \(', messages[0]), messages[0]


def test_the_refusal_says_how_far_out_and_where():
    field = shapely.box(-50.0, -20.0, 12.0, 40.0)
    machine = _mounted(16.0)
    with pytest.raises(ValueError, match='no candidate turn keeps the machine') as err:
        fit_turn(TurnRequest('u', 16.0, RMIN, SPEED), machine, Boundary(field))
    m = re.search(r'its implement (\d+\.\d+) m outside the boundary at \((-?\d+\.\d+), '
                  r'(-?\d+\.\d+)\)', str(err.value))
    depth, x, y = map(float, m.groups())
    assert shapely.distance(field, shapely.Point(x, y)) == pytest.approx(depth, abs=2e-3)
    # The point is the footprint's: in the dense rectangles of the U-turn, and
    # no dense rectangle reaches further.
    rects = _dense_rectangles(plan_turn(TurnRequest('u', 16.0, RMIN, SPEED)), machine)
    assert shapely.distance(shapely.union_all(rects), shapely.Point(x, y)) < fp.SWEEP_TOL
    reach = shapely.get_coordinates(rects)[:, 0].max() - 12.0
    assert depth == pytest.approx(reach, abs=fp.SWEEP_TOL)


def test_an_obstacle_inside_a_piece_counts_its_full_depth():
    machine = _mounted(16.0)
    turn = plan_turn(TurnRequest('u', 16.0, RMIN, SPEED))
    implement = shapely.union_all(fp.sweep(turn, machine).pieces('implement'))
    centre = implement.buffer(-2.0).representative_point()
    field = shapely.Polygon(BIG.exterior.coords, [centre.buffer(1.0).exterior.coords])
    c = Boundary(field).clearance(fp.sweep(turn, machine), 'implement')
    # The deepest point is the pole's centre, 1 m from its edge (its polygon's apothem).
    assert -c.distance == pytest.approx(1.0, abs=0.02)
    assert math.hypot(c.x - centre.x, c.y - centre.y) < 0.05


def test_a_pole_swept_wholly_over_does_not_fit():
    # The pole is inside the implement's swept area, away from every edge of
    # it: only the swept-over test sees it (the outline's distance is > 0).
    machine = _mounted(16.0)
    swept = fp.sweep(plan_turn(TurnRequest('u', 16.0, RMIN, SPEED)), machine)
    lines = fp.outline(swept.implement_corners)
    # The point of the implement's swept area farthest from every line.
    x0, y0, x1, y1 = lines.bounds
    gx, gy = np.meshgrid(np.linspace(x0, x1, 120), np.linspace(y0, y1, 120))
    grid = shapely.points(gx.ravel(), gy.ravel())
    grid = grid[shapely.contains(shapely.union_all(swept.pieces('implement')), grid)]
    gap = shapely.distance(lines, grid)
    centre, radius = grid[np.argmax(gap)], 0.5 * gap.max()
    assert radius > 0.01
    boundary = Boundary(shapely.Polygon(BIG.exterior.coords,
                                        [centre.buffer(radius).exterior.coords]))
    assert shapely.distance(boundary.polygon.boundary, lines) > 0.0
    assert not boundary.fits(swept)
    assert boundary.clearance(swept, 'implement').distance < -0.9 * radius
    assert boundary.clearance(swept, 'body').distance > 0.0


def test_a_field_inside_the_swept_area_does_not_fit():
    # A tiny field around the pass end, wholly under the implement's sweep.
    machine = _mounted(16.0)
    swept = fp.sweep(plan_turn(TurnRequest('u', 16.0, RMIN, SPEED)), machine)
    tiny = Boundary(shapely.box(-0.2, -0.2, 0.2, 0.2))
    assert not tiny.fits(swept)
    assert tiny.clearance(swept).distance < 0.0


@settings(max_examples=EXAMPLES, deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much])
@given(data=st.data(), span=st.floats(3.0, 24.0), implement=implements,
       margin=st.sampled_from([0.0, 0.2, 0.5]))
def test_fits_is_the_pieces_test(data, span, implement, margin):
    # fits measures the outline once; the plain test it stands for: every
    # piece inside the polygon and none within the margin of its rings.
    polygon = data.draw(fields(span))
    machine = fp.machine_for(None, implement)
    swept = fp.sweep(plan_turn(TurnRequest('auto', span, RMIN, SPEED)), machine)
    pieces = swept.pieces()
    plain = bool(shapely.contains(polygon, pieces).all()) and not (
        margin > 0.0 and shapely.dwithin(polygon.boundary, pieces, margin).any())
    boundary = Boundary(polygon, margin)
    assert boundary.fits(swept) == plain
    for name, _ in swept.parts:
        c = boundary.clearance(swept, name)
        union = shapely.union_all(swept.pieces(name))
        if shapely.contains(polygon, union):
            assert c.distance == pytest.approx(shapely.distance(polygon.boundary, union),
                                               abs=1e-9)
        else:
            assert c.distance <= 0.0


def test_without_a_boundary_it_is_plan_turns_turn():
    req = TurnRequest('u', 16.0, RMIN, SPEED)
    fit = fit_turn(req, _mounted(16.0), None)
    assert fit.turn.segments == plan_turn(req).segments and fit.clearance is None


def test_a_roomy_field_takes_the_shortest_candidate():
    req = TurnRequest('auto', 16.0, RMIN, SPEED, limits=SteeringLimits(0.6, 1.0))
    fit = fit_turn(req, _mounted(6.0), Boundary(BIG, 0.5))
    assert fit.turn.length == pytest.approx(plan_turn(req).length)
    assert len(fit.tried) == 1


def _axle_at_crop_edge(turn, machine, span):
    """Integrate the trailer (solve_ivp) until its axle is back on the crop edge x = 0."""
    imp = machine.implement
    s, ax, ay, th, _ = _ivp_trailer(turn, machine.hitch_offset, imp.drawbar,
                                    machine.hitch_offset + imp.drawbar + 2.0)
    after = np.flatnonzero((s > turn.length) & (ax <= 0.0))[0]
    return ay[after] - span, (th[after] - math.pi + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize('span, implement', [(16.0, fp.Trailed(6.0, 4.0, 0.5)),
                                             (8.0, fp.Trailed(4.0, 2.5, 0.3)),
                                             (24.0, fp.Trailed(12.0, 6.0, 1.0))])
def test_a_trailed_implement_is_on_the_next_pass_at_the_crop_edge(span, implement):
    machine = fp.machine_for(None, implement)
    req = TurnRequest('auto', span, RMIN, SPEED)
    fit = fit_turn(req, machine, Boundary(BIG))
    assert fit.run_in > 0.0
    lateral, heading = _axle_at_crop_edge(fit.turn, machine, span)
    assert abs(lateral) <= 0.05 and abs(heading) <= math.radians(0.5)
    assert fit.alignment.lateral == pytest.approx(lateral, abs=2e-3)
    assert fit.alignment.heading == pytest.approx(heading, abs=1e-3)
    # Without the run-in it would not be.
    lateral, heading = _axle_at_crop_edge(plan_turn(req), machine, span)
    assert abs(lateral) > 0.05 or abs(heading) > math.radians(0.5)
    assert fit.turn.points['R'] == pytest.approx(fit.run_in)
    assert fit.turn.end_pose[:2] == pytest.approx((0.0, span), abs=1e-9)


def _axle_at_next_pass_start(turn, machine, goal):
    """
    Integrate the trailer (solve_ivp) until its axle reaches the next pass's start line.

    Return its offset to the right of the next pass (the turn frame's +y for
    the aligned next pass, as ``_axle_at_crop_edge``) and its heading error.
    """
    imp = machine.implement
    gx, gy, yaw = goal
    s, ax, ay, th, _ = _ivp_trailer(turn, machine.hitch_offset, imp.drawbar,
                                    machine.hitch_offset + imp.drawbar + 2.0)
    along = (ax - gx) * math.cos(yaw) + (ay - gy) * math.sin(yaw)
    after = np.flatnonzero((s > turn.length) & (along >= 0.0))[0]
    lateral = (ax[after] - gx) * math.sin(yaw) - (ay[after] - gy) * math.cos(yaw)
    return lateral, (th[after] - yaw + math.pi) % (2 * math.pi) - math.pi


@pytest.mark.parametrize('goal', [(-4.0, 12.0, 2.8), (3.0, 10.0, 3.44), (5.0, -14.0, 2.7),
                                  (0.0, 16.0, math.pi)])
def test_a_trailed_implement_is_on_a_next_pass_given_as_a_pose(goal):
    from headland_turns.core.headland import fit_pose_turn
    from headland_turns.core.pose_turn import plan_pose_turn
    machine = fp.machine_for(None, fp.Trailed(6.0, 4.0, 0.5))
    req = TurnRequest('auto', 16.0, RMIN, SPEED)
    fit = fit_pose_turn(req, goal, machine, Boundary(BIG))
    assert fit.run_in > 0.0 and fit.turn.points['R'] == pytest.approx(fit.run_in)
    assert np.allclose(fit.turn.end_pose[:2], goal[:2], rtol=0.0, atol=1e-9)
    assert abs(math.remainder(fit.turn.end_pose[2] - goal[2], 2 * math.pi)) < 1e-9
    lateral, heading = _axle_at_next_pass_start(fit.turn, machine, goal)
    assert abs(lateral) <= 0.05 and abs(heading) <= math.radians(0.5)
    assert fit.alignment.lateral == pytest.approx(lateral, abs=2e-3)
    assert fit.alignment.heading == pytest.approx(heading, abs=1e-3)
    # Without the run-in it would not be.
    lateral, heading = _axle_at_next_pass_start(plan_pose_turn(req, *goal), machine, goal)
    assert abs(lateral) > 0.05 or abs(heading) > math.radians(0.5)


def test_a_trailed_pose_turn_checks_only_turns_it_would_drive():
    # The run-in's first plan, without the run-in, only guesses its length:
    # the boundary check sweeps the turns with their run-in alone, the one
    # returned last (it was swept twice as many times before).
    from headland_turns.core.headland import fit_pose_turn
    machine = fp.machine_for(None, fp.Trailed(6.0, 4.0, 0.5))
    req = TurnRequest('auto', 16.0, RMIN, SPEED)
    fit = fit_pose_turn(req, (-4.0, 12.0, 2.8), machine, Boundary(BIG), report=True)
    assert fit.run_in > 0.0
    assert [(t.length, t.run_in, t.fits) for t in fit.tried] == [
        (fit.turn.length, 0.0, True)]
    assert fit.clearance.distance > 0.0


def test_auto_that_may_slow_down_offers_a_shallower_turn_for_a_fence_ahead():
    limits = SteeringLimits(0.6, 0.5)
    req = TurnRequest('auto', 6.0, RMIN, 3.0, limits=limits, min_speed=0.5)
    machine = fp.machine_for()
    fence = plan_turn(req).headland_depth + machine.body.ahead - 0.5
    boundary = Boundary(shapely.box(-50.0, -20.0, fence, 30.0), 0.1)
    kinds = candidate_turns(req, machine, boundary)
    slower = [t for t, _, _ in kinds if t.speed < req.speed]
    assert slower and all(t.headland_depth <= fence - machine.body.ahead - 0.1 + 1e-9
                          for t in slower)
    fit = fit_turn(req, machine, boundary)
    assert fit.turn.speed < req.speed and fit.clearance.distance >= 0.1


# --- field_boundary's points: outer ring, then obstacles --------------------------------

def _points(polygon, close_outer=True):
    """Write a polygon as field_boundary's points: every ring closed, the outer first."""
    rings = [polygon.exterior, *polygon.interiors]
    out = [xy for ring in rings for xy in ring.coords]
    if not close_outer:
        out = out[:len(polygon.exterior.coords) - 1]
    return np.array(out)


@st.composite
def fields_with_obstacles(draw):
    """Draw a field polygon: a random convex outer ring and up to 4 small disjoint obstacles."""
    n = draw(st.integers(3, 12))
    angles = np.sort(np.array(draw(st.lists(st.floats(0.0, 2 * math.pi), min_size=n,
                                            max_size=n, unique=True))))
    radii = np.array(draw(st.lists(st.floats(20.0, 200.0), min_size=n, max_size=n)))
    cx, cy = draw(st.floats(-1e3, 1e3)), draw(st.floats(-1e3, 1e3))
    # A ring closes where its first point repeats: no vertex may repeat it before.
    outer = shapely.remove_repeated_points(shapely.Polygon(np.column_stack((
        cx + radii * np.cos(angles), cy + radii * np.sin(angles)))))
    assume(outer.is_valid and outer.area > 100.0)
    holes = []
    for _ in range(draw(st.integers(0, 4))):
        at = shapely.Point(cx + draw(st.floats(-100.0, 100.0)),
                           cy + draw(st.floats(-100.0, 100.0)))
        hole = at.buffer(draw(st.floats(0.2, 5.0)), quad_segs=draw(st.integers(1, 4)))
        if outer.buffer(-0.5).contains(hole) and all(hole.distance(h) > 0.5 for h in holes):
            holes.append(hole)
    return shapely.Polygon(outer.exterior.coords, [h.exterior.coords for h in holes])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.filter_too_much])
@given(polygon=fields_with_obstacles())
def test_field_boundary_points_give_back_the_field_and_its_obstacles(polygon):
    got = field_polygon_from_points(_points(polygon))
    assert got.equals_exact(polygon, 0.0)
    assert len(got.interiors) == len(polygon.interiors)
    # Without obstacles the edge may stay open, as field_boundary always was.
    if not polygon.interiors:
        assert field_polygon_from_points(_points(polygon, close_outer=False)).equals_exact(
            polygon, 0.0)
    # Leaving the last obstacle open, or dropping a point of it, is refused.
    if polygon.interiors:
        with pytest.raises(ValueError, match='is not closed'):
            field_polygon_from_points(_points(polygon)[:-1])


def test_an_open_ring_is_the_edge_alone_and_its_closing_point_is_optional():
    square = [(0, 0), (10, 0), (10, 10), (0, 10)]
    open_, closed = (field_polygon_from_points(pts) for pts in (square, square + [(0, 0)]))
    assert open_.equals(closed) and not open_.interiors
    assert [len(r) for r in split_rings(square + [(0, 0), (2, 2), (3, 2), (3, 3), (2, 2)])] \
        == [4, 3]


@pytest.mark.parametrize('points, match', [
    ([(0, 0), (10, 0)], '2 distinct points'),
    ([(0, 0), (10, 0), (10, 0), (0, 0)], '2 distinct points'),
    ([(0, 0), (10, 0), (0, 10), (10, 10)], r'ring 0 \(the outer ring.*crosses itself'),
    ([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0), (2, 2), (4, 4), (4, 2), (2, 4), (2, 2)],
     r'ring 1 \(an obstacle.*crosses itself'),
    ([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0), (20, 20), (30, 20), (30, 30), (20, 20)],
     r'ring 1 .*is not inside the outer ring'),
    ([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0), (8, 8), (12, 8), (12, 12), (8, 8)],
     'not inside the outer ring'),
    ([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0), (2, 2), (5, 2), (5, 5), (2, 2),
      (3, 2.5), (6, 2.5), (6, 6), (3, 2.5)], 'not a valid polygon'),
    ([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0), (2, 2), (3, 2), (3, 3)], 'not closed'),
    ([(0, 0), (10, 0), (10, 10), (0, 10), (0, 0), (2, 2), (3, 2), (2, 2)],
     'ring 1 .*2 distinct points'),
    ([(0, 0), (10, 0), (math.nan, 10)], 'point 2 is not finite'),
    ([(0, 0), (10, 0), (10, math.inf)], 'not finite'),
    ([], 'no points'),
])
def test_bad_field_boundary_points_are_refused_saying_which_ring(points, match):
    with pytest.raises(ValueError, match=match):
        field_polygon_from_points(np.array(points, dtype=float).reshape(-1, 2))


def test_a_field_with_obstacles_is_seen_from_the_pass_end():
    field = shapely.Polygon([(-50, -50), (50, -50), (50, 50), (-50, 50)],
                            [[(10, 10), (12, 10), (12, 12), (10, 12)]])
    pass_end = Pose2D(5.0, 5.0, math.pi / 2)
    b = boundary_seen_from(pass_end, field_polygon_from_points(_points(field)), 0.3)
    assert len(b.polygon.interiors) == 1
    # The obstacle 5..7 m ahead (world +y) and 5..7 m to the right (world +x).
    x0, y0, x1, y1 = shapely.Polygon(b.polygon.interiors[0]).bounds
    assert (x0, y0, x1, y1) == pytest.approx((5.0, -7.0, 7.0, -5.0), abs=1e-9)
    assert b.polygon.area == pytest.approx(field.area, rel=1e-12)


# --- the GeoJSON boundary ----------------------------------------------------------------

SQUARE = [[-10, -10], [10, -10], [10, 10], [-10, 10], [-10, -10]]
HOLE_AT_ORIGIN = [[-1, -1], [1, -1], [1, 1], [-1, 1], [-1, -1]]


@pytest.mark.parametrize('obj, match', [
    ({'type': 'Point', 'coordinates': [0, 0]}, 'GeoJSON Polygon'),
    ([1, 2], 'GeoJSON Polygon'),
    ({'type': 'Polygon'}, 'coordinates'),
    ({'type': 'Polygon', 'coordinates': [SQUARE[:-1]]}, 'closed ring'),
    ({'type': 'Polygon', 'coordinates': [[[0, 0], [1, 0], [0, 0]]]}, 'closed ring'),
    ({'type': 'Polygon', 'coordinates': [[[0, 0], [1, 0], [1, 0], [0, 0]]]}, '3 distinct'),
    ({'type': 'Polygon', 'coordinates': [[[0, 0], [1, 'a'], [1, 1], [0, 0]]]}, r'\[x, y\]'),
    ({'type': 'Polygon', 'coordinates': [[[0, 0], [1, math.nan], [1, 1], [0, 0]]]}, 'finite'),
    ({'type': 'Polygon', 'coordinates': [[[-1, -1], [1, 1], [1, -1], [-1, 1], [-1, -1]]]},
     'not a valid polygon'),
    ({'type': 'Polygon', 'coordinates': [[[1, 1], [5, 1], [5, 5], [1, 5], [1, 1]]]},
     r'pass end \(0, 0\) must be inside'),
    ({'type': 'Polygon', 'coordinates': [SQUARE, HOLE_AT_ORIGIN]}, r'pass end \(0, 0\)'),
    ({'type': 'FeatureCollection', 'features': []}, 'exactly one'),
])
def test_bad_geojson_boundaries_are_refused_saying_why(obj, match):
    with pytest.raises(ValueError, match=match):
        boundary_from_geojson(obj)


def test_geojson_polygon_feature_and_collection_give_the_same_boundary():
    poly = {'type': 'Polygon', 'coordinates': [SQUARE, [[2, 2], [3, 2], [3, 3], [2, 3],
                                                        [2, 2]]]}
    feature = {'type': 'Feature', 'properties': {}, 'geometry': poly}
    for obj in (poly, feature, {'type': 'FeatureCollection', 'features': [feature]}):
        got = boundary_polygon_from_geojson(json.loads(json.dumps(obj)))
        assert got.equals(shapely.Polygon(SQUARE, [poly['coordinates'][1]]))
        assert len(got.interiors) == 1
    with pytest.raises(ValueError, match='margin'):
        boundary_from_geojson(poly, margin=-1.0)


# --- the CLI -------------------------------------------------------------------------------

def _write(tmp_path, coordinates):
    path = tmp_path / 'field.geojson'
    path.write_text(json.dumps({'type': 'Polygon', 'coordinates': coordinates}),
                    encoding='utf-8')
    return str(path)


FIELD = [[[-60, -20], [22, -20], [22, 40], [-60, 40], [-60, -20]]]


def test_cli_plan_with_a_boundary_reports_the_clearance(tmp_path, capsys):
    path = _write(tmp_path, FIELD)
    assert cli.main(['plan', '--boundary', path, '--boundary-margin', '0.3',
                     '--implement-width', '6', '--implement-offset', '1.5', '--json']) == 0
    data = json.loads(capsys.readouterr().out)
    swept = data['swept']
    assert data['clearance'] == pytest.approx(min(swept['body']['clearance'],
                                                  swept['implement']['clearance']))
    # Independently: the fence is at x = 22 and nothing else is near.
    assert data['clearance'] == pytest.approx(22.0 - swept['implement']['max_x'], abs=1e-6)
    assert swept['implement']['area'] > swept['body']['area'] > 0.0
    assert swept['tried'][-1]['fits'] and swept['margin'] == 0.3


def test_cli_trailed_implement_reports_its_run_in_and_alignment(tmp_path, capsys):
    path = _write(tmp_path, FIELD)
    assert cli.main(['plan', '--boundary', path, '--implement-width', '6', '--drawbar', '4',
                     '--hitch', '0.5', '--body-ahead', '2', '--json']) == 0
    swept = json.loads(capsys.readouterr().out)['swept']
    assert swept['run_in'] > 0.0
    assert abs(swept['alignment']['lateral']) <= 0.05
    assert abs(swept['alignment']['heading_deg']) <= 0.5


def test_cli_refusal_and_bad_options_exit_2(tmp_path, capsys):
    tight = _write(tmp_path, [[[-60, -20], [9, -20], [9, 40], [-60, 40], [-60, -20]]])
    assert cli.main(['plan', '--boundary', tight, '--implement-width', '16',
                     '--implement-offset', '2']) == 2
    err = capsys.readouterr().err
    assert 'outside the boundary at (' in err
    for argv, match in [
            (['--implement-width', '6'], 'needs --implement-offset'),
            (['--implement-offset', '1'], 'needs its width'),
            (['--implement-width', '6', '--implement-offset', '1', '--drawbar', '3'],
             'give one of them'),
            (['--boundary', str(tmp_path / 'missing.geojson')], 'No such file'),
            (['--boundary', _write(tmp_path, [[[0, 0], [1, 0]]])], 'closed ring')]:
        assert cli.main(['plan', *argv]) == 2
        assert match in capsys.readouterr().err
    bad = tmp_path / 'bad.geojson'
    bad.write_text('{"type": "Polygon", ', encoding='utf-8')
    assert cli.main(['plan', '--boundary', str(bad)]) == 2
    assert 'not JSON' in capsys.readouterr().err


def test_cli_without_footprint_options_is_unchanged(capsys):
    assert cli.main(['plan', '--json']) == 0
    data = json.loads(capsys.readouterr().out)
    assert 'clearance' not in data and 'swept' not in data
