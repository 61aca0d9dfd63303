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

"""The machine's footprint: rectangles, the trailer's kinematics and the swept areas."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest
from scipy.integrate import solve_ivp
import shapely

from headland_turns.core import footprint as fp
from headland_turns.core.curves import arc, straight
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import Vehicle
from headland_turns.core.turn import Turn
from paper import RMIN, SPEED


def _u(width=16.0):
    return plan_turn(TurnRequest('u', width, RMIN, SPEED))


def _omega():
    return plan_turn(TurnRequest('omega', 2.0, RMIN, SPEED, side='right'))


@pytest.mark.parametrize('make, match', [
    (lambda: fp.Body(-1.0, 1.0, 2.0), 'ahead'),
    (lambda: fp.Body(0.0, 0.0, 2.0), 'length > 0'),
    (lambda: fp.Body(1.0, 1.0, 0.0), 'body width'),
    (lambda: fp.Mounted(0.0, 1.0), 'implement width'),
    (lambda: fp.Mounted(6.0, math.nan), 'offset'),
    (lambda: fp.Trailed(6.0, 0.0), 'drawbar'),
    (lambda: fp.Trailed(6.0, 3.0, hitch=-0.1), 'hitch'),
    (lambda: fp.Machine(fp.Body(1, 1, 2), 'plough'), 'implement must be'),
])
def test_bad_footprints_are_refused_by_name(make, match):
    with pytest.raises(ValueError, match=match):
        make()


def test_default_body_wraps_the_papers_axles():
    body = fp.default_body()
    assert (body.ahead, body.behind, body.width) == pytest.approx((1.25, 1.3, 2.05))
    # Model I: OT on the rear axle.
    assert fp.default_body(Vehicle('I', ltf=2.5)).behind == pytest.approx(fp.REAR_OVERHANG)
    assert fp.machine_for(Vehicle('I', ltf=2.5)).rear_axle == 0.0


def test_rectangle_corners_about_the_pose():
    c = fp.rectangle_corners(np.array([1.0, 0.0]), np.array([2.0, 0.0]),
                             np.array([0.0, math.pi / 2]), behind=1.0, width=4.0, depth=2.0)
    # Heading +x, centre 1 m behind (1, 2): x from -1 to 1, y from 0 to 4.
    assert c[0] == pytest.approx(np.array([[1, 4], [-1, 4], [-1, 0], [1, 0]]))
    # Heading +y at the origin, centre at (0, -1): across is -x.
    assert c[1] == pytest.approx(np.array([[-2, 0], [-2, -2], [2, -2], [2, 0]]), abs=1e-12)


def _arc_turn(radius, length):
    return Turn('arc', (arc(length, 1.0 / radius),), {'P0': 0.0, 'E': length}, SPEED)


@pytest.mark.parametrize('radius, a, drawbar', [(6.0, 1.3, 3.0), (8.0, 0.8, 5.0),
                                                (10.0, 2.0, 2.0)])
def test_trailer_off_tracks_inside_to_the_steady_radius(radius, a, drawbar):
    turn = _arc_turn(radius, 12.0 * radius)
    path = fp.sample_path(turn, 0.02)
    hx, hy = path.x - a * np.cos(path.heading), path.y - a * np.sin(path.heading)
    ax, ay, _ = fp.trailer(hx, hy, 0.0, drawbar)
    r = np.hypot(ax[-1], ay[-1] - radius)
    assert r == pytest.approx(math.sqrt(radius ** 2 + a ** 2 - drawbar ** 2), abs=2e-3)


def _ivp_trailer(turn, a, drawbar, run_on=0.0):
    """Integrate d theta_t/ds = (sin psi - a kappa cos psi) / L along the exact turn."""
    total = turn.length + run_on
    s = np.linspace(0.0, total, 20001)
    smp = turn.at_s(np.minimum(s, turn.length))
    heading = np.where(s <= turn.length, smp.heading, turn.end_pose[2])
    kappa = np.where(s <= turn.length, smp.kappa, 0.0)
    x = np.where(s <= turn.length, smp.x, turn.end_pose[0]
                 + (s - turn.length) * math.cos(turn.end_pose[2]))
    y = np.where(s <= turn.length, smp.y, turn.end_pose[1]
                 + (s - turn.length) * math.sin(turn.end_pose[2]))

    def rhs(u, th):
        psi = np.interp(u, s, heading) - th
        return (np.sin(psi) - a * np.interp(u, s, kappa) * np.cos(psi)) / drawbar
    # rtol 1e-9 keeps the heading within ~1e-7 rad of a 1e-10 run (about 1 um at
    # the axle) for a sixth of the evaluations; max_step still sees every transition.
    sol = solve_ivp(rhs, (0.0, total), [heading[0]], t_eval=s, rtol=1e-9, atol=1e-11,
                    max_step=0.5)
    th = sol.y[0]
    hx, hy = x - a * np.cos(heading), y - a * np.sin(heading)
    return s, hx - drawbar * np.cos(th), hy - drawbar * np.sin(th), th, heading


@pytest.mark.parametrize('make', [_u, _omega])
def test_trailer_matches_solve_ivp_on_the_trailer_equation(make):
    turn = make()
    machine = fp.machine_for(None, fp.Trailed(6.0, 4.0, 0.5))
    swept = fp.sweep(turn, machine)
    s, ax, ay, th, _ = _ivp_trailer(turn, machine.hitch_offset, 4.0, fp.trailer_run_on(machine))
    got = np.interp(s, swept.path.s, swept.trailer_heading)
    # The sampling step keeps chords within 1 cm; headings agree to ~1e-3 rad.
    assert np.max(np.abs(got - th)) < 2e-3
    assert np.hypot(np.interp(s, swept.path.s, swept.implement_corners[:, :, 0].mean(axis=1))
                    - ax, np.interp(s, swept.path.s,
                                    swept.implement_corners[:, :, 1].mean(axis=1))
                    - ay).max() < 0.01


@settings(max_examples=40, deadline=None)
@given(psi=st.floats(math.radians(0.6), math.radians(80.0)), drawbar=st.floats(1.0, 8.0))
def test_run_in_length_settles_the_dragged_axle(psi, drawbar):
    s = fp.run_in_length(psi, drawbar)
    tol = min(fp.HEADING_TOL, math.asin(fp.LATERAL_TOL / drawbar))
    # Drag the axle behind a hitch on a straight for s, from an angle psi.
    line = np.linspace(0.0, s, 4001)
    _, ay, th = fp.trailer(line, np.zeros_like(line), -psi, drawbar)
    assert abs(th[-1]) == pytest.approx(tol, rel=1e-6)
    assert abs(ay[-1]) == pytest.approx(drawbar * math.sin(tol), rel=1e-6)
    # The decay is exponential with length constant L.
    assert math.tan(abs(th[len(th) // 2]) / 2) == pytest.approx(
        math.tan(psi / 2) * math.exp(-line[len(line) // 2] / drawbar), rel=1e-9)


def test_no_run_in_when_already_aligned():
    assert fp.run_in_length(math.radians(0.1), 4.0) == 0.0


def _dense_union(turn, machine, step):
    fine = fp.sweep(turn, machine, step=step)
    return [shapely.union_all(shapely.polygons(c)) for _, c in fine.parts]


def _directed(a, b, spacing=0.01):
    """Largest distance from a point of a (on its boundary, densified) to b."""
    pts = shapely.get_coordinates(shapely.segmentize(shapely.boundary(a), spacing))
    return float(shapely.distance(b, shapely.points(pts)).max())


@pytest.mark.parametrize('make, implement', [
    (_u, fp.Mounted(16.0, 2.0, 1.5)), (_omega, fp.Mounted(6.0, 1.5, 1.0)),
    (_u, fp.Trailed(12.0, 4.0, 0.5, 1.5))])
def test_swept_pieces_match_a_twenty_times_denser_union(make, implement):
    turn = make()
    machine = fp.machine_for(None, implement)
    swept = fp.sweep(turn, machine)
    assert shapely.is_valid(swept.pieces()).all()
    for (name, _), dense in zip(swept.parts, _dense_union(turn, machine, swept.step / 20)):
        union = shapely.union_all(swept.pieces(name))
        # The dense union misses up to half a fine step's motion at its corners
        # (<= 4 mm here); the pieces stay within the tolerance either way.
        assert _directed(dense, union, 0.03) <= swept.tol
        assert _directed(union, dense, 0.03) <= swept.tol


@pytest.mark.parametrize('make, implement', [
    (_u, fp.Trailed(12.0, 2.0, 1.5, 1.0)), (_omega, fp.Trailed(6.0, 4.0, 0.5, 1.5))])
def test_trailed_corners_keep_within_the_tolerance_of_their_chords(make, implement):
    # The trailed implement's sampling (chord_bounds on the turn, the
    # tractrix's bound on the straights after it): every corner's path,
    # followed twenty times finer, stays within tol of its chords (0.66 and
    # 0.77 cm here, the worst on the run-on; a quarter of chord_bounds'
    # bound would give 1.7 cm on the omega turn).
    turn, machine = make(), fp.machine_for(None, implement)
    swept = fp.sweep(turn, machine)
    fine = fp.sweep(turn, machine, step=swept.step / 20)
    for j in range(4):
        chords = shapely.LineString(swept.implement_corners[:, j])
        gap = shapely.distance(chords, shapely.points(fine.implement_corners[:, j]))
        assert gap.max() <= swept.tol


def test_hulls_of_consecutive_footprints_would_overfill():
    # Why the edge pieces: the hull of two footprints fills in where the
    # implement turns about a point near it (its inner tip at a U-turn).
    turn, machine = _u(), fp.machine_for(None, fp.Mounted(16.0, 2.0, 1.5))
    swept = fp.sweep(turn, machine)
    c = swept.implement_corners
    hulls = shapely.union_all(shapely.convex_hull(shapely.multipoints(
        np.concatenate((c[:-1], c[1:]), axis=1))))
    dense = _dense_union(turn, machine, swept.step / 20)[1]
    assert _directed(hulls, dense, 0.03) > 5 * swept.tol


def test_a_rectangle_turning_about_its_own_edge_sweeps_two_triangles():
    # A 4 m x 1 m rectangle turning by 0.2 rad about the middle of its front edge.
    corners = fp.rectangle_corners(np.zeros(2), np.zeros(2), np.array([0.0, 0.2]),
                                   behind=0.5, width=4.0, depth=1.0)
    quads, tris = fp._edge_pieces(corners[:1], corners[1:])
    assert len(tris) >= 2
    pieces = fp.pair_pieces(corners)
    assert shapely.is_valid(pieces).all()
    union = shapely.union_all(pieces)
    # Against the union of the rectangle at 2001 angles: equal but for the
    # chords of the corners' arcs, 2.24 m (1 - cos 0.1) = 1.1 cm deep at most.
    fine = np.linspace(0.0, 0.2, 2001)
    dense = shapely.union_all(shapely.polygons(fp.rectangle_corners(
        np.zeros_like(fine), np.zeros_like(fine), fine, behind=0.5, width=4.0, depth=1.0)))
    assert _directed(dense, union) <= 0.012
    assert _directed(union, dense) <= 0.012


@pytest.mark.parametrize('implement', [fp.Mounted(16.0, 2.0, 1.5), fp.Trailed(8.0, 3.0)])
def test_covers_hold_their_steps_pieces(implement):
    swept = fp.sweep(_u(), fp.machine_for(None, implement))
    for _, corners in swept.parts:
        covers = shapely.polygons(fp.pair_covers(corners, swept.tol))
        for i in range(0, len(corners) - 1, 7):
            assert shapely.covers(covers[i], fp.pair_pieces(corners, [i])).all()


def test_outline_distance_is_the_pieces_distance():
    swept = fp.sweep(_u(), fp.machine_for(None, fp.Mounted(16.0, 2.0, 1.5)))
    corners = swept.implement_corners
    pole = shapely.Point(5.0, 30.0).buffer(0.3)
    assert shapely.distance(fp.outline(corners), pole) == pytest.approx(
        shapely.distance(shapely.union_all(fp.pair_pieces(corners)), pole), abs=1e-9)


@pytest.mark.parametrize('make, implement, few', [
    (_u, fp.Trailed(6.0, 4.0, 0.5, 1.5), True), (_u, fp.Trailed(12.0, 2.0, 1.5, 1.0), False),
    (_u, fp.Mounted(16.0, 2.0, 1.5), False)])
def test_a_lean_outline_holds_the_swept_areas_boundary(make, implement, few):
    # The lean lines (the trailed implement's, Sweep.outlines) lie in the
    # union of the pieces and cover its boundary, so their distance to a pole
    # is the swept area's.  The front and rear edges they keep are few where
    # the implement does not turn about a point of itself, and many where it
    # does (its inner tip about the U-turn's centre).
    swept = fp.sweep(make(), fp.machine_for(None, implement))
    corners = swept.implement_corners
    lean = fp.outlines([corners], (0,))[0]
    area = shapely.union_all(fp.pair_pieces(corners))
    assert shapely.covers(area.buffer(1e-9), lean)
    assert shapely.covers(lean.buffer(1e-9), area.boundary)
    x0, y0, x1, y1 = area.bounds
    for x, y in ((x0 - 0.4, 0.5 * (y0 + y1)), (x1 + 0.3, y0), (0.5 * (x0 + x1), y1 + 0.2)):
        pole = shapely.Point(x, y).buffer(0.1)
        assert shapely.distance(lean, pole) == pytest.approx(shapely.distance(area, pole),
                                                             abs=1e-9)
    edges = shapely.get_num_geometries(lean) - 6
    assert (edges < len(corners) / 2) if few else (edges > len(corners) / 2)


def test_sampling_step_follows_the_chord_bound():
    turn = _u()
    small = fp.sampling_step(turn, fp.machine_for())
    wide = fp.sampling_step(turn, fp.machine_for(None, fp.Mounted(16.0, 2.0)))
    assert wide < small
    k, sigma = 1.0 / RMIN, 1.0 / RMIN ** 2
    b = fp.reach(fp.machine_for(None, fp.Mounted(16.0, 2.0)))
    assert wide == pytest.approx(math.sqrt(8 * fp.SWEEP_TOL / (k + (sigma + k * k) * b)))
    straight_turn = Turn('line', (straight(10.0),), {'P0': 0.0}, SPEED)
    assert fp.sampling_step(straight_turn, fp.machine_for()) == math.inf
    samples = fp.sample_path(turn, wide)
    assert np.isin(turn.segment_starts, samples.s).all()
    assert np.diff(samples.s).max() <= wide * (1 + 1e-12)


def test_too_fine_a_sampling_is_refused():
    with pytest.raises(ValueError, match='samples'):
        fp.sweep(_u(), fp.machine_for(), tol=1e-9)
