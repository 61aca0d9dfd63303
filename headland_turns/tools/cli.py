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
Command line: ``python -m headland_turns plan | sweep | algorithm1``.

``plan`` plans one of the paper's turns, or with ``--turn auto`` the shortest
smooth turn within Rmin, the steering limits and the headland depth, and
prints a summary, JSON, a CSV of the sampled profiles, or a figure sheet.
``sweep`` tabulates and plots length, depth, duration and peak steering rate
against the working width for the auto turn, the paper's and the classical
turns.  ``algorithm1`` runs the paper's Algorithm 1.

The machine and the turn are configured as the planner node is, through
``core.config``: its defaults (the paper's tractor, section 3, with its
steering limits of 0.6 rad and 1.0 rad/s), then a ROS parameter file such as
``config/planner.yaml`` (``--config``, read as the node reads it: margin,
lag and limits included), then explicit options.  So ``plan --config FILE``
plans the turn the node plans for that file.  ``plan``'s own conveniences
without --config, for what no option gives: the paper's U-turn, its working
width for the turn type and its side (see CLI_TURN); ``--no-limits`` and
``--min-speed`` have no node parameter.
"""

import argparse
import csv
from dataclasses import replace
import json
import math
import sys
from typing import cast

import numpy as np
import yaml

from headland_turns.tools import sweep as sw
from headland_turns.core import width as width_solve
from headland_turns.core.analysis import absurdities, curvature_jumps, profiles, with_passes
from headland_turns.core.auto import max_auto_speed
from headland_turns.core.boundary import boundary_from_geojson
from headland_turns.core.config import (
    DEFAULTS, first_side, node_parameters, PLANNER_NODE, request, Settings, settings_from,
    with_defaults)
from headland_turns.core.footprint import Body, default_body, machine_for, Mounted, Trailed
from headland_turns.core.frames import Pose2D
from headland_turns.core.headland import fit_pose_turn, fit_turn, swept_figures
from headland_turns.core.limits import (
    advise_speed, curvature_bounds, limit_violations, peak_curvature, peak_wheel_angle,
    peak_wheel_rate)
from headland_turns.core.plan import SIDES, TURN_KINDS, plan_turn
from headland_turns.core.pose_turn import plan_pose_turn
from headland_turns.core.validation import require_within
from headland_turns.tools.report import (
    CSV_COLUMNS, finite_or_none, format_summary, profile_table, summary)

#: The paper's Rmin and speed (section 3) for ``algorithm1``, from the one table.
PAPER = {'rmin': DEFAULTS['vehicle.rmin'], 'speed': DEFAULTS['turn.speed']}
#: Option (argparse dest) -> the planner parameter it sets.
OPTIONS = {'turn': 'turn.type', 'width': 'turn.width', 'rmin': 'vehicle.rmin',
           'speed': 'turn.speed', 'side': 'turn.side', 'skip': 'turn.skip',
           'model': 'vehicle.model', 'ltf': 'vehicle.ltf', 'ltr': 'vehicle.ltr',
           'btf': 'vehicle.btf', 'btr': 'vehicle.btr', 'max_angle': 'vehicle.max_steering_angle',
           'max_rate': 'vehicle.max_steering_rate', 'max_depth': 'turn.max_depth',
           'design_rate_fraction': 'turn.design_rate_fraction', 'objective': 'turn.objective',
           'max_length': 'turn.max_length'}

# CLI-only conveniences of ``plan`` without --config, for what no option
# gives: the paper's U-turn rather than the node's 'auto', the paper's working
# width for the turn type, and the side the paper draws it on.  With --config
# the file and the node's defaults decide, so the CLI plans the node's turn;
# ``sweep`` always takes the node's defaults.  Everything else, limits
# included, is always the node's default.
#: Turn type of ``plan`` when none is given.
CLI_TURN = 'u'
#: The paper's working widths for each turn type (U-turn 16 m, Omega-turn 2 m).
PAPER_WIDTH = {'u': 16.0, 'omega': 2.0, 'classic-u': 16.0, 'classic-omega': 2.0,
               'auto': 16.0}
#: The paper's side for each turn type: the Omega-turn ends on the right.
PAPER_SIDE = {'omega': 'right', 'classic-omega': 'right'}
#: The sample period ``--dt`` may be within these, s.
DT_RANGE = (1e-4, 1.0)
#: At most this many samples in the CSV or the figure sheet.
MAX_SAMPLES = 10 ** 6
#: The default machine's steering limits, rad/s and rad: what --no-limits warns against.
DEFAULT_MAX_RATE = cast(float, DEFAULTS['vehicle.max_steering_rate'])
DEFAULT_MAX_ANGLE = cast(float, DEFAULTS['vehicle.max_steering_angle'])


def _add_machine_options(p):
    """Add the options that describe the machine, its limits and the turn."""
    p.add_argument('--config', help="ROS parameter file, read as the planner node reads it")
    p.add_argument('--rmin', type=float, help='minimum turning radius, m')
    p.add_argument('--speed', type=float, help='turn speed, m/s')
    p.add_argument('--side', choices=SIDES, help='side of the next pass')
    p.add_argument('--skip', type=int, help='the next pass is SKIP working widths away')
    p.add_argument('--model', choices=('I', 'II'), help='steering model')
    for name in ('ltf', 'ltr', 'btf', 'btr'):
        p.add_argument(f'--{name}', type=float, help=f'{name.upper()}, m')
    angle = p.add_mutually_exclusive_group()
    angle.add_argument('--max-angle', type=float, help='largest wheel steering angle, rad')
    angle.add_argument('--max-angle-deg', type=float, help='the same in degrees')
    rate = p.add_mutually_exclusive_group()
    rate.add_argument('--max-rate', type=float, help='largest wheel steering rate, rad/s')
    rate.add_argument('--max-rate-deg', type=float, help='the same in deg/s')
    p.add_argument('--no-limits', action='store_true',
                   help="plan without steering limits (default: the node's, 0.6 rad and "
                        "1.0 rad/s, or those of --config)")
    p.add_argument('--max-depth', type=float,
                   help='headland depth available past the pass-end line, m')
    p.add_argument('--design-rate-fraction', type=float, dest='design_rate_fraction',
                   help='auto: fraction of the max steering rate turns are planned to, (0, 1]')
    p.add_argument('--objective', choices=('shortest', 'gentlest'),
                   help='auto: the shortest turn, or the gentlest within the budgets')
    p.add_argument('--max-length', type=float, help='auto: longest turn allowed, m')


def _add_footprint_options(p):
    """Add the options of the machine's footprint and the field boundary (``plan``)."""
    g = p.add_argument_group('footprint and field boundary (issue 14)')
    g.add_argument('--boundary', metavar='FILE.geojson',
                   help='field boundary: a GeoJSON Polygon in metres in the turn frame (pass '
                        'end at the origin, heading +x, crop at x < 0), holes = obstacles; '
                        'the shortest candidate turn whose swept areas fit is planned')
    g.add_argument('--boundary-margin', type=float, default=0.0,
                   help='clearance every swept area keeps from the boundary, m (default 0)')
    g.add_argument('--implement-width', type=float, help='implement width, m')
    g.add_argument('--implement-offset', type=float,
                   help='mounted implement: its centre is this far behind the reference point, m')
    g.add_argument('--implement-depth', type=float, default=1.0,
                   help='implement length along the heading, m (default 1)')
    g.add_argument('--drawbar', type=float,
                   help='trailed implement: drawbar length from the hitch to its axle, m')
    g.add_argument('--hitch', type=float, default=0.5,
                   help='trailed implement: hitch distance behind the rear axle, m (default 0.5)')
    for name, what in (('ahead', 'length ahead of'), ('behind', 'length behind'),
                       ('width', 'width across')):
        g.add_argument(f'--body-{name}', type=float,
                       help=f'tractor body {what} the reference point, m (default: the axles '
                            'with overhangs, footprint.default_body)')
    g.add_argument('--sweep-tol', type=float, default=0.01,
                   help='largest error of the swept areas from sampling, m (default 0.01)')


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``python -m headland_turns``."""
    parser = argparse.ArgumentParser(prog='python -m headland_turns', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='command', required=True)

    plan = sub.add_parser('plan', help='plan a headland turn')
    plan.add_argument('--turn', choices=TURN_KINDS,
                      help="turn type (default u without --config, unlike the node's auto)")
    plan.add_argument('--width', type=float,
                      help="working width Wset, m (default without --config: the paper's, "
                           "16 m, omega 2 m)")
    _add_machine_options(plan)
    plan.add_argument('--min-speed', type=float,
                      help='auto: may slow down to this speed to fit --max-depth, m/s')
    plan.add_argument('--to', type=float, nargs=3, metavar=('X', 'Y', 'YAW'),
                      help='auto: the next pass starts at this pose (m, m, rad) in the '
                           'pass-end frame; it wins over --width and --side')
    plan.add_argument('--pose', type=float, nargs=3, metavar=('X', 'Y', 'YAW'),
                      help='pass-end pose (m, m, rad): CSV in the world frame')
    plan.add_argument('--json', action='store_true', help='print the JSON summary')
    plan.add_argument('--csv', metavar='FILE', help='write sampled profiles')
    plan.add_argument('--dt', type=float, default=0.01, help='CSV sample period, s')
    plan.add_argument('--plot', metavar='FILE.png', help='write the figure sheet')
    _add_footprint_options(plan)

    swp = sub.add_parser('sweep', help='auto against the paper\'s turns over a width range')
    swp.add_argument('--widths', default='0.5:40:0.5', metavar='A:B:STEP',
                     help='working widths, m (default 0.5:40:0.5)')
    swp.add_argument('--kinds', default=','.join(sw.SWEEP_KINDS),
                     help=f'comma-separated turn types (default {",".join(sw.SWEEP_KINDS)})')
    _add_machine_options(swp)
    swp.add_argument('--json', action='store_true', help='print rows as JSON')
    swp.add_argument('--csv', metavar='FILE', help='write the rows as CSV')
    swp.add_argument('--plot', metavar='FILE.png', help='write the sweep figure')
    swp.add_argument('--stagger', nargs=3, metavar=('A', 'B', 'N'),
                     help='sweep the next pass\'s pose: N staggers from A to B m along the '
                          'pass (auto only, issue 13; default 0)')
    swp.add_argument('--angle-deg', nargs=3, metavar=('A', 'B', 'N'),
                     help='sweep the next pass\'s pose: N headings from pi + A to pi + B '
                          'deg (auto only; default 0)')

    alg = sub.add_parser('algorithm1', help="the paper's Algorithm 1 for theta")
    alg.add_argument('--theta-init', type=float, default=9.0, help='deg')
    alg.add_argument('--dtheta', type=float, default=1.0, help='deg')
    alg.add_argument('--width', type=float, default=2.0, help='Wset, m')
    alg.add_argument('--rmin', type=float, default=PAPER['rmin'], help='m')
    alg.add_argument('--speed', type=float, default=PAPER['speed'], help='m/s')
    alg.add_argument('--json', action='store_true')
    return parser


def load_config(path: str) -> dict:
    """
    Return the planner's dotted names from a ROS parameter file.

    The file is read as rclpy reads it for the planner node
    ``/headland_planner`` (``core.config.node_parameters``).
    """
    with open(path, encoding='utf-8') as f:
        return node_parameters(yaml.safe_load(f), PLANNER_NODE)


def parameter_values(args, conveniences=False) -> dict:
    """
    Return the planner's parameter values: options, then --config, then the defaults.

    With ``conveniences`` (``plan``) and no --config, a turn type, width and
    side that no option gives are the paper's (CLI_TURN, PAPER_WIDTH,
    PAPER_SIDE) rather than the node's defaults.
    """
    given = load_config(args.config) if args.config else {}
    given = {k: v for k, v in given.items() if k in DEFAULTS}
    if getattr(args, 'max_angle_deg', None) is not None:
        given['vehicle.max_steering_angle'] = math.radians(args.max_angle_deg)
    if getattr(args, 'max_rate_deg', None) is not None:
        given['vehicle.max_steering_rate'] = math.radians(args.max_rate_deg)
    for dest, name in OPTIONS.items():
        if getattr(args, dest, None) is not None:
            given[name] = getattr(args, dest)
    if conveniences and not args.config:
        kind = given.setdefault('turn.type', CLI_TURN)
        given.setdefault('turn.width', PAPER_WIDTH.get(kind, DEFAULTS['turn.width']))
        given.setdefault('turn.side', PAPER_SIDE.get(kind, 'left'))
    return with_defaults(given)


def resolve(args, conveniences=False) -> Settings:
    """Return the validated Settings of ``args``, as the node would have them."""
    if args.no_limits and any(getattr(args, k, None) is not None for k in
                              ('max_angle', 'max_angle_deg', 'max_rate', 'max_rate_deg')):
        raise ValueError('--no-limits plans without steering limits; give it or '
                         '--max-angle/--max-rate, not both')
    # No trial plan: ``plan`` plans at once (with --min-speed, which the trial
    # lacks), and ``sweep`` plans many widths, each failing on its own.
    return settings_from(parameter_values(args, conveniences), limited=not args.no_limits,
                         trial=False)


def _inputs(s: Settings, side: str) -> dict:
    """Return the inputs echoed by the JSON summary, in the CLI's short names."""
    v, lim = s.vehicle, s.limits
    return {'width': s.width, 'rmin': s.rmin, 'speed': s.speed, 'side': side,
            'model': v.model, 'ltf': v.ltf, 'ltr': v.ltr, 'btf': v.btf, 'btr': v.btr,
            'skip': s.skip, 'max_angle': lim.max_angle if lim else None,
            'max_rate': lim.max_rate if lim else None, 'max_depth': s.max_depth,
            'curvature_margin': s.curvature_margin, 'steering_lag': s.steering_lag,
            'design_rate_fraction': s.design_rate_fraction, 'objective': s.objective,
            'max_length': s.max_length}


def run_plan(args) -> int:
    """Run the ``plan`` command: check everything first, then print and write."""
    dt = require_within('--dt (sample period)', args.dt, *DT_RANGE, unit='s')
    s = resolve(args, conveniences=True)
    side = first_side(s)
    # The node's request; --min-speed is the CLI's own.
    req = replace(request(s, side), min_speed=args.min_speed)
    fit = None
    if args.to is not None:
        turn, req, side, fit = _plan_to(args, s, req)
    else:
        fit = _fit(args, s, req)
        turn = fit.turn if fit else plan_turn(req)
    vehicle = s.vehicle
    vehicle.check_curvature(peak_curvature(turn.segments))
    _refuse_broken_limits(turn, s, req)
    if args.csv or args.plot:
        _check_samples(turn, dt)
    data = summary(turn, vehicle, _inputs(s, side))
    if args.to is not None:
        data['inputs']['to'] = list(args.to)
    # With --to, auto's depth advice (for an aligned width) does not apply.
    data.update(_limit_report(turn, req if args.to is None else replace(req, max_depth=None),
                              s.rmin))
    if fit:
        data.update(_footprint_report(fit, args))
    table = None
    if args.csv:
        prof = profiles(turn, vehicle, with_passes(turn, turn.sample(dt), dt))
        table = profile_table(prof, Pose2D(*args.pose) if args.pose else None)
    print(json.dumps(data, indent=2) if args.json else
          format_summary(data) + _format_limit_report(data) + _format_footprint(data))
    for warning in _plan_warnings(turn, s, req.span):
        print(f'warning: {warning}', file=sys.stderr)
    if table is not None:
        np.savetxt(args.csv, table, delimiter=',', header=','.join(CSV_COLUMNS), comments='',
                   fmt='%.12g')
    if args.plot:
        from headland_turns.tools.plotting import plot_turn
        plot_turn(turn, vehicle, args.plot, dt=dt)
    return 0


def _plan_to(args, s: Settings, req):
    """
    Plan ``plan --to X Y YAW``: the auto turn to the next pass's start pose.

    Returns (turn, the request as planned, its side, the footprint's Fit or
    None): the width is the pose's lateral offset |Y| and the side its
    sign, whatever --width and --side said, so the summary echoes the
    pose's own.  With --boundary (or a footprint option) the shortest
    candidate whose swept areas keep inside the boundary is the turn
    (``headland.fit_pose_turn``).
    """
    if req.kind != 'auto':
        raise ValueError(f"--to plans turn type 'auto' (give --turn auto), got {req.kind!r}")
    x, y, yaw = args.to
    side = 'left' if y >= 0.0 else 'right'
    machine = _machine(args, s)
    fit = None
    if machine is None:
        turn = plan_pose_turn(req, x, y, yaw)
    else:
        fit = fit_pose_turn(req, (x, y, yaw), machine, _boundary(args), args.sweep_tol)
        turn = fit.turn
    return turn, replace(req, width=abs(y), skip=1, side=side), side, fit


def _machine(args, s: Settings):
    """Return the footprint the options give, or None without any footprint option."""
    body_given = any(getattr(args, f'body_{n}') is not None for n in ('ahead', 'behind', 'width'))
    if args.implement_offset is not None and args.drawbar is not None:
        raise ValueError('--implement-offset is for a mounted implement and --drawbar for a '
                         'trailed one; give one of them')
    implement = None
    if args.implement_offset is not None or args.drawbar is not None:
        if args.implement_width is None:
            raise ValueError('an implement needs its width: give --implement-width')
        implement = (Mounted(args.implement_width, args.implement_offset, args.implement_depth)
                     if args.drawbar is None else
                     Trailed(args.implement_width, args.drawbar, args.hitch, args.implement_depth))
    elif args.implement_width is not None:
        raise ValueError('--implement-width needs --implement-offset (mounted) or --drawbar '
                         '(trailed)')
    if implement is None and not body_given and args.boundary is None:
        return None
    body = default_body(s.vehicle)
    body = Body(*(b if a is None else a for a, b in (
        (args.body_ahead, body.ahead), (args.body_behind, body.behind),
        (args.body_width, body.width))))
    return machine_for(s.vehicle, implement, body)


def _fit(args, s: Settings, req):
    """Return the fitted turn (``headland.Fit``) of the footprint options, or None."""
    machine = _machine(args, s)
    if machine is None:
        return None
    return fit_turn(req, machine, _boundary(args), args.sweep_tol)


def _boundary(args):
    """Return the field boundary of --boundary (``boundary.Boundary``), or None."""
    if args.boundary is None:
        return None
    with open(args.boundary, encoding='utf-8') as f:
        try:
            data = json.load(f)
        except json.JSONDecodeError as exc:
            raise ValueError(f'--boundary {args.boundary}: not JSON: {exc}') from None
    try:
        return boundary_from_geojson(data, args.boundary_margin)
    except ValueError as exc:
        raise ValueError(f'--boundary {args.boundary}: {exc}') from None


def _footprint_report(fit, args) -> dict:
    """Return the JSON's ``clearance`` (m, negative outside; null: no boundary) and ``swept``."""
    swept = fit.sweep
    figures = swept_figures(swept)
    for name, c in (('body', fit.body_clearance), ('implement', fit.implement_clearance)):
        if name in figures:
            figures[name]['clearance'] = None if c is None else c.distance
            figures[name]['nearest'] = None if c is None else [c.x, c.y]
    out = {'tolerance': swept.tol, 'step': swept.step, 'run_in': fit.run_in, **figures}
    if swept.trailer_heading is not None:
        out['peak_hitch_angle_deg'] = math.degrees(swept.peak_hitch_angle)
    if fit.alignment is not None:
        out['alignment'] = {'lateral': fit.alignment.lateral,
                            'heading_deg': math.degrees(fit.alignment.heading)}
    if fit.tried:
        out['margin'] = args.boundary_margin
        out['tried'] = [{'turn': t.kind, 'length': t.length, 'depth': t.depth,
                         'run_in': t.run_in, 'clearance': t.clearance.distance, 'fits': t.fits}
                        for t in fit.tried]
    return {'clearance': None if fit.clearance is None else fit.clearance.distance,
            'swept': out}


def _format_footprint(data) -> str:
    """Format the additions of ``_footprint_report`` for the terminal."""
    if 'swept' not in data:
        return ''
    sw_, lines = data['swept'], []
    if data['clearance'] is not None:
        lines.append(f"  clearance from the field boundary {data['clearance']:.3f} m "
                     f"(margin {sw_['margin']:g} m); tried "
                     + ', '.join(f"{t['turn']} {t['clearance']:+.3f} m" for t in sw_['tried']))
    for name in ('body', 'implement'):
        if name in sw_:
            f = sw_[name]
            lines.append(f"  {name} sweeps {f['area']:.2f} m^2, x {f['min_x']:.3f} .. "
                         f"{f['max_x']:.3f} m, y {f['min_y']:.3f} .. {f['max_y']:.3f} m")
    if 'alignment' in sw_:
        a = sw_['alignment']
        lines.append(f"  trailed implement: run-in {sw_['run_in']:.3f} m, at the crop edge "
                     f"{a['lateral'] * 100:.2f} cm and {a['heading_deg']:.3f} deg off the "
                     f"pass, peak hitch angle {sw_['peak_hitch_angle_deg']:.2f} deg")
    return '\n' + '\n'.join(lines)


def _refuse_broken_limits(turn, s: Settings, req):
    """
    Refuse a turn of any kind that breaks a given limit or the headland depth.

    The planners already refuse the paper's turns and plan auto within the
    limits; this checks what they return, against the machine's own Rmin.
    """
    problems = list(limit_violations(turn, s.rmin, s.vehicle, s.limits)) if s.limits else []
    if s.max_depth is not None and turn.headland_depth > s.max_depth * (1.0 + 1e-12):
        problems.append(f'max headland depth: the turn needs {turn.headland_depth:.6g} m, '
                        f'more than the limit of {s.max_depth:.6g} m')
    if problems:
        raise ValueError(f'the {turn.kind} turn for a span of {req.span:.6g} m breaks '
                         + '; '.join(problems))


def _check_samples(turn, dt: float):
    """Refuse a sampling of more than MAX_SAMPLES samples, before allocating it."""
    n = math.ceil(turn.duration / dt) + 3  # the end and the samples on the passes
    if n > MAX_SAMPLES:
        raise ValueError(f'--dt {dt:g} s would sample the {turn.duration:.6g} s turn '
                         f'{n:,} times, over {MAX_SAMPLES:,}; give at least '
                         f'--dt {turn.duration / (MAX_SAMPLES - 3):.3g}')


def _plan_warnings(turn, s: Settings, span: float) -> list:
    """Return what a person should know about a planned turn it does not refuse."""
    out = [f'this turn is absurd for a span of {span:.6g} m: {what}'
           for what in absurdities(turn, span, s.rmin)]
    if s.limits is None:
        out += _beyond_default_limits(turn, s.vehicle)
    return out


def _beyond_default_limits(turn, vehicle) -> list:
    """With no limits given: say where the turn needs more than the default machine's."""
    max_rate, max_angle = DEFAULT_MAX_RATE, DEFAULT_MAX_ANGLE
    out = []
    rate, wheel = peak_wheel_rate(turn, vehicle)
    default = (f"the default machine limit of {math.degrees(max_rate):.4g} deg/s "
               f"(vehicle.max_steering_rate {max_rate:g} rad/s)")
    if math.isinf(rate):
        jump = max(curvature_jumps(turn, vehicle), key=lambda j: j.size)
        step = max(jump.wheel_steps, key=abs)
        out.append(f'without limits this turn needs an infinite wheel steering rate: its '
                   f'curvature jumps by {jump.size:.4g} 1/m at s = {jump.s:.4g} m (a wheel '
                   f'angle steps by {math.degrees(abs(step)):.4g} deg), where {default} '
                   f'allows none')
    elif rate > max_rate * (1.0 + 1e-9):
        out.append(f'without limits this turn needs a peak wheel steering rate of '
                   f'{math.degrees(rate):.4g} deg/s (wheel {wheel}), '
                   f'{rate / max_rate:.3g} times {default}')
    angle, wheel = peak_wheel_angle(turn, vehicle)
    if angle > max_angle * (1.0 + 1e-9):
        out.append(f'without limits this turn needs a wheel steering angle of '
                   f'{math.degrees(angle):.4g} deg (wheel {wheel}), more than the default '
                   f'machine limit of {math.degrees(max_angle):.4g} deg '
                   f'(vehicle.max_steering_angle {max_angle:g} rad)')
    return out


def _limit_report(turn, request, rmin) -> dict:
    """Return the family, bounds and speed advice added to the JSON summary."""
    out = {}
    if turn.info.family is not None:
        published = turn.info.as_dict()
        out['family'], out['candidates'] = published['family'], published['candidates']
    # The machine's bounds: its Rmin, not the margin's (as the node's kappa_max);
    # the curvature rate the turn was planned to where the planner says (auto:
    # its exact bound at the design rate), else the machine's conservative one.
    bounds = curvature_bounds(rmin, turn.speed, request.vehicle, request.limits)
    planned = turn.info.bounds
    out['bounds'] = {'kappa_max': bounds.kappa_max, 'kappa_source': bounds.kappa_source,
                     'sigma': (planned or bounds).sigma,
                     'sigma_source': (planned or bounds).sigma_source,
                     'sigma_planned': planned is not None}
    limits = request.limits
    if limits is not None and limits.max_rate is not None:
        out['advice'] = {'max_speed': advise_speed(turn, request.vehicle, limits.max_rate)}
        if request.kind == 'auto' and request.max_depth is not None:
            out['advice']['max_auto_speed'] = max_auto_speed(request)
    if turn.speed != request.speed:
        out['speed'] = turn.speed
    return out


def _format_limit_report(data) -> str:
    """Format the additions of ``_limit_report`` for the terminal."""
    b = data['bounds']
    lines = [f"  bounds: |kappa| <= {b['kappa_max']:.4f} 1/m ({b['kappa_source']}), "
             f"|dkappa/dl| <= {b['sigma']:.4f} 1/m^2 ({b['sigma_source']}"
             f"{', as planned' if b['sigma_planned'] else ''})"]
    if 'family' in data:
        others = ', '.join(f"{name} {c['length']:.3f} m" for name, c in
                           data['candidates'].items())
        lines.append(f"  family {data['family']}; candidates: {others}")
    if 'speed' in data:
        lines.append(f"  slowed down to {data['speed']:.4f} m/s to fit the headland depth")
    advice = data.get('advice', {})
    if 'max_speed' in advice:
        lines.append(f"  this geometry keeps the steering-rate limit up to "
                     f"{advice['max_speed']:.4f} m/s")
    if 'max_auto_speed' in advice:
        lines.append(f"  auto fits the headland depth up to {advice['max_auto_speed']:.4f} m/s")
    return '\n' + '\n'.join(lines)


def run_sweep(args) -> int:
    """Run the ``sweep`` command."""
    s = resolve(args)
    vehicle, limits = s.vehicle, s.limits
    kinds = tuple(k.strip() for k in args.kinds.split(',') if k.strip())
    for kind in kinds:
        if kind not in sw.SWEEP_KINDS:
            raise ValueError(f'sweep kinds must be among {", ".join(sw.SWEEP_KINDS)}, '
                             f'got {kind!r}')
    widths = sw.parse_widths(args.widths)
    # The node's request (its margin included) sets what every width shares.
    req = request(s, first_side(s))
    settings = sw.SweepSettings(req.rmin, req.speed, vehicle, limits, req.side, req.skip,
                                req.max_depth, req.design_rate_fraction, req.objective,
                                req.max_length)
    if args.stagger is not None or args.angle_deg is not None:
        return _run_pose_sweep(args, widths, settings)
    rows = sw.sweep(widths, settings, kinds)
    verdict = sw.summarise(rows) if 'auto' in kinds else {}
    changes = sw.family_changes(rows, settings) if 'auto' in kinds else []
    if args.json:
        verdict = {k: (finite_or_none(v) if isinstance(v, float) else v)
                   for k, v in verdict.items()}
        print(json.dumps({'rows': [_row_dict(r) for r in rows], 'summary': verdict,
                          'family_changes': changes}, indent=2))
    else:
        bounds = curvature_bounds(s.rmin, s.speed, vehicle, limits)
        angle, rate = (limits.max_angle, limits.max_rate) if limits else (None, None)
        print(f"Rmin {s.rmin:g} m, v {s.speed:.6g} m/s, model {vehicle.model}, "
              f"max angle {_opt(angle, 'rad')}, max rate {_opt(rate, 'rad/s')}"
              f", max depth {_opt(s.max_depth, 'm')}; |kappa| <= {bounds.kappa_max:.4f} 1/m "
              f"({bounds.kappa_source}), |dkappa/dl| <= {bounds.sigma:.4f} 1/m^2 "
              f"({bounds.sigma_source})\n")
        print(sw.format_table(rows, kinds))
        if verdict:
            print('\nauto: ' + ', '.join(f'{k} {val}' for k, val in verdict.items()))
        for c in changes:
            print(f"  family change at W = {c['width']:.6f} m: {c['before']} -> {c['after']}, "
                  f"length step {c['d_length']:+.3g} m, depth step {c['d_depth']:+.3g} m")
    for warning in _sweep_warnings(rows, limits):
        print(f'warning: {warning}', file=sys.stderr)
    if args.csv:
        _write_rows(args.csv, rows)
    if args.plot:
        sw.plot_sweep(rows, args.plot, rate_limit=limits.max_rate if limits else None,
                      title=f"Rmin {s.rmin:g} m, v {s.speed:.4g} m/s, model {vehicle.model}")
    return 0


def _run_pose_sweep(args, widths, settings) -> int:
    """Run ``sweep --stagger`` / ``--angle-deg``: the auto turn to every next-pass pose."""
    staggers = (sw.parse_range(args.stagger, '--stagger', 'm') if args.stagger is not None
                else np.zeros(1))
    angles = (np.radians(sw.parse_range(args.angle_deg, '--angle-deg', 'deg'))
              if args.angle_deg is not None else np.zeros(1))
    if args.plot:
        raise ValueError('--plot draws a width sweep; a pose sweep writes --csv or --json')
    rows = sw.pose_sweep(widths, staggers, angles, settings)
    verdict = sw.summarise_poses(rows)
    if args.json:
        print(json.dumps({'rows': [_row_dict(r) for r in rows],
                          'summary': {k: (finite_or_none(v) if isinstance(v, float) else v)
                                      for k, v in verdict.items()}}, indent=2))
    else:
        print(sw.format_pose_table(rows))
        print('\nauto to a pose: ' + ', '.join(f'{k} {v}' for k, v in verdict.items()))
    if args.csv:
        fields = tuple(sw.PoseRow.__dataclass_fields__)
        with open(args.csv, 'w', newline='', encoding='utf-8') as f:
            out = csv.writer(f)
            out.writerow(fields)
            for r in rows:
                out.writerow([('; '.join(r.violations) if k == 'violations'
                               else getattr(r, k)) for k in fields])
    return 0


def _sweep_warnings(rows, limits) -> list:
    """Return, per turn type, the absurd turns and (no limits) those beyond the default's."""
    max_rate = DEFAULT_MAX_RATE
    out = []
    for kind in dict.fromkeys(r.kind for r in rows):
        good = [r for r in rows if r.kind == kind and not r.error]
        absurd = [r for r in good if r.absurd]
        if absurd:
            worst = absurd[-1]
            out.append(f'{len(absurd)} of the {kind} turns are absurd for their width, from '
                       f'W = {absurd[0].width:g} to {worst.width:g} m (at {worst.width:g} m: '
                       + ', '.join(worst.absurd) + ')')
        fast = [r for r in good if r.peak_rate > max_rate * (1.0 + 1e-9)]
        if limits is None and fast:
            peak = max(fast, key=lambda r: r.peak_rate)
            need = ('an infinite steering rate (the curvature jumps)'
                    if math.isinf(peak.peak_rate) else
                    f'up to {math.degrees(peak.peak_rate):.4g} deg/s (at W = {peak.width:g} m)')
            out.append(f'without limits {len(fast)} of the {kind} turns need more than the '
                       f'default machine limit of {math.degrees(max_rate):.4g} deg/s: {need}')
    return out


def _opt(value, unit):
    return 'none' if value is None else f'{value:g} {unit}'


def _row_dict(row) -> dict:
    d = {k: getattr(row, k) for k in row.__dataclass_fields__}
    d['violations'] = list(row.violations)
    if 'absurd' in d:
        d['absurd'] = list(row.absurd)
    return {k: (None if isinstance(val, float) and not math.isfinite(val) else val)
            for k, val in d.items()}


def _write_rows(path, rows):
    fields = ('width', 'kind', 'family', 'length', 'depth', 'duration', 'peak_rate',
              'peak_angle', 'min_x', 'end_error', 'loop', 'violations', 'error', 'absurd')
    with open(path, 'w', newline='', encoding='utf-8') as f:
        out = csv.writer(f)
        out.writerow(fields)
        for r in rows:
            out.writerow([('; '.join(getattr(r, k)) if k in ('violations', 'absurd')
                           else getattr(r, k)) for k in fields])


def run_algorithm1(args) -> int:
    """Run the ``algorithm1`` command."""
    res = width_solve.algorithm1(math.radians(args.theta_init), math.radians(args.dtheta),
                                 args.rmin, args.speed, args.width)
    data = {'iterations': res.iterations, 'theta_deg': res.theta_deg, 'theta_rad': res.theta,
            'width': res.width}
    if args.json:
        print(json.dumps(data, indent=2))
    else:
        print(f'Algorithm 1: {res.iterations} iterations, theta = {res.theta_deg:.3f} deg, '
              f'W = {res.width:.3f} m')
    return 0


def main(argv=None) -> int:
    """Entry point; returns the process exit status (2 for bad input)."""
    args = build_parser().parse_args(argv)
    run = {'plan': run_plan, 'sweep': run_sweep, 'algorithm1': run_algorithm1}[args.command]
    try:
        return run(args)
    except (ValueError, OSError, yaml.YAMLError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
