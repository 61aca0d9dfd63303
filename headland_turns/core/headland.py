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
Choosing the turn whose swept areas fit the headland: between the crop and the fence.

``fit_turn`` takes a request, the machine's footprint (``footprint``) and the
field boundary (``boundary``), and returns the shortest candidate turn whose
swept areas (body and implement) all stay inside the boundary with its
clearance margin, or refuses (ValueError) saying how far the best candidate's
footprint reaches outside and where.

The candidates (``candidate_turns``), tried shortest first:

1. the turn ``plan.plan_turn`` plans for the request (if it plans one);
2. every family's turn for the request's span (``families.family_half``
   within ``limits.curvature_bounds`` of the request's Rmin, speed, vehicle
   and limits, built by ``Half.turn`` at the request's speed and side,
   named ``auto:<family>``), the request's ``max_depth`` respected;
3. when auto may slow down (kind 'auto' with a minimum speed), auto again
   with its max depth cut to what the boundary leaves free ahead of the pass
   end (``Boundary.free_depth``, less the body's length ahead and the margin):
   a slower, shallower turn that keeps away from a fence ahead.

Duplicates (the same segments: the paper's U-turn is the u-arc at its
own sharpness) are tried once, under the first name.  A trailed
implement must end on the next pass's line (within 5 cm and 0.5 deg) where
its axle reaches the crop edge x = 0; a candidate that leaves it further
off gets a straight run-out and run-in d at both ends (``with_run_in``):
the turn is moved d deeper into the headland, so the implement has the
straight d + a + L cos(psi_tol) behind the tractor to settle in, with d from
``footprint.run_in_length``:

    d = max(0, L ln(tan(|psi_E|/2) / tan(psi_tol/2)) - a - L cos(psi_tol))

where psi_E is the implement's angle to the tractor where the turn ends, a
the hitch's distance behind OT and L the drawbar.  Lengths, depths and the
max depth are those of the turn with its run-in.
"""

from dataclasses import dataclass, replace
import math

import shapely

from headland_turns.core import families as fam
from headland_turns.core.boundary import Boundary, Clearance
from headland_turns.core.curves import straight
from headland_turns.core.footprint import (
    HEADING_TOL, LATERAL_TOL, Machine, run_in_length, SWEEP_TOL, sweep, Sweep, Trailed,
    trailer_end_angle)
from headland_turns.core.limits import curvature_bounds
from headland_turns.core.plan import plan_turn
from headland_turns.core.request import TurnRequest
from headland_turns.core.turn import Candidate, Turn

#: Relative slack on the max depth, as the planners allow.
_DEPTH_RTOL = 1e-12
#: The run-in aims this fraction of the alignment tolerances.
_TOL_SHRINK = 1.0 - 1e-6


@dataclass(frozen=True)
class Tried:
    """One candidate as tried: its kind, length and depth (m), run-in (m) and clearance."""

    kind: str
    length: float
    depth: float
    run_in: float
    clearance: Clearance | None
    fits: bool


@dataclass(frozen=True)
class Alignment:
    """
    A trailed implement where its axle reaches the crop edge, in the turn frame.

    ``lateral``: the axle's y minus the next pass's, m; ``heading``: the
    implement's heading minus the tractor's, rad.
    """

    lateral: float
    heading: float


@dataclass(frozen=True)
class Fit:
    """
    The chosen turn and what it sweeps.

    ``clearance`` is the whole footprint's (the smallest of ``body_clearance``
    and ``implement_clearance``, the latter None without an implement);
    ``run_in`` the straight added at each end for a trailed implement (m);
    ``alignment`` the trailed implement's at the crop edge (else None);
    ``tried`` every candidate in the order tried.  Without a boundary the
    clearances are None and ``tried`` is empty.
    """

    turn: Turn
    sweep: Sweep
    clearance: Clearance | None
    body_clearance: Clearance | None
    implement_clearance: Clearance | None
    run_in: float
    alignment: Alignment | None
    tried: tuple


def with_run_in(turn: Turn, machine: Machine, tol: float = SWEEP_TOL) -> tuple:
    """
    Return (the turn with a straight run-out and run-in d at its ends, d, psi_E).

    d = 0 (the same turn) unless the implement is trailed and needs it to
    settle on the next pass's line by the crop edge (module docstring).  The
    added straights' ends are the points R (run-out end) and R' (run-in
    start); P0 and E stay the pass end and the turn's end.
    """
    imp = machine.implement
    if not isinstance(imp, Trailed):
        return turn, 0.0, 0.0
    psi = trailer_end_angle(turn, machine, tol)
    d = _run_in_for(psi, machine)
    return _padded(turn, d), d, psi


#: A pose turn's run-in is a fixed point (the turn moved into the headland
#: changes a little with it): steps allowed, and the run-in's resolution, m.
_RUN_IN_STEPS = 8
_RUN_IN_RTOL = 1e-6


def _run_in_for(psi: float, machine: Machine) -> float:
    """Return the straight run-in d a trailed implement needs after a turn ending at psi, m."""
    imp = machine.implement
    assert isinstance(imp, Trailed)
    a, length = machine.hitch_offset, imp.drawbar
    # A hair inside the tolerances, so that rounding cannot land on them.
    psi_tol = _psi_tol(length) * _TOL_SHRINK
    return max(0.0, run_in_length(psi, length, LATERAL_TOL * _TOL_SHRINK,
                                  HEADING_TOL * _TOL_SHRINK) - a - length * math.cos(psi_tol))


def _padded(turn: Turn, d: float) -> Turn:
    """Return ``turn`` with a straight of d before and after it (R and R' name their ends)."""
    if d == 0.0:
        return turn
    points = {('R' if n == 'P0' else "R'" if n == 'E' else n): s + d
              for n, s in turn.points.items()}
    points.update(P0=0.0, E=turn.length + 2.0 * d)
    return Turn(turn.kind, (straight(d),) + turn.segments + (straight(d),), points,
                turn.speed, turn.info, turn.symmetric)


def _psi_tol(length: float) -> float:
    return HEADING_TOL if LATERAL_TOL >= length else min(HEADING_TOL,
                                                         math.asin(LATERAL_TOL / length))


def alignment(psi_end: float, run_in: float, machine: Machine) -> Alignment | None:
    """
    Return the trailed implement's offset and heading error at the crop edge.

    After the turn's end the hitch drives l = d + a + L cos(psi) straight
    until the axle is at x = 0, and tan(psi/2) = tan(psi_E/2) exp(-l/L)
    there; the fixed point in l converges in a few steps (cos psi ~ 1).
    """
    imp = machine.implement
    if not isinstance(imp, Trailed):
        return None
    a, length = machine.hitch_offset, imp.drawbar
    psi = psi_end
    for _ in range(50):
        travel = run_in + a + length * math.cos(psi)
        new = 2.0 * math.atan(math.tan(0.5 * psi_end) * math.exp(-travel / length))
        if abs(new - psi) < 1e-15:
            break
        psi = new
    # The axle is L behind the hitch at the tractor's heading minus psi.
    return Alignment(-length * math.sin(psi), -psi)


def _family_turns(request: TurnRequest) -> list:
    bounds = curvature_bounds(request.rmin, request.speed, request.vehicle, request.limits)
    halves = [h for h in (fam.family_half(name, bounds, request.span, request.rmin)
                          for name in fam.FAMILIES) if h is not None]
    # As the auto planner records them: the bounds and every family's size.
    found = tuple(Candidate(h.family, h.length, h.depth) for h in halves)
    return [replace(h, info=replace(h.info, bounds=bounds, candidates=found)).turn(
        request.speed, request.side, kind=f'auto:{h.family}') for h in halves]


def _shallower_auto(request: TurnRequest, machine: Machine, boundary: Boundary) -> list:
    if request.kind != 'auto' or request.min_speed is None:
        return []
    depth = boundary.free_depth() - machine.body.ahead - boundary.margin
    if not math.isfinite(depth) or depth <= 0.0 or (
            request.max_depth is not None and depth >= request.max_depth):
        return []
    try:
        return [plan_turn(replace(request, max_depth=depth))]
    except ValueError:
        return []


def candidate_turns(request: TurnRequest, machine: Machine, boundary: Boundary,
                    tol: float = SWEEP_TOL) -> tuple:
    """
    Return the candidates (module docstring) as (turn with run-in, run-in, psi_E), shortest first.

    Raises ValueError (plan_turn's, or naming the depth) if there are none.
    """
    turns, problems = [], []
    try:
        turns.append(plan_turn(request))
    except ValueError as exc:
        problems.append(str(exc))
    turns += _family_turns(request) + _shallower_auto(request, machine, boundary)
    seen, out = set(), []
    for turn in turns:
        key = tuple((round(g.length, 9), round(g.k1, 9), round(g.k2, 9))
                    for g in turn.segments)
        if key in seen:
            continue
        seen.add(key)
        longer, d, psi = with_run_in(turn, machine, tol)
        if request.max_depth is not None and longer.headland_depth > request.max_depth * (
                1.0 + _DEPTH_RTOL):
            problems.append(f'{turn.kind} needs a headland depth of '
                            f'{longer.headland_depth:.6g} m')
            continue
        out.append((longer, d, psi))
    if not out:
        raise ValueError('no candidate turn for the field boundary: ' + '; '.join(problems))
    # sorted is stable: on equal length plan_turn's turn comes first.
    return tuple(sorted(out, key=lambda c: c[0].length))


def _parts_clearance(boundary: Boundary, swept: Sweep) -> tuple:
    body = boundary.clearance(swept, 'body')
    imp = boundary.clearance(swept, 'implement') if len(swept.parts) > 1 else None
    worst = body if imp is None or body.distance <= imp.distance else imp
    return worst, body, imp


def fit_turn(request: TurnRequest, machine: Machine, boundary: Boundary | None,
             tol: float = SWEEP_TOL, report: bool = True) -> Fit:
    """
    Return the shortest candidate whose swept areas keep the margin inside the boundary.

    Raises ValueError if none fits, naming the candidate that came closest,
    how far its footprint reaches outside (or into the margin) and where.
    Without a boundary it is plan_turn's turn (with a trailed implement's
    run-in) and what it sweeps, its clearances None.  With ``report`` false
    (a node that only drives the turn) the candidates that did not fit
    before the one returned keep clearance None: how far they reach out is
    a search of its own (tens of ms), measured only for a refusal.
    """
    if boundary is None:
        return _unbounded(request, machine, tol)
    tried: list = []
    failed: list = []
    for turn, d, psi in candidate_turns(request, machine, boundary, tol):
        swept = sweep(turn, machine, tol)
        if boundary.fits(swept):
            if report:
                tried = [_tried(boundary, *f) for f in failed]
            worst, body, imp = _parts_clearance(boundary, swept)
            tried.append(Tried(turn.kind, turn.length, turn.headland_depth, d, worst, True))
            return Fit(turn, swept, worst, body, imp, d, alignment(psi, d, machine),
                       tuple(tried))
        failed.append((turn, d, swept))
        tried.append(Tried(turn.kind, turn.length, turn.headland_depth, d, None, False))
    tried, best = [], None
    for turn, d, swept in failed:
        worst, body, imp = _parts_clearance(boundary, swept)
        tried.append(Tried(turn.kind, turn.length, turn.headland_depth, d, worst, False))
        if best is None or worst.distance > best[1].distance:
            best = (turn, worst, 'body' if worst is body else 'implement')
    raise _refusal(boundary, tried, best)


def _tried(boundary: Boundary, turn: Turn, d: float, swept: Sweep) -> Tried:
    """Return a candidate that did not fit, with how far its footprint reaches out."""
    worst = _parts_clearance(boundary, swept)[0]
    return Tried(turn.kind, turn.length, turn.headland_depth, d, worst, False)


def fit_pose_turn(request: TurnRequest, goal: tuple, machine: Machine,
                  boundary: Boundary | None, tol: float = SWEEP_TOL,
                  report: bool = True) -> Fit:
    """
    Return the shortest turn to the next-pass pose ``goal`` whose swept areas fit the boundary.

    ``goal`` is (x, y, yaw) in the turn frame (``pose_turn.plan_pose_turn``,
    whose candidates are tried shortest first, each also kept off the crop
    edge and within the depth); a candidate fits when every swept area of
    ``machine`` keeps the boundary's margin inside it.  Without a boundary it
    is plan_pose_turn's turn and what it sweeps.  With a trailed implement
    the turn carries the straight run-out and run-in d that put the
    implement on the next pass where it starts (``_pose_with_run_in``).
    ``report`` as for ``fit_turn``: without it a refusal is planned once
    more, with it, to say how far out and where.
    """
    from headland_turns.core.pose_turn import plan_pose_turn
    tried: list = []
    passed: list = []   # the candidate that fitted: its segments, sweep and clearances

    def fits(turn: Turn):
        assert boundary is not None   # only given as a check with a boundary
        swept = sweep(turn, machine, tol)
        ok = boundary.fits(swept)
        if not (ok or report):
            tried.append(Tried(turn.kind, turn.length, turn.headland_depth, 0.0, None, False))
            return 'the footprint does not fit the boundary'
        parts = _parts_clearance(boundary, swept)
        tried.append(Tried(turn.kind, turn.length, turn.headland_depth, 0.0, parts[0], ok))
        if ok:
            passed[:] = [turn.segments, swept, parts]
            return None
        return f'the footprint is {_where(parts[0], boundary.margin)}'
    check = None if boundary is None else fits
    try:
        if machine.trailed:
            turn, d, psi = _pose_with_run_in(request, goal, machine, tol, check)
            _require_depth(request, turn, d)
            aligned = alignment(psi, d, machine)
        else:
            x, y, yaw = goal
            turn, d, aligned = plan_pose_turn(request, x, y, yaw, fits=check), 0.0, None
    except ValueError:
        if report or boundary is None:
            raise
        # Refused: once more, measuring how far each footprint reaches out.
        return fit_pose_turn(request, goal, machine, boundary, tol, report=True)
    if boundary is None:
        return Fit(turn, sweep(turn, machine, tol), None, None, None, d, aligned, ())
    # plan_pose_turn returns only a turn the check passed, the last one it passed.
    if passed and passed[0] == turn.segments:
        _, swept, (worst, body, imp) = passed
    else:
        swept = sweep(turn, machine, tol)
        worst, body, imp = _parts_clearance(boundary, swept)
    return Fit(turn, swept, worst, body, imp, d, aligned, tuple(tried))


def _pose_with_run_in(request: TurnRequest, goal: tuple, machine: Machine, tol: float,
                      fits) -> tuple:
    """
    Return (the turn to ``goal`` with a trailed implement's run-out and run-in d, d, psi_E).

    As ``with_run_in`` for a width: the pass end and the goal are both moved
    d into the headland (ahead along the pass, back along the next one), the
    turn is planned between them, kept off the crop edge the original pair
    defines, and the straights are added.  A longer run-in moves the goal
    and so the turn's end angle a little: d is the fixed point, a few plans.
    """
    from headland_turns.core.pose_turn import CropEdge, plan_pose_turn
    x, y, yaw = goal
    c, s = math.cos(yaw), math.sin(yaw)
    d = 0.0
    if fits is not None:
        # The turn without a run-in only guesses d from its end angle:
        # checked against the boundary, it cost a sweep of a turn never
        # driven (half of what a trailed implement's footprint cost per turn
        # of the shipped field, bench_field_turns).  Every plan below is
        # checked, the one returned included.
        need = _run_in_for(trailer_end_angle(plan_pose_turn(request, x, y, yaw), machine, tol),
                           machine)
        d = _past(need) if need > 0.0 else 0.0
    for _ in range(_RUN_IN_STEPS):
        # The inner turn's frame is the turn frame moved d ahead along the pass.
        # An aligned goal stays aligned (x = 0): the default edge, x = 0, is
        # stricter than x = -d, and lets plan_turn plan it as for a width.
        inner_x = x - d * c - d
        edge = None if d == 0.0 or (x == 0.0 and inner_x == 0.0) else CropEdge(-d, 0.0, x - d, y)
        inner = plan_pose_turn(request, inner_x, y - d * s, yaw, edge=edge,
                               fits=None if fits is None else (
                                   lambda t, d=d: fits(_padded(t, d))))
        psi = trailer_end_angle(inner, machine, tol)
        need = _run_in_for(psi, machine)
        if need <= d:
            return _padded(inner, d), d, psi
        d = _past(need)
    raise ValueError(f'the run-in of the trailed implement to this next-pass pose did not '
                     f'settle in {_RUN_IN_STEPS} plans (last {d:.6g} m): give the width, or a '
                     f'pose with more room')


def _past(need: float) -> float:
    """Return the next run-in to plan for: ``need`` and the run-in's resolution beyond it, m."""
    return need * (1.0 + _RUN_IN_RTOL) + _RUN_IN_RTOL


def _require_depth(request: TurnRequest, turn: Turn, d: float) -> None:
    if request.max_depth is not None and turn.headland_depth > request.max_depth * (
            1.0 + _DEPTH_RTOL):
        raise ValueError(f'max headland depth: with the run-in of {d:.6g} m its trailed '
                         f'implement needs, the {turn.kind} turn needs {turn.headland_depth:.6g} '
                         f'm, more than the limit of {request.max_depth:.6g} m')


def _unbounded(request: TurnRequest, machine: Machine, tol: float) -> Fit:
    turn, d, psi = with_run_in(plan_turn(request), machine, tol)
    _require_depth(request, turn, d)
    return Fit(turn, sweep(turn, machine, tol), None, None, None, d,
               alignment(psi, d, machine), ())


def _where(c: Clearance, margin: float) -> str:
    if c.distance < 0.0:
        return f'{-c.distance:.3f} m outside the boundary at ({c.x:.3f}, {c.y:.3f})'
    return (f'{c.distance:.3f} m from the boundary at ({c.x:.3f}, {c.y:.3f}), '
            f'{margin - c.distance:.3f} m inside the margin of {margin:.3g} m')


def _refusal(boundary: Boundary, tried: list, best) -> ValueError:
    turn, worst, part = best
    others = '; '.join(f'{t.kind} {t.length:.2f} m: {_where(t.clearance, boundary.margin)}'
                       for t in tried if t.clearance is not None)
    return ValueError(
        f'no candidate turn keeps the machine inside the field boundary (clearance margin '
        f'{boundary.margin:.3g} m): the closest, {turn.kind} ({turn.length:.3f} m), has its '
        f'{part} {_where(worst, boundary.margin)}; tried {len(tried)}: {others}')


def swept_figures(swept: Sweep) -> dict:
    """Return the swept areas' figures: area (m^2) and extent (m) of the body and the implement."""
    out = {}
    for name, _ in swept.parts:
        union = shapely.union_all(swept.pieces(name))
        x0, y0, x1, y1 = union.bounds
        out[name] = {'area': float(union.area), 'min_x': x0, 'max_x': x1, 'min_y': y0,
                     'max_y': y1}
    return out
