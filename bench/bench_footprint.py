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

Run: ``.venv/bin/python bench/bench_footprint.py [--baseline REV]``.  The
paper's data (Rmin 3.25 m, v = 2 pi / 3 m/s, model II) with the limits of
config/planner.yaml (0.6 rad, 1 rad/s); the auto turns for W = 2 to 30 m in
steps of 2 m, left.  The fields, a clearance margin of 0.3 m: "roomy" and
"tight", a wavy fence of 200 vertices ahead of the turn 3 m / 0.35 m past the
footprint's reach, and three poles; "hug", the swept area itself grown by
0.35 m (every step is near the fence: the worst case, not in the issue's
table).  "check" is ``footprint.sweep`` plus ``Boundary.fits`` (what
``headland.fit_turn`` does per candidate); "+clearance" is the chosen turn's
report on top (``Boundary.clearance`` of body and implement; since the check
measures the clearance, it adds nothing now).  "build" is ``Boundary(...)``,
which the node and the whole-field demo make once per turn (in its frame).
Wall-clock medians (timeit, perf_counter) and, beside them, CPU-time medians
(process_time), which a shared machine's other load inflates less.
``--baseline REV`` loads that revision's footprint and boundary modules
(``git show``) and times them turn by turn beside today's, on the same turns
and fields.  Figures are printed, never asserted in tests.

One run, 2026-12-16, load average 10.0 before and 6.6 after on the 2 cores
(other engineers' tests), ``--baseline 58595b8`` (before issue 14's speed-up),
ms, median over the turns, "check + clearance" wall / CPU:

    machine                     field  58595b8 (samples)      now (samples)
    body only                   roomy   3.71 / 1.92  (95)     2.75 / 1.56  (41)
    body only                   tight   8.52 / 4.08  (95)     2.02 / 1.54  (41)
    mounted 6 m, 1.5 m behind   roomy   5.77 / 3.66 (133)     2.04 / 1.96  (51)
    mounted 6 m, 1.5 m behind   tight   6.81 / 4.14 (133)     2.01 / 1.84  (51)
    mounted 16 m, 2 m behind    roomy   4.42 / 3.83 (193)     1.86 / 1.93  (67)
    mounted 16 m, 2 m behind    tight   7.07 / 5.17 (193)     1.88 / 1.94  (67)
    trailed 6 m, drawbar 4 m    roomy   7.65 / 5.06 (200)     4.46 / 3.05 (102)
    trailed 6 m, drawbar 4 m    tight   7.16 / 5.83 (200)     3.30 / 3.05 (102)
    (hug: 10.0-57.6 / 7.3-28.2 before, 2.6-12.5 / 2.5-7.3 now; build 0.6-0.7
    before, 0.2 now)

The check alone ("check" column) costs about what check + clearance costs
(1.4-3.1 ms CPU): a candidate that does not fit pays the measurement too.
The worst single turn's check + clearance wall time was 6-18 ms in that run
(the scheduler's, at that load; CPU medians are 1.5-3.1 ms).  An earlier run
at load 16 gave 1.4-3.2 ms CPU and 1.4-7.3 ms wall (trailed rows over 5 ms
wall) for now, 1.9-6.2 / 4.0-14.9 ms for 58595b8.  A run 15 minutes after
the table's (load 6.8 before, 9.1 after) was about twice as slow for both
paths: now 1.5-5.7 ms CPU and 1.8-13.4 ms wall, 58595b8 3.4-8.9 / 8.4-21.7
ms; there the mounted 16 m and trailed rows were over 5 ms (CPU 3.6 and
4.2-5.7 ms).  The ratio to 58595b8 held in every run: 0.4-0.8 of its CPU
time on these rows, 0.2-0.4 on hug.
"""

import argparse
import math
import os
import pathlib
import platform
import subprocess
import sys
import time
import timeit
import types

import numpy as np
import shapely

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from headland_turns.core import boundary as bd  # noqa: E402
from headland_turns.core import footprint as fp  # noqa: E402
from headland_turns.core.limits import SteeringLimits  # noqa: E402
from headland_turns.core.plan import plan_turn, TurnRequest  # noqa: E402

RMIN, SPEED = 3.25, 2.0 * math.pi / 3.0
LIMITS = SteeringLimits(max_angle=0.6, max_rate=1.0)
WIDTHS = np.arange(2.0, 31.0, 2.0)
MARGIN = 0.3
REPEAT = 7
IMPLEMENTS = {
    'body only': None,
    'mounted 6 m, 1.5 m behind': ('Mounted', (6.0, 1.5, 1.0)),
    'mounted 16 m, 2 m behind': ('Mounted', (16.0, 2.0, 1.5)),
    'trailed 6 m, drawbar 4 m': ('Trailed', (6.0, 4.0, 0.5, 1.5)),
}
FIELDS = (('roomy', 3.0), ('tight', MARGIN + 0.05), ('hug', MARGIN + 0.05))


def baseline(rev):
    """
    Return the footprint and boundary modules of git revision ``rev``, loaded beside today's.

    Their sources come from ``git show``; the baseline boundary module is
    given the baseline footprint module, so both paths run in one process
    on the same turns and fields.
    """
    def source(path):
        return subprocess.run(['git', '-C', str(ROOT), 'show', f'{rev}:{path}'], check=True,
                              capture_output=True, text=True).stdout
    mods = []
    for name, path in (('baseline_footprint', 'headland_turns/core/footprint.py'),
                       ('baseline_boundary', 'headland_turns/core/boundary.py')):
        text = source(path).replace('from headland_turns.core.footprint import',
                                    'from baseline_footprint import')
        mod = types.ModuleType(name)
        sys.modules[name] = mod
        exec(compile(text, f'{rev}:{path}', 'exec'), mod.__dict__)
        mods.append(mod)
    return tuple(mods)


def machine(fpm, name):
    """Return the machine ``name`` built with footprint module ``fpm``."""
    spec = IMPLEMENTS[name]
    return fpm.machine_for(None, None if spec is None else getattr(fpm, spec[0])(*spec[1]))


def field(turn, mach, label, gap):
    """
    Return the field polygon ``gap`` m past ``mach``'s footprint along ``turn``.

    roomy and tight: a wavy fence of 200 vertices ``gap`` m past the
    footprint's reach ahead of the turn, and three poles.  hug: the swept
    area itself grown by ``gap`` (every step is near the fence).
    """
    swept = fp.sweep(turn, mach)
    if label == 'hug':
        area = shapely.union_all(swept.pieces()).buffer(gap, quad_segs=4)
        return shapely.Polygon(area.exterior)
    x0, y0, x1, y1 = shapely.total_bounds(swept.pieces())
    ys = np.linspace(y1 + 10.0, y0 - 10.0, 198)
    # The fence's waves only ever bend away from the footprint.
    fence = x1 + gap + 1.0 - np.cos(ys * 0.7)
    shell = [(-80.0, y0 - 10.0), (-80.0, y1 + 10.0)] + list(zip(fence, ys))
    poles = [shapely.Point(x, y).buffer(0.3, quad_segs=4).exterior.coords
             for x, y in ((-40.0, y0 - 5.0), (-40.0, y1 + 5.0), (-70.0, 0.5 * (y0 + y1)))]
    return shapely.Polygon(shell, poles)


def timed(f, timer):
    """Return the median over REPEAT runs (timeit, after one warm-up) of f by ``timer``, s."""
    f()
    return float(np.median(timeit.repeat(f, timer=timer, number=1, repeat=REPEAT)))


def figures(turn, mach, boundary, fpm):
    """Return samples, check wall and CPU, check + clearance wall and CPU, build CPU, s."""
    swept = fpm.sweep(turn, mach)
    assert boundary.fits(swept)

    def check():
        return boundary.fits(fpm.sweep(turn, mach))

    def report():
        swept = fpm.sweep(turn, mach)
        boundary.fits(swept)
        # Without ``fitted=`` (dead since the check measures the clearance):
        # older revisions accept the call as well.
        return [boundary.clearance(swept, part) for part, _ in swept.parts]

    def build():
        return type(boundary)(boundary.polygon, boundary.margin)
    return (len(swept.path.s), timed(check, time.perf_counter), timed(check, time.process_time),
            timed(report, time.perf_counter), timed(report, time.process_time),
            timed(build, time.process_time))


def main():
    """Print the figures and the conditions they were measured in."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--baseline', metavar='REV',
                        help='also time the footprint and boundary modules of this git '
                             'revision, turn by turn beside today\'s')
    args = parser.parse_args()
    paths = [('new', fp, bd)]
    if args.baseline:
        paths.insert(0, (args.baseline, *baseline(args.baseline)))
    print(f'{platform.python_version()} shapely {shapely.__version__} GEOS '
          f'{".".join(map(str, shapely.geos_version))}, {os.cpu_count()} cores, load average '
          f'{", ".join(f"{v:.2f}" for v in os.getloadavg())} (before)')
    turns = [plan_turn(TurnRequest('auto', float(w), RMIN, SPEED, limits=LIMITS))
             for w in WIDTHS]
    print(f'auto turns W {WIDTHS[0]:g}..{WIDTHS[-1]:g} m step 2, lengths '
          f'{min(t.length for t in turns):.1f}..{max(t.length for t in turns):.1f} m; '
          f'median over {REPEAT} runs per turn, then over the turns; ms\n')
    print(f'{"machine":<27}{"field":<6}{"code":<8}{"samples":>7}{"check wall":>11}{"cpu":>6}'
          f'{"+clearance wall":>16}{"cpu":>6}{"max wall":>9}{"cpu":>6}{"build cpu":>10}')
    for name in IMPLEMENTS:
        for label, gap in FIELDS:
            rows = {code: [] for code, _, _ in paths}
            for turn in turns:
                polygon = field(turn, machine(fp, name), label, gap)
                # Each turn's figures of both paths one after the other: the
                # same load for both.
                for code, fpm, bdm in paths:
                    rows[code].append(figures(turn, machine(fpm, name),
                                              bdm.Boundary(polygon, MARGIN), fpm))
            for code, _, _ in paths:
                r = np.array(rows[code])
                med = np.median(r, axis=0) * np.array([1, 1e3, 1e3, 1e3, 1e3, 1e3])
                print(f'{name:<27}{label:<6}{code:<8}{med[0]:7.0f}{med[1]:11.2f}{med[2]:6.2f}'
                      f'{med[3]:16.2f}{med[4]:6.2f}{r[:, 3].max() * 1e3:9.2f}'
                      f'{r[:, 4].max() * 1e3:6.2f}{med[5]:10.2f}')
    print(f'\nload average {", ".join(f"{v:.2f}" for v in os.getloadavg())} (after)')


if __name__ == '__main__':
    main()
