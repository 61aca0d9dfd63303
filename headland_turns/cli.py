"""
Command line: ``python -m headland_turns plan | algorithm1``.

``plan`` plans one of the paper's turns and prints a summary, JSON, a CSV of
the sampled profiles, or a figure sheet.  ``algorithm1`` runs the paper's
Algorithm 1.  The defaults are the paper's data (section 3); a ROS parameter
file such as ``config/planner.yaml`` can supply the vehicle and the turn, and
explicit options override it.
"""

import argparse
import json
import math
import sys

import numpy as np
import yaml

from headland_turns.core import width as width_solve
from headland_turns.core.analysis import profiles
from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import SIDES, TURN_KINDS, TurnRequest, plan_turn
from headland_turns.core.steering import Vehicle
from headland_turns.report import CSV_COLUMNS, format_summary, profile_table, summary

#: The paper's data (section 3).
PAPER = {'rmin': 3.25, 'speed': 2.0 * math.pi / 3.0, 'model': 'II',
         'ltf': 0.65, 'ltr': 0.8, 'btf': 1.65, 'btr': 0.8}
#: The paper's working widths for each turn type (U-turn 16 m, Omega-turn 2 m).
PAPER_WIDTH = {'u': 16.0, 'omega': 2.0, 'classic-u': 16.0, 'classic-omega': 2.0}


def build_parser() -> argparse.ArgumentParser:
    """Build the argument parser of ``python -m headland_turns``."""
    parser = argparse.ArgumentParser(prog='python -m headland_turns', description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest='command', required=True)

    plan = sub.add_parser('plan', help='plan a headland turn')
    plan.add_argument('--config', help='ROS parameter file (vehicle.*, turn.*)')
    plan.add_argument('--turn', choices=TURN_KINDS, help='turn type (default u)')
    plan.add_argument('--width', type=float, help='working width Wset, m')
    plan.add_argument('--rmin', type=float, help='minimum turning radius, m')
    plan.add_argument('--speed', type=float, help='turn speed, m/s')
    plan.add_argument('--side', choices=SIDES, help='side of the next pass')
    plan.add_argument('--model', choices=('I', 'II'), help='steering model')
    for name in ('ltf', 'ltr', 'btf', 'btr'):
        plan.add_argument(f'--{name}', type=float, help=f'{name.upper()}, m')
    plan.add_argument('--pose', type=float, nargs=3, metavar=('X', 'Y', 'YAW'),
                      help='pass-end pose (m, m, rad): CSV in the world frame')
    plan.add_argument('--json', action='store_true', help='print the JSON summary')
    plan.add_argument('--csv', metavar='FILE', help='write sampled profiles')
    plan.add_argument('--dt', type=float, default=0.01, help='CSV sample period, s')
    plan.add_argument('--plot', metavar='FILE.png', help='write the figure sheet')

    alg = sub.add_parser('algorithm1', help="the paper's Algorithm 1 for theta")
    alg.add_argument('--theta-init', type=float, default=9.0, help='deg')
    alg.add_argument('--dtheta', type=float, default=1.0, help='deg')
    alg.add_argument('--width', type=float, default=2.0, help='Wset, m')
    alg.add_argument('--rmin', type=float, default=PAPER['rmin'], help='m')
    alg.add_argument('--speed', type=float, default=PAPER['speed'], help='m/s')
    alg.add_argument('--json', action='store_true')
    return parser


def load_config(path: str) -> dict:
    """Vehicle and turn values from a ROS parameter file, flattened to CLI names."""
    with open(path, encoding='utf-8') as f:
        doc = yaml.safe_load(f) or {}
    params = {}
    for node in doc.values():
        params.update((node or {}).get('ros__parameters', {}))
    vehicle, turn = params.get('vehicle', {}), params.get('turn', {})
    out = {k: vehicle[k] for k in ('model', 'rmin', 'ltf', 'ltr', 'btf', 'btr') if k in vehicle}
    for src, dst in (('type', 'turn'), ('width', 'width'), ('speed', 'speed'), ('side', 'side')):
        if src in turn and turn[src] != 'alternate':
            out[dst] = turn[src]
    return out


def resolve(args) -> dict:
    """Explicit options, then the config file, then the paper's data."""
    values = dict(PAPER, turn='u', side=None)
    if args.config:
        values.update(load_config(args.config))
    for key in ('turn', 'width', 'rmin', 'speed', 'side', 'model', 'ltf', 'ltr', 'btf', 'btr'):
        if getattr(args, key) is not None:
            values[key] = getattr(args, key)
    if values.get('width') is None:
        values['width'] = PAPER_WIDTH[values['turn']]
    if values['side'] is None:
        values['side'] = 'right' if values['turn'] in ('omega', 'classic-omega') else 'left'
    return values


def run_plan(args) -> int:
    """Run the ``plan`` command."""
    v = resolve(args)
    request = TurnRequest(v['turn'], v['width'], v['rmin'], v['speed'], v['side'])
    vehicle = Vehicle(v['model'], v['ltf'], v['ltr'], v['btf'], v['btr'])
    turn = plan_turn(request)
    vehicle.check_curvature(1.0 / request.rmin)
    inputs = {k: v[k] for k in ('width', 'rmin', 'speed', 'side', 'model',
                                'ltf', 'ltr', 'btf', 'btr')}
    data = summary(turn, vehicle, inputs)
    print(json.dumps(data, indent=2) if args.json else format_summary(data))
    if args.csv:
        prof = profiles(turn, vehicle, turn.sample(args.dt))
        pose = Pose2D(*args.pose) if args.pose else None
        np.savetxt(args.csv, profile_table(prof, pose), delimiter=',',
                   header=','.join(CSV_COLUMNS), comments='', fmt='%.12g')
    if args.plot:
        from headland_turns.plotting import plot_turn
        plot_turn(turn, vehicle, args.plot, dt=args.dt)
    return 0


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
    try:
        return run_plan(args) if args.command == 'plan' else run_algorithm1(args)
    except (ValueError, OSError, yaml.YAMLError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
