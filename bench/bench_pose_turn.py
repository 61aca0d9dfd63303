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
Benchmark of the pose-to-pose planner (issue 13): length against Dubins, rates, loops, time.

Run: ``.venv/bin/python bench/bench_pose_turn.py [--grid | --timing]`` (both
by default; ``--grid`` is the table of issue 13's note, ``--timing`` the
planning times side by side with the aligned auto turn).  The paper's data (Rmin
3.25 m, v = 2 pi / 3 m/s, Vehicle(): model II, LTF 0.65, LTR 0.8, BTF 1.65,
BTR 0.8), with the limits of config/planner.yaml (0.6 rad, 1 rad/s) and with
none (the paper's transition sharpness).  A grid of next-pass poses in the
turn frame: stagger -2 to +2 Rmin, relative heading pi -45 to +45 deg,
working width 0.5 to 40 m, left (a right turn is its mirror).  For every
goal: the planned word, its length over the exact Dubins length (the
shortest forward path with |kappa| <= 1/Rmin, six words in closed form,
test/dubins_support.py), the peak wheel steering rate against the limit,
whether the path loops (crosses itself), or the reason it is refused.  Then
the planning time per goal (timeit, median over the grid).  Figures are
measured in one run on this machine and printed, never asserted in tests.
"""

import argparse
import math
import os
import pathlib
import sys
import timeit

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'test'))

from dubins_support import dubins_length  # noqa: E402
from headland_turns.core.limits import (  # noqa: E402
    limit_violations, peak_wheel_rate, SteeringLimits)
from headland_turns.core.plan import plan_turn, TurnRequest  # noqa: E402
from headland_turns.core.pose_turn import plan_pose_turn  # noqa: E402
from headland_turns.core.steering import Vehicle  # noqa: E402
from headland_turns.tools.sweep import self_intersects  # noqa: E402

RMIN, SPEED = 3.25, 2.0 * math.pi / 3.0
LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)
STAGGERS = np.array([-2.0, -1.0, -0.5, 0.0, 0.5, 1.0, 2.0]) * RMIN
ANGLES_DEG = np.array([-45.0, -22.5, 0.0, 22.5, 45.0])
WIDTHS = np.array([0.5, 2.0, 4.0, 6.5, 7.0, 8.0, 9.0, 10.0, 12.0, 16.0, 25.0, 40.0])
#: A refusal of a goal whose pass heads out of the crop is no planner's failure.
OUT_OF_CROP = 'start out of the crop'

TIMED_REPEAT = 5


def goals():
    """Yield (stagger, width, angle in deg, goal pose) over the grid."""
    for w in WIDTHS:
        for x in STAGGERS:
            for a in ANGLES_DEG:
                yield float(x), float(w), float(a), (float(x), float(w), math.pi + math.radians(a))


def evaluate(request, goal):
    """Return a dict of the figures of one goal (or its refusal)."""
    try:
        turn = plan_pose_turn(request, *goal)
    except ValueError as exc:
        return {'error': str(exc)}
    shortest, word = dubins_length(*goal, RMIN)
    smp = turn.sample_spacing(0.02)
    violations = limit_violations(turn, RMIN, request.vehicle, request.limits)
    ex, ey, eh = turn.end_pose
    end_error = max(abs(ex - goal[0]), abs(ey - goal[1]),
                    abs(math.remainder(eh - goal[2], 2 * math.pi)))
    return {'word': turn.family, 'ratio': turn.length / shortest, 'dubins_word': word,
            'rate': peak_wheel_rate(turn, request.vehicle or Vehicle())[0],
            'loop': self_intersects(smp.x, smp.y), 'violations': violations,
            'end_error': end_error, 'length': turn.length}


def table(request, name, limit):
    """Print the grid's table for one request and return its rows."""
    print(f'\n=== {name} ===')
    print(f'{"W m":>5} {"x/Rmin":>6} {"deg":>6}  {"word":<16} {"L/Dubins":>8} '
          f'{"Dubins":>6} {"rate/lim":>8}  notes')
    rows = []
    for x, w, a, goal in goals():
        r = evaluate(request, goal)
        r.update(stagger=x, width=w, angle=a)
        rows.append(r)
        if 'error' in r:
            print(f'{w:5.1f} {x / RMIN:6.2f} {a:6.1f}  refused: {r["error"][:110]}')
            continue
        notes = ('LOOP ' if r['loop'] else '') + ('; '.join(r['violations']))
        notes += f' end err {r["end_error"]:.1e}' if r['end_error'] > 1e-9 else ''
        print(f'{w:5.1f} {x / RMIN:6.2f} {a:6.1f}  {r["word"]:<16} {r["ratio"]:8.4f} '
              f'{r["dubins_word"]:>6} {r["rate"] / limit:8.4f}  {notes}')
    return rows


def verdict(rows, name, limit):
    """Print the summary figures of one table."""
    ok = [r for r in rows if 'error' not in r]
    bad_goal = sum(1 for r in rows if OUT_OF_CROP in r.get('error', ''))
    unplanned = [r for r in rows if 'error' in r and OUT_OF_CROP not in r['error']]
    ratios = np.array([r['ratio'] for r in ok])
    worst = max(ok, key=lambda r: r['ratio'])
    print(f'\n{name}: {len(ok)} of {len(rows)} goals planned, {len(rows) - len(ok)} refused; '
          f'L/Dubins median {np.median(ratios):.4f}, worst {ratios.max():.4f} '
          f'(W {worst["width"]} m, x {worst["stagger"] / RMIN:+.2f} Rmin, '
          f'{worst["angle"]:+.1f} deg, {worst["word"]}); '
          f'{int(np.sum(ratios > 1.2))} over 1.20; '
          f'refused: {bad_goal} heading out of the crop, {len(unplanned)} with no turn found; '
          f'peak rate / {limit:g} rad/s: max {max(r["rate"] for r in ok) / limit:.4f}; '
          f'loops {sum(r["loop"] for r in ok)}; '
          f'limit violations {sum(bool(r["violations"]) for r in ok)}; '
          f'worst end error {max(r["end_error"] for r in ok):.2e}')
    for w in WIDTHS:
        sub = [r['ratio'] for r in ok if r['width'] == w]
        if sub:
            print(f'  W {w:5.1f} m: median {np.median(sub):.4f}, worst {max(sub):.4f}, '
                  f'{sum(1 for r in unplanned if r["width"] == w)} with no turn found')
    for r in unplanned:
        print(f'  no turn: W {r["width"]} m, x {r["stagger"] / RMIN:+.2f} Rmin, '
              f'{r["angle"]:+.1f} deg')
    for r in sorted(ok, key=lambda r: -r['ratio'])[:5]:
        print(f'  longest: W {r["width"]} m, x {r["stagger"] / RMIN:+.2f} Rmin, '
              f'{r["angle"]:+.1f} deg: {r["word"]} {r["ratio"]:.4f} (Dubins {r["dubins_word"]})')


def timing(request, name):
    """Time plan_pose_turn over the grid (goals it plans); print median and spread."""
    times = []
    for _, _, _, goal in goals():
        try:
            plan_pose_turn(request, *goal)
        except ValueError:
            continue
        t = min(timeit.repeat(lambda: plan_pose_turn(request, *goal), number=1,
                              repeat=TIMED_REPEAT))
        times.append(t)
    times = np.array(times)
    aligned = TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=request.vehicle,
                          limits=request.limits)
    t_auto = min(timeit.repeat(lambda: plan_turn(aligned), number=1, repeat=20))
    print(f'{name}: plan_pose_turn median {np.median(times) * 1e3:.3f} ms, '
          f'p90 {np.percentile(times, 90) * 1e3:.3f} ms, max {times.max() * 1e3:.3f} ms '
          f'(n={len(times)}, best of {TIMED_REPEAT} each); plan_turn auto W=16 m for '
          f'scale {t_auto * 1e3:.3f} ms')


def main():
    """Print the tables, the verdicts and the timings."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--grid', action='store_true', help='the table only')
    parser.add_argument('--timing', action='store_true', help='the timings only')
    args = parser.parse_args()
    limited = TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=Vehicle(), limits=LIMITS)
    free = TurnRequest('auto', 16.0, RMIN, SPEED)
    if not args.timing:
        grid(limited, free)
    if not args.grid:
        print(f'\ntiming: load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores '
              '(shared machine)')
        timing(limited, 'paper limits')
        timing(free, 'no limits')


def grid(limited, free):
    """Print both tables and their verdicts."""
    rows_l = table(limited, 'paper limits 0.6 rad, 1 rad/s (rate column: / 1 rad/s)', 1.0)
    rows_f = table(free, 'no limits, paper sharpness 1/Rmin^2 (rate column: / 1 rad/s)', 1.0)
    print()
    verdict(rows_l, 'paper limits', 1.0)
    verdict(rows_f, 'no limits', 1.0)


if __name__ == '__main__':
    main()
