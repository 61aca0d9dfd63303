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
Benchmark of the auto planner over the issue-3 sweep (target: under 5 ms a turn).

Issue 11 adds the exact rate bound's figures: the peak wheel rate of every
auto turn of the sweep as a fraction of the binding limit (the rate limit
times the design fraction), and the time of the node's own request (design
fraction 0.8) and of the gentlest objective.

Run: ``.venv/bin/python bench/bench_auto.py``.  The paper's data (Rmin 3.25 m,
v = 2 pi / 3 m/s, model II) with the limits of config/planner.yaml (0.6 rad,
1 rad/s), W = 0.5 to 40 m in steps of 0.5 m, both sides.  Figures are
measured in one run on this machine and printed; they are never asserted in
tests, because these machines are shared and noisy.
"""

import math
import pathlib
import sys
import time

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from headland_turns.core.limits import peak_wheel_rate, SteeringLimits  # noqa: E402
from headland_turns.core.plan import plan_turn, TurnRequest  # noqa: E402
from headland_turns.core.steering import Vehicle  # noqa: E402

RMIN, SPEED = 3.25, 2.0 * math.pi / 3.0
LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)
WIDTHS = 0.5 + 0.5 * np.arange(80)
REPEAT = 5


def time_requests(requests):
    """Plan every request REPEAT times; return per-plan seconds and the families."""
    times, families = [], {}
    for _ in range(REPEAT):
        for r in requests:
            t0 = time.perf_counter()
            turn = plan_turn(r)
            times.append(time.perf_counter() - t0)
            families.setdefault(turn.family, []).append(times[-1])
    return np.array(times), families


def describe(name, times):
    """Print median, p95 and max of ``times`` in ms."""
    print(f'{name:<46} median {np.median(times) * 1e3:7.3f} ms   '
          f'p95 {np.percentile(times, 95) * 1e3:7.3f} ms   max {times.max() * 1e3:7.3f} ms'
          f'   (n={len(times)})')


def main():
    """Print the figures."""
    vehicle = Vehicle()
    plan_turn(TurnRequest('auto', 10.0, RMIN, SPEED, limits=LIMITS))  # warm up imports
    auto = [TurnRequest('auto', float(w), RMIN, SPEED, side, vehicle=vehicle, limits=LIMITS)
            for w in WIDTHS for side in ('left', 'right')]
    times, families = time_requests(auto)
    print(f'auto planner, Rmin {RMIN} m, v {SPEED:.4f} m/s, limits 0.6 rad / 1 rad/s, '
          f'W 0.5..40 m step 0.5, both sides, x{REPEAT}')
    describe('auto, every width', times)
    for family, t in sorted(families.items()):
        describe(f'  chosen family {family}', np.array(t))
    free = [TurnRequest('auto', float(w), RMIN, SPEED) for w in WIDTHS]
    describe('auto without limits (paper sharpness)', time_requests(free)[0])
    depth = [TurnRequest('auto', 3.0, RMIN, SPEED, max_depth=8.0, vehicle=vehicle,
                         limits=LIMITS, min_speed=0.5)]
    describe('auto, W 3 m, depth 8 m, slowing down (fastest)', time_requests(depth * 4)[0])
    node = [TurnRequest('auto', float(w), RMIN, SPEED, vehicle=vehicle, limits=LIMITS,
                        design_rate_fraction=0.8) for w in WIDTHS]
    describe('auto at the design fraction 0.8 (the node)', time_requests(node)[0])
    gentle = [TurnRequest('auto', float(w), RMIN, SPEED, vehicle=vehicle, limits=LIMITS,
                          objective='gentlest', max_length=1.1 * plan_turn(r).length)
              for w, r in zip(WIDTHS[::8], node[::8])]
    describe('auto, gentlest within 1.1 x the shortest length', time_requests(gentle)[0])
    for fraction in (1.0, 0.8):
        ratios = [peak_wheel_rate(plan_turn(TurnRequest(
            'auto', float(w), RMIN, SPEED, vehicle=vehicle, limits=LIMITS,
            design_rate_fraction=fraction)), vehicle)[0] / (fraction * LIMITS.max_rate)
            for w in WIDTHS]
        print(f'peak wheel rate / binding limit at fraction {fraction}: '
              f'min {min(ratios):.7f}, max {max(ratios):.7f} (n={len(ratios)})')
    paper = ([TurnRequest('u', float(w), RMIN, SPEED) for w in WIDTHS if w >= 12.0]
             + [TurnRequest('omega', float(w), RMIN, SPEED) for w in WIDTHS if w < 6.5])
    describe("paper's u / omega by name, for scale", time_requests(paper)[0])


if __name__ == '__main__':
    main()
