"""
Command line: ``python -m headland_turns plan | sweep | algorithm1``.

``plan`` plans one of the paper's turns, or with ``--turn auto`` the shortest
smooth turn within Rmin, the steering limits and the headland depth, and
prints a summary, JSON, a CSV of the sampled profiles, or a figure sheet.
``sweep`` tabulates and plots length, depth, duration and peak steering rate
against the working width for the auto turn, the paper's and the classical
turns.  ``algorithm1`` runs the paper's Algorithm 1.  The defaults are the
paper's data (section 3); a ROS parameter file such as ``config/planner.yaml``
can supply the vehicle, its steering limits and the turn, and explicit
options override it.
"""

import argparse
import csv
import json
import math
import sys

import numpy as np
import yaml

from headland_turns import sweep as sw
from headland_turns.core import width as width_solve
from headland_turns.core.analysis import profiles
from headland_turns.core.auto import max_auto_speed
from headland_turns.core.frames import Pose2D
from headland_turns.core.limits import (
    advise_speed, curvature_bounds, peak_curvature, SteeringLimits)
from headland_turns.core.plan import SIDES, TURN_KINDS, TurnRequest, plan_turn
from headland_turns.core.steering import Vehicle
from headland_turns.report import CSV_COLUMNS, format_summary, profile_table, summary

#: The paper's data (section 3).
PAPER = {'rmin': 3.25, 'speed': 2.0 * math.pi / 3.0, 'model': 'II',
         'ltf': 0.65, 'ltr': 0.8, 'btf': 1.65, 'btr': 0.8}
#: The paper's working widths for each turn type (U-turn 16 m, Omega-turn 2 m).
PAPER_WIDTH = {'u': 16.0, 'omega': 2.0, 'classic-u': 16.0, 'classic-omega': 2.0,
               'auto': 16.0}
#: Keys of the resolved values that a ROS parameter file or an option may set.
VEHICLE_KEYS = ('model', 'rmin', 'ltf', 'ltr', 'btf', 'btr')
LIMIT_KEYS = ('max_angle', 'max_rate')
TURN_KEYS = ('speed', 'side', 'skip', 'max_depth', 'min_speed')


def _add_machine_options(p):
    """Add the options that describe the machine, its limits and the turn."""
    p.add_argument('--config', help='ROS parameter file (vehicle.*, turn.*)')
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
                   help='ignore the steering limits of --config')
    p.add_argument('--max-depth', type=float,
                   help='headland depth available past the pass-end line, m')


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``python -m headland_turns``."""
    parser = argparse.ArgumentParser(prog='python -m headland_turns', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='command', required=True)

    plan = sub.add_parser('plan', help='plan a headland turn')
    plan.add_argument('--turn', choices=TURN_KINDS, help='turn type (default u)')
    plan.add_argument('--width', type=float, help='working width Wset, m')
    _add_machine_options(plan)
    plan.add_argument('--min-speed', type=float,
                      help='auto: may slow down to this speed to fit --max-depth, m/s')
    plan.add_argument('--pose', type=float, nargs=3, metavar=('X', 'Y', 'YAW'),
                      help='pass-end pose (m, m, rad): CSV in the world frame')
    plan.add_argument('--json', action='store_true', help='print the JSON summary')
    plan.add_argument('--csv', metavar='FILE', help='write sampled profiles')
    plan.add_argument('--dt', type=float, default=0.01, help='CSV sample period, s')
    plan.add_argument('--plot', metavar='FILE.png', help='write the figure sheet')

    swp = sub.add_parser('sweep', help='auto against the paper\'s turns over a width range')
    swp.add_argument('--widths', default='0.5:40:0.5', metavar='A:B:STEP',
                     help='working widths, m (default 0.5:40:0.5)')
    swp.add_argument('--kinds', default=','.join(sw.SWEEP_KINDS),
                     help=f'comma-separated turn types (default {",".join(sw.SWEEP_KINDS)})')
    _add_machine_options(swp)
    swp.add_argument('--json', action='store_true', help='print rows as JSON')
    swp.add_argument('--csv', metavar='FILE', help='write the rows as CSV')
    swp.add_argument('--plot', metavar='FILE.png', help='write the sweep figure')

    alg = sub.add_parser('algorithm1', help="the paper's Algorithm 1 for theta")
    alg.add_argument('--theta-init', type=float, default=9.0, help='deg')
    alg.add_argument('--dtheta', type=float, default=1.0, help='deg')
    alg.add_argument('--width', type=float, default=2.0, help='Wset, m')
    alg.add_argument('--rmin', type=float, default=PAPER['rmin'], help='m')
    alg.add_argument('--speed', type=float, default=PAPER['speed'], help='m/s')
    alg.add_argument('--json', action='store_true')
    return parser


def load_config(path: str) -> dict:
    """Vehicle, limit and turn values from a ROS parameter file, flattened to CLI names."""
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    params = {}
    for node in doc.values():
        params.update((node or {}).get('ros__parameters', {}))
    vehicle, turn = params.get('vehicle', {}), params.get('turn', {})
    out = {k: vehicle[k] for k in VEHICLE_KEYS if k in vehicle}
    for src, dst in (('max_steering_angle', 'max_angle'), ('max_steering_rate', 'max_rate')):
        if src in vehicle:
            out[dst] = vehicle[src]
    for src, dst in (('type', 'turn'), ('width', 'width'), ('speed', 'speed'), ('side', 'side'),
                     ('skip', 'skip'), ('max_depth', 'max_depth'), ('min_speed', 'min_speed')):
        if src in turn and turn[src] != 'alternate':
            out[dst] = turn[src]
    if not out.get('max_depth'):
        out.pop('max_depth', None)  # the node's 0: no depth limit
    return out


def resolve(args) -> dict:
    """Explicit options, then the config file, then the paper's data."""
    values = dict(PAPER, turn='u', side=None, skip=1, max_angle=None, max_rate=None,
                  max_depth=None, min_speed=None)
    if args.config:
        values.update(load_config(args.config))
    if getattr(args, 'no_limits', False):
        values.update(max_angle=None, max_rate=None)
    if getattr(args, 'max_angle_deg', None) is not None:
        values['max_angle'] = math.radians(args.max_angle_deg)
    if getattr(args, 'max_rate_deg', None) is not None:
        values['max_rate'] = math.radians(args.max_rate_deg)
    for key in ('turn', 'width') + VEHICLE_KEYS + LIMIT_KEYS + TURN_KEYS:
        if getattr(args, key, None) is not None:
            values[key] = getattr(args, key)
    if values.get('width') is None:
        values['width'] = PAPER_WIDTH[values['turn']]
    if values['side'] is None:
        values['side'] = 'right' if values['turn'] in ('omega', 'classic-omega') else 'left'
    return values


def _limits(v):
    """Return the SteeringLimits of the resolved values, or None if there are none."""
    if v['max_angle'] is None and v['max_rate'] is None:
        return None
    return SteeringLimits(v['max_angle'], v['max_rate'])


def _vehicle(v):
    return Vehicle(v['model'], v['ltf'], v['ltr'], v['btf'], v['btr'])


def run_plan(args) -> int:
    """Run the ``plan`` command."""
    v = resolve(args)
    vehicle, limits = _vehicle(v), _limits(v)
    request = TurnRequest(v['turn'], v['width'], v['rmin'], v['speed'], v['side'],
                          skip=v['skip'], max_depth=v['max_depth'], vehicle=vehicle,
                          limits=limits, min_speed=v['min_speed'])
    turn = plan_turn(request)
    vehicle.check_curvature(peak_curvature(turn.segments))
    inputs = {k: v[k] for k in ('width', 'rmin', 'speed', 'side', 'model', 'ltf', 'ltr', 'btf',
                                'btr', 'skip', 'max_angle', 'max_rate', 'max_depth')}
    data = summary(turn, vehicle, inputs)
    data.update(_limit_report(turn, request))
    print(json.dumps(data, indent=2) if args.json else
          format_summary(data) + _format_limit_report(data))
    if args.csv:
        prof = profiles(turn, vehicle, turn.sample(args.dt))
        pose = Pose2D(*args.pose) if args.pose else None
        np.savetxt(args.csv, profile_table(prof, pose), delimiter=',',
                   header=','.join(CSV_COLUMNS), comments='', fmt='%.12g')
    if args.plot:
        from headland_turns.plotting import plot_turn
        plot_turn(turn, vehicle, args.plot, dt=args.dt)
    return 0


def _limit_report(turn, request) -> dict:
    """Return the family, bounds and speed advice added to the JSON summary."""
    out = {}
    if turn.info.family is not None:
        published = turn.info.as_dict()
        out['family'], out['candidates'] = published['family'], published['candidates']
    bounds = curvature_bounds(request.rmin, turn.speed, request.vehicle, request.limits)
    out['bounds'] = {'kappa_max': bounds.kappa_max, 'kappa_source': bounds.kappa_source,
                     'sigma': bounds.sigma, 'sigma_source': bounds.sigma_source}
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
             f"|dkappa/dl| <= {b['sigma']:.4f} 1/m^2 ({b['sigma_source']})"]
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
    v = resolve(args)
    vehicle, limits = _vehicle(v), _limits(v)
    kinds = tuple(k.strip() for k in args.kinds.split(',') if k.strip())
    for kind in kinds:
        if kind not in sw.SWEEP_KINDS:
            raise ValueError(f'sweep kinds must be among {", ".join(sw.SWEEP_KINDS)}, '
                             f'got {kind!r}')
    widths = sw.parse_widths(args.widths)
    settings = sw.SweepSettings(v['rmin'], v['speed'], vehicle, limits, v['side'], v['skip'],
                                v['max_depth'])
    rows = sw.sweep(widths, settings, kinds)
    verdict = sw.summarise(rows) if 'auto' in kinds else {}
    changes = sw.family_changes(rows, settings) if 'auto' in kinds else []
    if args.json:
        print(json.dumps({'rows': [_row_dict(r) for r in rows], 'summary': verdict,
                          'family_changes': changes}, indent=2))
    else:
        bounds = curvature_bounds(v['rmin'], v['speed'], vehicle, limits)
        print(f"Rmin {v['rmin']:g} m, v {v['speed']:.6g} m/s, model {v['model']}, "
              f"max angle {_opt(v['max_angle'], 'rad')}, max rate {_opt(v['max_rate'], 'rad/s')}"
              f", max depth {_opt(v['max_depth'], 'm')}; |kappa| <= {bounds.kappa_max:.4f} 1/m "
              f"({bounds.kappa_source}), |dkappa/dl| <= {bounds.sigma:.4f} 1/m^2 "
              f"({bounds.sigma_source})\n")
        print(sw.format_table(rows, kinds))
        if verdict:
            print('\nauto: ' + ', '.join(f'{k} {val}' for k, val in verdict.items()))
        for c in changes:
            print(f"  family change at W = {c['width']:.6f} m: {c['before']} -> {c['after']}, "
                  f"length step {c['d_length']:+.3g} m, depth step {c['d_depth']:+.3g} m")
    if args.csv:
        _write_rows(args.csv, rows)
    if args.plot:
        sw.plot_sweep(rows, args.plot, rate_limit=v['max_rate'],
                      title=f"Rmin {v['rmin']:g} m, v {v['speed']:.4g} m/s, model {v['model']}")
    return 0


def _opt(value, unit):
    return 'none' if value is None else f'{value:g} {unit}'


def _row_dict(row) -> dict:
    d = {k: getattr(row, k) for k in row.__dataclass_fields__}
    d['violations'] = list(row.violations)
    return {k: (None if isinstance(val, float) and not math.isfinite(val) else val)
            for k, val in d.items()}


def _write_rows(path, rows):
    fields = ('width', 'kind', 'family', 'length', 'depth', 'duration', 'peak_rate',
              'peak_angle', 'min_x', 'end_error', 'loop', 'violations', 'error')
    with open(path, 'w', newline='', encoding='utf-8') as f:
        out = csv.writer(f)
        out.writerow(fields)
        for r in rows:
            out.writerow([('; '.join(r.violations) if k == 'violations' else getattr(r, k))
                          for k in fields])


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
