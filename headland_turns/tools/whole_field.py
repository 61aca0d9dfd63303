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
The whole-field demo's checks, figure, table and rosbag2 recording (issues 13, 14).

``field_demo --field FILE`` has the simulator work a WGS84 GeoJSON field
through ``core.field_plan``; ``--headland-angle DEG`` writes a rectangular
field whose headland edges run at DEG to the passes (``oblique_field``) and
works it the same way.  What is measured here comes from the driven track
(``sim_pose``), not from the planner's own checks:

- each turn's swept areas, from the pass end to where the machine is back on
  the next pass: the tractor's body and the implement as rectangles at every
  pose of the track (a trailed implement integrated behind its hitch with
  ``footprint.trailer``), joined by the quadrilaterals their edges sweep
  between poses (``footprint.pair_pieces``), and their clearance to the field
  polygon, obstacles included (``boundary.Boundary.clearance``; negative:
  outside, a violation);
- the closing error at the next pass: the simulator's for the reference
  point and, for a trailed implement, its axle's where the axle crosses the
  next pass's start line.

The run is recorded as a rosbag2 bag (metadata.yaml and one MCAP file) with
``rosbags``, imported only when recording.
"""

import dataclasses
from dataclasses import dataclass
import math
import pathlib
import shutil

import numpy as np
import shapely

from headland_turns.core.boundary import Boundary, Clearance
from headland_turns.core.footprint import (
    Machine, Mounted, PathSamples, rectangle_corners, Sweep, trailer, Trailed,
    trailer_run_on)
from headland_turns.core.frames import Pose2D, wrap_angle
from headland_turns.core.geodesy import LocalFrame, polygon_to_geojson
from headland_turns.core.kinematic_model import closing_error

#: Where the oblique test field lies (an invented field west of Lublin), deg.
OBLIQUE_ORIGIN = LocalFrame(22.4312, 51.2287)


def oblique_field(angle_deg: float, length: float = 150.0, across: float = 80.0) -> dict:
    """
    Return a WGS84 GeoJSON Feature: a field ``length`` x ``across`` m, its ends at ``angle_deg``.

    The long sides run east (the AB line); both headland edges make
    ``angle_deg`` with them (90: a rectangle, square headlands; less: a
    parallelogram with oblique ones).  ValueError outside [30, 150] deg.
    """
    if not (isinstance(angle_deg, (int, float)) and 30.0 <= angle_deg <= 150.0):
        raise ValueError(f'the headland angle must be within [30, 150] deg of the passes, '
                         f'got {angle_deg!r}')
    shift = across / math.tan(math.radians(angle_deg))
    x0, y0 = -0.5 * length - 0.5 * shift, -0.5 * across
    ring = [(x0, y0), (x0 + length, y0), (x0 + length + shift, y0 + across),
            (x0 + shift, y0 + across)]
    return polygon_to_geojson(shapely.Polygon(ring), OBLIQUE_ORIGIN,
                              f'oblique_{angle_deg:g}deg')


@dataclass(frozen=True)
class TrackSegment:
    """The driven poses (t s, x, y, yaw arrays, the map frame) of one turn and its run-in."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray


def poses_between(track: np.ndarray, t0: float, t1: float) -> TrackSegment:
    """Return the rows (t, x, y, yaw) of ``track`` with t0 <= t <= t1."""
    rows = track[(track[:, 0] >= t0 - 1e-9) & (track[:, 0] <= t1 + 1e-9)]
    return TrackSegment(rows[:, 0], rows[:, 1], rows[:, 2], np.unwrap(rows[:, 3]))


def implement_along(track: np.ndarray, machine: Machine) -> np.ndarray | None:
    """
    Return a trailed implement's axle (x, y, heading) at every pose of the whole track.

    It starts aligned behind the tractor at the first pose and is dragged by
    the hitch along the chords between poses; None for any other implement.
    """
    imp = machine.implement
    if not isinstance(imp, Trailed) or len(track) == 0:
        return None
    yaw = np.unwrap(track[:, 3])
    a = machine.hitch_offset
    hx, hy = track[:, 1] - a * np.cos(yaw), track[:, 2] - a * np.sin(yaw)
    ax, ay, th = trailer(hx, hy, float(yaw[0]), imp.drawbar)
    return np.column_stack((ax, ay, th))


def swept(seg: TrackSegment, machine: Machine, axle: np.ndarray | None) -> Sweep:
    """Return the Sweep of ``machine`` along the driven poses ``seg`` (the map frame)."""
    b = machine.body
    body = rectangle_corners(seg.x, seg.y, seg.yaw, 0.5 * (b.behind - b.ahead), b.width,
                             b.ahead + b.behind)
    imp = machine.implement
    if isinstance(imp, Mounted):
        corners = rectangle_corners(seg.x, seg.y, seg.yaw, imp.offset, imp.width, imp.depth)
    elif isinstance(imp, Trailed) and axle is not None:
        corners = rectangle_corners(axle[:, 0], axle[:, 1], axle[:, 2], 0.0, imp.width,
                                    imp.depth)
    else:
        corners = np.empty((0, 4, 2))
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(seg.x), np.diff(seg.y)))))
    step = float(np.max(np.diff(s))) if len(s) > 1 else 0.0
    return Sweep(body, corners, PathSamples(s, seg.x, seg.y, seg.yaw), step, 0.01)


def swept_area(sweep: Sweep) -> shapely.Geometry:
    """
    Return the union of every part's swept area, for the figure and the area outside.

    Each step's convex hull of a rectangle's two positions: the exact pieces'
    union costs seconds a turn, and the hulls overfill it only where a
    rectangle turns about a point near it (millimetres at 4 cm poses).
    """
    hulls = [shapely.convex_hull(shapely.multipoints(np.concatenate((c[:-1], c[1:]), axis=1)))
             for _, c in sweep.parts if len(c) > 1]
    return shapely.union_all(np.concatenate(hulls)) if hulls else shapely.Polygon()


@dataclass(frozen=True)
class TurnCheck:
    """
    One turn as driven: its clearance and its closing errors.

    ``clearance`` is the whole footprint's (m; < 0: outside the field or in an
    obstacle, at ``worst``), ``body`` and ``implement`` each part's;
    ``outside`` the swept area outside the field, m^2; ``lateral`` and
    ``heading`` the reference point's closing error (the simulator's),
    ``implement_lateral`` and ``implement_heading`` a trailed implement's
    (None otherwise); ``goal_error`` how far the turn's planned end is from
    the next pass start the pipeline gave, m; ``gap`` the largest distance
    between consecutive poses of the track it was measured on, m (sim_pose
    comes at 50 Hz, 4 cm apart at the turn's speed: more means poses were
    lost to a busy observer, and the swept area is joined over that chord).
    """

    number: int
    clearance: float
    body: float
    implement: float | None
    worst: tuple
    outside: float
    lateral: float
    heading: float
    implement_lateral: float | None
    implement_heading: float | None
    goal_error: float
    area: shapely.Geometry
    gap: float = 0.0


def _in_frame(polygon: shapely.Polygon, pose: Pose2D) -> shapely.Polygon:
    def local(xy):
        x, y, _ = pose.to_local(xy[:, 0], xy[:, 1], 0.0)
        return np.column_stack((x, y))
    return shapely.transform(polygon, local)


def _clearance(field: shapely.Polygon, sweep: Sweep, part: str, pass_end: Pose2D) -> Clearance:
    """Return a part's clearance, measured in the pass end's turn frame as Boundary wants."""
    boundary = Boundary(_in_frame(field, pass_end))
    local = _local_sweep(sweep, pass_end)
    c = boundary.clearance(local, part)
    x, y, _ = pass_end.apply(c.x, c.y, 0.0)
    return Clearance(c.distance, float(x), float(y))


def _local_sweep(sweep: Sweep, pose: Pose2D) -> Sweep:
    def corners(c):
        if not len(c):
            return c
        x, y, _ = pose.to_local(c[..., 0], c[..., 1], 0.0)
        return np.stack((x, y), axis=-1)
    return Sweep(corners(sweep.body_corners), corners(sweep.implement_corners), sweep.path,
                 sweep.step, sweep.tol)


def implement_closing(axle: np.ndarray, track: np.ndarray, t0: float, start: tuple):
    """Return a trailed axle's (lateral, heading) where it first crosses ``start``'s line."""
    idx = np.nonzero(track[:, 0] >= t0)[0]
    prev = None
    for i in idx:
        e = closing_error(start, axle[i, 0], axle[i, 1], axle[i, 2])
        if prev is not None and prev[1].along < 0.0 <= e.along:
            f = -prev[1].along / (e.along - prev[1].along)
            lat = prev[1].lateral + f * (e.lateral - prev[1].lateral)
            head = prev[1].heading + f * wrap_angle(e.heading - prev[1].heading)
            return float(lat), float(head)
        prev = (i, e)
    return None


def check_turns(plan, machine: Machine, track: np.ndarray, pass_ends: dict, results) -> list:
    """
    Return a TurnCheck per simulator turn result.

    ``track``: rows (t s, x, y, yaw) of sim_pose; ``pass_ends``: pass number ->
    its time, s (sim_status); ``results``: the simulator's SimTurn events.
    """
    field = plan.field.polygon
    # The simulator says a control tick's pose again with the grid's: once each.
    track = track[np.concatenate(([True], np.diff(track[:, 0]) > 0.0))] if len(track) else track
    axle = implement_along(track, machine)
    depth = machine.implement.depth if machine.implement is not None else 0.0
    run_on = trailer_run_on(machine) + 0.5 * depth
    out = []
    for r in results:
        t0 = pass_ends[r.turn_number]
        origin = t0 - r.start_offset
        t_cross = origin + r.duration + r.time_error
        speed = max(float(np.median(np.hypot(np.diff(track[:50, 1]), np.diff(track[:50, 2]))
                                    / np.diff(track[:50, 0]))), 0.1)
        t1 = t_cross + run_on / speed + 0.05
        if len(track) == 0 or track[-1, 0] < t1:
            raise ValueError(f'the track recorded ends at {track[-1, 0] if len(track) else 0:.2f} '
                             f's, before turn {r.turn_number} is over at {t1:.2f} s')
        rows = (track[:, 0] >= t0 - 1e-9) & (track[:, 0] <= t1)
        seg_axle = None if axle is None else axle[rows]
        seg = poses_between(track, t0, t1)
        sweep = swept(seg, machine, seg_axle)
        pass_end = Pose2D(*r.pass_end)
        body = _clearance(field, sweep, 'body', pass_end)
        imp = (_clearance(field, sweep, 'implement', pass_end)
               if len(sweep.implement_corners) else None)
        worst = body if imp is None or body.distance <= imp.distance else imp
        area = swept_area(sweep)
        goal = plan.goals[r.turn_number - 1].next_start
        gx, gy, _ = r.next_pass_start
        imp_close = (implement_closing(axle, track, t0, tuple(r.next_pass_start))
                     if axle is not None else None)
        out.append(TurnCheck(
            r.turn_number, worst.distance, body.distance,
            None if imp is None else imp.distance, (worst.x, worst.y),
            float(area.difference(field).area), r.lateral_error, r.heading_error,
            None if imp_close is None else imp_close[0],
            None if imp_close is None else imp_close[1],
            math.hypot(gx - goal.x, gy - goal.y), area,
            float(np.max(np.hypot(np.diff(seg.x), np.diff(seg.y)), initial=0.0))))
    return out


def format_checks(checks, trailed: bool) -> str:
    """Return the per-turn table: clearance, closing error (reference, implement), goal."""
    head = (f'{"turn":>4} {"clearance":>10} {"body":>8} {"implement":>10} {"outside":>8} '
            f'{"lateral":>9} {"heading":>9}')
    unit = f'{"":>4} {"[m]":>10} {"[m]":>8} {"[m]":>10} {"[m^2]":>8} {"[mm]":>9} {"[deg]":>9}'
    if trailed:
        head += f' {"impl lat":>9} {"impl head":>9}'
        unit += f' {"[mm]":>9} {"[deg]":>9}'
    head += f' {"goal":>8} {"pose gap":>8}'
    unit += f' {"[mm]":>8} {"[m]":>8}'
    lines = [head, unit]
    for c in checks:
        imp = '-' if c.implement is None else f'{c.implement:.3f}'
        line = (f'{c.number:>4} {c.clearance:>10.3f} {c.body:>8.3f} {imp:>10} '
                f'{c.outside:>8.3f} {c.lateral * 1e3:>+9.3f} {math.degrees(c.heading):>+9.4f}')
        if trailed:
            if c.implement_lateral is None:
                line += f' {"never":>9} {"":>9}'
            else:
                line += (f' {c.implement_lateral * 1e3:>+9.1f} '
                         f'{math.degrees(c.implement_heading):>+9.3f}')
        line += f' {c.goal_error * 1e3:>8.3f} {c.gap:>8.3f}'
        lines.append(line)
    return '\n'.join(lines)


# -- the figure ---------------------------------------------------------------------

def _fill(ax, geometry, **kw):
    for g in getattr(geometry, 'geoms', [geometry]):
        if isinstance(g, shapely.Polygon) and not g.is_empty:
            xy = np.asarray(g.exterior.coords)
            ax.fill(xy[:, 0], xy[:, 1], **kw)
            kw.pop('label', None)


def plot_whole_field(path, plan, checks, track: np.ndarray, paths, title: str):
    """Write the field's top view: boundary, obstacles, swaths, swept areas, track, violations."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    field = plan.field.polygon
    fig, ax = plt.subplots(figsize=(13, 9), layout='constrained')
    ext = np.asarray(field.exterior.coords)
    ax.plot(ext[:, 0], ext[:, 1], '-', color='tab:brown', lw=2.0, label='field boundary')
    for i, hole in enumerate(field.interiors):
        _fill(ax, shapely.Polygon(hole), color='tab:red', alpha=0.9,
              label='obstacle' if i == 0 else None)
    inner = np.asarray(plan.swaths.inner.exterior.coords)
    ax.plot(inner[:, 0], inner[:, 1], '--', color='tab:olive', lw=1.0,
            label=f'headland-shrunk boundary ({plan.swaths.headland:g} m)')
    for ring in plan.swaths.inner.interiors:
        xy = np.asarray(ring.coords)
        ax.plot(xy[:, 0], xy[:, 1], '--', color='tab:olive', lw=1.0)
    for i, p in enumerate(plan.passes):
        ax.plot([p.start.x, p.end.x], [p.start.y, p.end.y], '-', color='tab:green', lw=2.5,
                alpha=0.35, label='swaths worked' if i == 0 else None)
    for i, c in enumerate(checks):
        _fill(ax, c.area, color='tab:blue', alpha=0.25, lw=0,
              label='swept: tractor + implement' if i == 0 else None)
        bad = c.area.difference(field)
        if not bad.is_empty:
            _fill(ax, bad, color='red', alpha=1.0, label='violation')
    for i, xy in enumerate(paths):
        if len(xy):
            ax.plot(xy[:, 0], xy[:, 1], '-', color='tab:orange', lw=1.0,
                    label='planned turns' if i == 0 else None)
    if len(track):
        ax.plot(track[:, 1], track[:, 2], 'k-', lw=0.6, label='driven track')
    for c in checks:
        g = plan.goals[c.number - 1]
        ax.plot(g.next_start.x, g.next_start.y, 'x', color='tab:red', ms=5)
        ax.annotate(f'{c.number}: {c.clearance:.2f} m', (g.pass_end.x, g.pass_end.y),
                    textcoords='offset points', xytext=(4, 4), fontsize=7)
    ax.set(aspect='equal', xlabel='x east [m] (map, local ENU)', ylabel='y north [m]',
           title=title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc='best')
    fig.savefig(path, dpi=100)
    plt.close(fig)


# -- the bag ----------------------------------------------------------------------------

class BagRecorder:
    """
    A rosbag2 bag (rosbags' writer, MCAP storage) of serialized messages, stamped in sim time.

    ``record(topic, msgtype, data, stamp_ns)`` writes one CDR message;
    the connection of each topic is made on its first message.
    """

    def __init__(self, path) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import get_typestore, Stores
        self.path = pathlib.Path(path)
        if self.path.exists():
            shutil.rmtree(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._typestore = get_typestore(Stores.ROS2_JAZZY)
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._writer.open()
        self._connections: dict = {}
        self.counts: dict = {}
        self._last_ns = 0

    def record(self, topic: str, msgtype: str, data: bytes, stamp_ns: int | None = None):
        """Write one serialized message of ``topic``; without a stamp, at the latest one."""
        if stamp_ns:
            self._last_ns = max(self._last_ns, int(stamp_ns))
        conn = self._connections.get(topic)
        if conn is None:
            conn = self._writer.add_connection(topic, msgtype, typestore=self._typestore)
            self._connections[topic] = conn
        self._writer.write(conn, self._last_ns, bytes(data))
        self.counts[topic] = self.counts.get(topic, 0) + 1

    def close(self):
        """Finish the bag: its MCAP summary and metadata.yaml."""
        self._writer.close()


#: The planner's setpoint topics: the simulator counts what it received of each.
SETPOINT_TOPICS = ('reference', 'steering/commands', 'steering/front_left',
                   'steering/front_right', 'steering/rear_left', 'steering/rear_right')


def recording_problems(counts: dict, results, namespace: str) -> tuple:
    """
    Return what the bag lost: setpoints the simulator received but the bag has not, per topic.

    The simulator pairs the i-th message of every setpoint topic and reports
    each turn's count (``SimTurn.setpoints``); the recorder subscribes to
    the same publishers, so each topic's count in the bag must be their sum.
    """
    sent = sum(r.setpoints for r in results)
    prefix = namespace.rstrip('/') + '/'
    return tuple(f'the bag has {counts.get(prefix + t, 0)} messages of {t}, the simulator '
                 f'received {sent}' for t in SETPOINT_TOPICS if counts.get(prefix + t, 0) != sent)


def read_counts(path) -> dict:
    """Return the messages per topic of a rosbag2 bag, read back with rosbags' reader."""
    from rosbags.rosbag2 import Reader
    counts: dict = {}
    with Reader(pathlib.Path(path)) as reader:
        for conn, _, _ in reader.messages():
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


# -- the run ------------------------------------------------------------------------------

def machine_of(args, config: pathlib.Path) -> Machine:
    """Return the footprint the demo gives the planner: planner.yaml's machine, the implement."""
    import yaml
    from headland_turns.core.config import DEFAULTS, machine_from, node_parameters, vehicle_from
    from headland_turns.core.footprint import machine_for
    from headland_turns.tools.field_demo import implement_width
    with open(config / 'planner.yaml', encoding='utf-8') as f:
        values = dict(DEFAULTS, **node_parameters(yaml.safe_load(f)))
    if args.model:
        values['vehicle.model'] = args.model
    vehicle = vehicle_from(values)
    if args.implement == 'none':
        return machine_for(vehicle)
    values.update({'implement.type': args.implement, 'implement.width': implement_width(args),
                   'implement.offset': args.implement_offset,
                   'implement.drawbar': args.drawbar})
    return machine_from(values, vehicle)


def field_file(args, out: pathlib.Path) -> pathlib.Path:
    """Return the field file to work: ``--field``, or the ``--headland-angle`` one written."""
    import json
    if args.field is not None:
        return pathlib.Path(args.field).resolve()
    path = out.parent / f'{out.stem}_field.geojson'
    path.write_text(json.dumps({'type': 'FeatureCollection',
                                'features': [oblique_field(args.headland_angle)]}, indent=1),
                    encoding='utf-8')
    return path.resolve()


@dataclass(frozen=True)
class WholeFieldResult:
    """What the whole-field run measured: the checks, the bag's counts, pass/fail, why."""

    checks: tuple
    counts: dict
    bag: pathlib.Path | None
    ok: bool
    problems: tuple


def judge(checks, plan, tolerance: tuple, trailed: bool) -> tuple:
    """Return the problems of a worked field: a turn outside, a pass missed, a turn not driven."""
    lateral_tol, heading_tol = tolerance
    problems = []
    if len(checks) != len(plan.goals):
        problems.append(f'{len(checks)} of the {len(plan.goals)} turns were driven')
    for c in checks:
        if c.clearance < 0.0:
            problems.append(f'turn {c.number}: the swept area reaches {-c.clearance:.3f} m '
                            f'outside the field at ({c.worst[0]:.2f}, {c.worst[1]:.2f})')
        if abs(c.lateral) > lateral_tol or abs(c.heading) > heading_tol:
            problems.append(f'turn {c.number}: the next pass missed by {c.lateral * 1e3:+.1f} mm, '
                            f'{math.degrees(c.heading):+.3f} deg')
        if trailed and (c.implement_lateral is None or abs(c.implement_lateral) > 0.05
                        or abs(c.implement_heading) > math.radians(0.5)):
            what = ('never crossed' if c.implement_lateral is None else
                    f'{c.implement_lateral * 1e3:+.1f} mm, '
                    f'{math.degrees(c.implement_heading):+.3f} deg')
            problems.append(f'turn {c.number}: the trailed implement meets the next pass '
                            f'{what} (tolerance 50 mm, 0.5 deg)')
    return tuple(problems)


def run_whole_field(args) -> int:
    """Work a whole field (``--field`` or ``--headland-angle``); return the exit status."""
    import os
    import sys
    import time
    from headland_turns.core.field_plan import parse_ab, plan_field, read_field_file
    from headland_turns.core.follow import FollowOptions
    from headland_turns.tools import field_demo as fd
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    args.field_file = str(field_file(args, out))
    try:
        plan = plan_field(read_field_file(args.field_file), args.working_width, args.headland,
                          parse_ab(args.ab_line), args.first_swath, args.swaths or None)
        machine = machine_of(args, fd.config_dir())
    except ValueError as exc:
        print(f'field demo: {exc}', file=sys.stderr)
        return 2
    print(f'field {plan.field.name or args.field_file}: {plan.field.polygon.area / 1e4:.2f} ha, '
          f'{len(plan.field.polygon.interiors)} obstacle(s), {len(plan.swaths.swaths)} swaths '
          f'{args.working_width:g} m apart, headland {args.headland:g} m; working '
          f'{len(plan.passes)} passes, {len(plan.goals)} turns; implement {args.implement}',
          flush=True)
    env = fd.child_environment()
    for name in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_LOG_DIR', 'AMENT_PREFIX_PATH'):
        if name in env:
            os.environ[name] = env[name]
    bag = pathlib.Path(args.record) if args.record else out.parent / f'{out.stem}_bag'
    recorder = BagRecorder(bag)
    logs = (out.parent / f'{out.stem}_planner.log', out.parent / f'{out.stem}_sim.log')
    t0 = time.monotonic()
    try:
        run = fd.work_field(args, args.follow, logs, env, recorder)
    finally:
        recorder.close()
    if run.failure is not None:
        print(f'field demo FAILED: {run.failure}', file=sys.stderr, flush=True)
        return 1
    checks = check_turns(plan, machine, run.stamped, run.pass_ends, run.results)
    trailed = machine.trailed
    # The follower's own tolerance of a met next pass, as the planner runs it.
    tol: dict = {f.name: f.default for f in dataclasses.fields(FollowOptions)}
    miss_lateral, miss_heading = float(tol['miss_lateral']), float(tol['miss_heading'])
    problems = judge(checks, plan, (miss_lateral, miss_heading), trailed)
    if run.missed:
        problems = (f'turn {run.missed.turn_number} never reached the next pass: '
                    f'{run.missed_reason}',) + problems
    print(format_checks(checks, trailed))
    if checks:
        print(f'smallest clearance {min(c.clearance for c in checks):.3f} m; worst closing '
              f'error {max(abs(c.lateral) for c in checks) * 1e3:.3f} mm, '
              f'{math.degrees(max(abs(c.heading) for c in checks)):.4f} deg (follow tolerance '
              f'{miss_lateral * 1e3:g} mm, {math.degrees(miss_heading):g} deg)')
    counts = read_counts(bag)
    print(f'bag {bag}: ' + ', '.join(f'{t} {n}' for t, n in sorted(counts.items())))
    problems += recording_problems(counts, run.results, args.namespace)
    title = (f'{plan.field.name}: {len(plan.passes)} passes, {len(checks)} turns, implement '
             f'{args.implement}; ' + ('every turn inside, every next pass met' if not problems
                                      else f'{len(problems)} problem(s)'))
    plot_whole_field(out, plan, checks, run.stamped, run.paths, title)
    sim_time = run.done.sim_time if run.done else float('nan')
    print(f'{sim_time:.1f} s of field work simulated in {time.monotonic() - t0:.1f} s; '
          f'the field: {out}', flush=True)
    for line in problems:
        print(f'field demo FAILED: {line}', file=sys.stderr, flush=True)
    return 1 if problems else 0
