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
Benchmark of the footprint and boundary check (issue 14; target: under 5 ms a turn).

Run: ``.venv/bin/python bench/bench_footprint.py``.  The paper's data (Rmin
3.25 m, v = 2 pi / 3 m/s, model II) with the limits of config/planner.yaml
(0.6 rad, 1 rad/s); the auto turns for W = 2 to 30 m in steps of 2 m, left.
The field: a wavy fence of 200 vertices ahead of the turn and three poles,
a clearance margin of 0.3 m; "roomy" puts the fence 3 m past the footprint's
reach, "tight" 0.35 m past it (every step near the fence is checked piece by
piece).  "check" is ``footprint.sweep`` plus ``Boundary.fits`` (what
``headland.fit_turn`` does per candidate); "clearance" is the chosen turn's
report on top (``Boundary.clearance`` of body and implement).  Wall-clock
medians (timeit, perf_counter) and, beside them, CPU-time medians (process_time),
which a shared machine's other load inflates less.  Figures are printed,
never asserted in tests.
"""

import math
import os
import pathlib
import platform
import sys
import time
import timeit

import numpy as np
import shapely

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from headland_turns.core import footprint as fp  # noqa: E402
from headland_turns.core.boundary import Boundary  # noqa: E402
from headland_turns.core.limits import SteeringLimits  # noqa: E402
from headland_turns.core.plan import plan_turn, TurnRequest  # noqa: E402

RMIN, SPEED = 3.25, 2.0 * math.pi / 3.0
LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)
WIDTHS = np.arange(2.0, 31.0, 2.0)
MARGIN = 0.3
REPEAT = 7
MACHINES = {
    'body only': fp.machine_for(),
    'mounted 6 m, 1.5 m behind': fp.machine_for(None, fp.Mounted(6.0, 1.5, 1.0)),
    'mounted 16 m, 2 m behind': fp.machine_for(None, fp.Mounted(16.0, 2.0, 1.5)),
    'trailed 6 m, drawbar 4 m': fp.machine_for(None, fp.Trailed(6.0, 4.0, 0.5, 1.5)),
}


def field(turn, machine, gap):
    """Return a Boundary: a wavy fence ``gap`` m past the footprint's reach, three poles."""
    swept = fp.sweep(turn, machine)
    x0, y0, x1, y1 = shapely.total_bounds(swept.pieces())
    ys = np.linspace(y1 + 10.0, y0 - 10.0, 198)
    # The fence's waves only ever bend away from the footprint.
    fence = x1 + gap + 1.0 - np.cos(ys * 0.7)
    shell = [(-80.0, y0 - 10.0), (-80.0, y1 + 10.0)] + list(zip(fence, ys))
    poles = [shapely.Point(x, y).buffer(0.3, quad_segs=4).exterior.coords
             for x, y in ((-40.0, y0 - 5.0), (-40.0, y1 + 5.0), (-70.0, 0.5 * (y0 + y1)))]
    return Boundary(shapely.Polygon(shell, poles), MARGIN)


def timed(f, timer):
    """Return the median over REPEAT runs (timeit, after one warm-up) of f by ``timer``, s."""
    f()
    return float(np.median(timeit.repeat(f, timer=timer, number=1, repeat=REPEAT)))


def main():
    """Print the figures and the conditions they were measured in."""
    print(f'{platform.python_version()} shapely {shapely.__version__} GEOS '
          f'{".".join(map(str, shapely.geos_version))}, {os.cpu_count()} cores, load average '
          f'{", ".join(f"{v:.2f}" for v in os.getloadavg())} (before)')
    turns = [plan_turn(TurnRequest('auto', float(w), RMIN, SPEED, limits=LIMITS))
             for w in WIDTHS]
    print(f'auto turns W {WIDTHS[0]:g}..{WIDTHS[-1]:g} m step 2, lengths '
          f'{min(t.length for t in turns):.1f}..{max(t.length for t in turns):.1f} m; '
          f'median over {REPEAT} runs per turn, then over the turns\n')
    print(f'{"machine":<28}{"field":<7}{"samples":>8}{"check wall":>12}{"cpu":>8}'
          f'{"+clearance wall":>17}{"cpu":>8}{"max check wall":>16}')
    for name, machine in MACHINES.items():
        for label, gap in (('roomy', 3.0), ('tight', MARGIN + 0.05)):
            rows = []
            for turn in turns:
                boundary = field(turn, machine, gap)
                assert boundary.fits(fp.sweep(turn, machine)), (name, label, turn.kind)

                def check(turn=turn, boundary=boundary, machine=machine):
                    return boundary.fits(fp.sweep(turn, machine))

                def report(turn=turn, boundary=boundary, machine=machine):
                    swept = fp.sweep(turn, machine)
                    fitted = boundary.fits(swept)
                    return [boundary.clearance(swept, part, fitted) for part, _ in swept.parts]
                rows.append((len(fp.sweep(turn, machine).path.s),
                             timed(check, time.perf_counter), timed(check, time.process_time),
                             timed(report, time.perf_counter),
                             timed(report, time.process_time)))
            r = np.array(rows)
            med = np.median(r, axis=0)
            print(f'{name:<28}{label:<7}{med[0]:8.0f}{med[1] * 1e3:10.2f}ms{med[2] * 1e3:6.2f}ms'
                  f'{med[3] * 1e3:15.2f}ms{med[4] * 1e3:6.2f}ms{r[:, 1].max() * 1e3:14.2f}ms')
    print(f'\nload average {", ".join(f"{v:.2f}" for v in os.getloadavg())} (after)')


if __name__ == '__main__':
    main()
