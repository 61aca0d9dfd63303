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
The follower against a machine the planner is told nothing about (issue 12).

Run: ``.venv/bin/python bench/bench_follow_matrix.py [--jobs N] [--only LABEL]``
(N processes drive the cases, 1 by default; LABEL picks the extra cases of
that label, ``matrix`` the plain matrix, ``extra`` every extra case;
``--match TEXT`` the cases whose name holds TEXT; ``--no-govern`` turns the
follower's speed governor, on by default, off).  Pure closed loop in
lockstep sim time (``test/tractor_driver.drive_turn``: the core's kinematic
tractor at 200 Hz, the follower at 50 Hz), the paper's machine (Rmin 3.25 m,
v = 2 pi / 3 m/s, limits 0.6 rad and 1 rad/s, the actuators rate-limited to
1 rad/s too).  The planner and the follower are told nothing: no
vehicle.steering_lag, no curvature margin; the turns are planned as the node
plans them, to turn.design_rate_fraction (0.8) of the rate limit, so that
the follower's corrections and lag inversion have the rest.  Each case is driven time-indexed
(the plan's stream, open loop) and odometry-indexed (the robust follower).
Printed per case: the closing error at the next pass (lateral mm, heading
deg), the peak streamed wheel-command rate against the 1 rad/s limit, the
governed follower's slowest speed (a share of the plan's) and the closing
error the follower predicted a second before the end.  Goal: within 25 mm
and 0.3 deg, and odometry-indexed never worse than time-indexed.
"""

import argparse
import functools
import itertools
import math
import multiprocessing
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'test')]

from headland_turns.core import config  # noqa: E402
from headland_turns.core.limits import angle_curvature_limit, SteeringLimits  # noqa: E402
from headland_turns.core.plan import plan_turn, TurnRequest  # noqa: E402
from headland_turns.core.sensors import SensorModel  # noqa: E402
from headland_turns.core.steering import Vehicle  # noqa: E402
from tractor_driver import drive_turn, follow_options, Machine  # noqa: E402

RMIN, SPEED, RATE = 3.25, 2.0 * math.pi / 3.0, 50.0
LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)
GOAL_LATERAL, GOAL_HEADING = 0.025, math.radians(0.3)
#: Odometry-indexed is "not worse" than time-indexed within these (m, rad):
#: a tenth of a millimetre and 0.01 deg, a thirtieth of the goal.  At
#: nominal the time-indexed stream closes within 0.001 deg by the turn's
#: symmetry (its delays cancel between the transitions in and out); the
#: follower, whose feedback removes the first one, stays within 0.006 deg.
SAME_LATERAL, SAME_HEADING = 1e-4, math.radians(0.01)
#: The share of the rate limit turns are planned to: the node's default.
DESIGN_RATE_FRACTION = config.DEFAULTS['turn.design_rate_fraction']
#: The follower smooths its fixes over this long, s (the same in every case).
FIX_SMOOTHING = 0.3
LAGS, SCALES, WIDTHS, MODELS = (0.0, 0.1, 0.2, 0.3), (0.7, 1.0, 1.3), (16.0, 8.0, 2.0), ('I', 'II')


def cases():
    """Yield (label, width, model, Machine, SensorModel): the matrix, then the extra cases."""
    for lag, scale, width, model in itertools.product(LAGS, SCALES, WIDTHS, MODELS):
        yield '', width, model, Machine(lag, LIMITS.max_rate, scale), SensorModel()
    rtk = SensorModel.rtk
    for width, model in itertools.product(WIDTHS, MODELS):
        yield 'slip 10%', width, model, Machine(0.1, LIMITS.max_rate, slip=0.1), SensorModel()
        for seed in (1, 2, 3):
            yield f'rtk s{seed}', width, model, Machine(0.2, LIMITS.max_rate), rtk(seed=seed)
        yield 'slip rtk', width, model, Machine(0.1, LIMITS.max_rate, slip=0.1), rtk(seed=4)
        yield 'offset 0.3', width, model, Machine(0.2, LIMITS.max_rate, start_offset=0.3), \
            SensorModel()
        yield 'all', width, model, Machine(0.3, LIMITS.max_rate, 1.3, 0.1, 0.3), rtk(seed=5)


#: Whether the follower governs its speed (on as by default; ``--no-govern``: off).
GOVERN = {'on': True}


def follow(model, odometry, wheel_limit=True):
    """
    Return the follower's options: told nothing of the machine.

    With ``wheel_limit`` the follower may steer the wheels to their angle
    limit (0.6 rad: a 1.78 m radius), beyond the plan's Rmin; otherwise to
    1/Rmin, as the node's follow options do now.
    """
    extra = {'odometry': True, 'max_offset': 3.0, 'identify': True,
             'fix_smoothing': FIX_SMOOTHING, 'govern_speed': GOVERN['on']} if odometry else {}
    if odometry and wheel_limit:
        extra['kappa_max'] = angle_curvature_limit(Vehicle(model), LIMITS.max_angle)
    return follow_options(model, SPEED, RATE, RMIN, LIMITS, max_rate=LIMITS.max_rate, **extra)


@functools.lru_cache(maxsize=None)
def _turn(width, model):
    # Planned as the node plans: to turn.design_rate_fraction of the rate
    # limit, the rest kept for the follower's corrections and lag inversion.
    return plan_turn(TurnRequest('auto', width, RMIN, SPEED, 'left', vehicle=Vehicle(model),
                                 limits=LIMITS, design_rate_fraction=DESIGN_RATE_FRACTION))


@functools.lru_cache(maxsize=None)
def _timed(width, model, machine):
    # The time-indexed stream reads no sensor: one drive serves every sensor.
    return drive_turn(_turn(width, model), follow(model, False), machine)


def row(label, width, model, machine, sensor):
    """Drive one case both ways; return its printed line and (ok, lateral, heading)."""
    turn = _turn(width, model)
    line = _name(label, width, model, machine)
    out = []
    for odometry in (False, True):
        d = drive_turn(turn, follow(model, True), machine, sensor) if odometry else \
            _timed(width, model, machine)
        lat, head = abs(d.error.lateral), abs(d.error.heading)
        out.append((lat, head, d))
        line += (f' | {lat * 1e3:8.1f} mm {math.degrees(head):6.3f} deg '
                 f'{d.peak_rate:5.2f} rad/s{"" if d.crossed else " (never crossed)"}')
    (lt, ht, _), (lo, ho, d) = out
    ok = lo <= GOAL_LATERAL and ho <= GOAL_HEADING
    worse = not (lo <= lt + SAME_LATERAL and ho <= ht + SAME_HEADING)
    line += f' | {"ok" if ok else "MISS"}'
    # Odometry-indexed against time-indexed: the closing errors' differences.
    line += (f' | odom - time {(lo - lt) * 1e3:+9.1f} mm {math.degrees(ho - ht):+7.3f} deg '
             f'{"worse" if worse else "not worse"}')
    # The governor's slowest commanded speed, as a share of the plan's.
    line += f' | speed >= {min(sp.speed for sp in d.setpoints) / SPEED:.0%}'
    said = [sp.predicted_miss for sp in d.setpoints if sp.predicted_miss is not None]
    if len(said) > round(RATE):
        # What the follower expected a second before its stream ended.
        early = said[-round(RATE)]
        line += (f' | said 1 s before: {early.lateral * 1e3:.1f} mm '
                 f'{math.degrees(early.heading):.3f} deg{"" if early.within else " (miss)"}')
    return line, (ok, lo, ho, lt, ht)


def _row(case):
    return row(*case)


def main(select=None, jobs=1):
    """Print the matrix (or the cases ``select`` accepts) and the worst case, ``jobs`` at once."""
    t0 = time.perf_counter()
    print(__doc__.strip().splitlines()[0])
    print('case       lag   speed W   model | time-indexed: lateral, heading, peak rate '
          '| odometry-indexed: the same | goal')
    chosen = [case for case in cases() if select is None or select(*case)]
    results = []
    with multiprocessing.Pool(jobs) if jobs > 1 else _Serial() as pool:
        for line, r in pool.imap(_row, chosen):
            print(line, flush=True)
            results.append((r, line))
    oks = sum(r[0] for r, _ in results)
    worse = sum(1 for r, _ in results
                if not (r[1] <= r[3] + SAME_LATERAL and r[2] <= r[4] + SAME_HEADING))
    worst_lat = max(results, key=lambda x: x[0][1])
    worst_head = max(results, key=lambda x: x[0][2])
    print(f'\n{oks} of {len(results)} cases within {GOAL_LATERAL * 1e3:.0f} mm and '
          f'{math.degrees(GOAL_HEADING):.1f} deg; odometry-indexed worse than time-indexed '
          f'(by over {SAME_LATERAL * 1e3:g} mm or {math.degrees(SAME_HEADING):g} deg) in '
          f'{worse}')
    print(f'worst lateral: {worst_lat[1]}\nworst heading: {worst_head[1]}')
    print(f'total {time.perf_counter() - t0:.1f} s wall for {len(results)} cases')


class _Serial:
    """The one-process stand-in for a multiprocessing.Pool: imap in order."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    @staticmethod
    def imap(function, items):
        return map(function, items)


def _arguments(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument('--jobs', type=int, default=1, help='processes driving cases')
    parser.add_argument('--only', help="a case label ('rtk', 'slip rtk', ...), 'matrix' or "
                        "'extra' (every labelled case)")
    parser.add_argument('--no-govern', action='store_true',
                        help='the follower does not govern its speed (follow govern_speed off)')
    parser.add_argument('--match', help="the cases whose name holds this ('lag 0.2 x1.3 W    2')")
    return parser.parse_args(argv)


def _selection(only, match):
    """Return the case filter of --only and --match (None: every case)."""
    if only is None and match is None:
        return None

    def select(label, width, model, machine, sensor):
        if only is not None and not (label == '' if only == 'matrix' else label != ''
                                     if only == 'extra' else label.startswith(only)):
            return False
        return match is None or match in _name(label, width, model, machine)
    return select


def _name(label, width, model, machine):
    return (f'{label:<10} lag {machine.lag:.1f} x{machine.speed_scale:.1f} W {width:4.0f} '
            f'{model:<2}')


if __name__ == '__main__':
    args = _arguments()
    GOVERN['on'] = not args.no_govern
    main(_selection(args.only, args.match), max(1, args.jobs))
