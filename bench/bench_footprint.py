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
(process_time), which a shared machine's other load inflates less; "max" is
the slowest turn's check + clearance (its median over the runs), wall and
CPU.  ``--baseline REV`` loads that revision's footprint and boundary
modules (``git show``) and times them turn by turn beside today's, on the
same turns and fields.  Figures are printed, never asserted in tests.

One run, 2026-12-17 02:41, load average 1.7 before and 1.8 after on the 2
cores (other engineers' work), ``--baseline 077e2b6``, ms, check +
clearance, median over the turns / the slowest turn, CPU (wall):

    machine                     field  077e2b6             now
    body only                   roomy  1.73 / 2.17 (2.2)   1.74 / 2.11 (2.1)
    body only                   tight  1.22 / 1.58 (1.4)   1.25 / 1.63 (1.8)
    body only                   hug    1.78 / 2.81 (3.1)   1.82 / 2.47 (2.4)
    mounted 6 m, 1.5 m behind   roomy  1.74 / 2.76 (2.8)   1.84 / 2.75 (2.9)
    mounted 6 m, 1.5 m behind   tight  1.90 / 2.99 (3.1)   1.93 / 3.41 (3.5)
    mounted 6 m, 1.5 m behind   hug    3.87 / 4.06 (4.0)   3.90 / 4.17 (4.1)
    mounted 16 m, 2 m behind    roomy  2.72 / 3.03 (3.0)   2.70 / 3.12 (3.1)
    mounted 16 m, 2 m behind    tight  2.70 / 2.94 (3.6)   2.37 / 3.30 (3.3)
    mounted 16 m, 2 m behind    hug    3.88 / 4.94 (4.8)   3.77 / 5.60 (5.8)
    trailed 6 m, drawbar 4 m    roomy  3.78 / 4.14 (4.5)   3.77 / 4.29 (4.5)
    trailed 6 m, drawbar 4 m    tight  4.00 / 5.90 (5.5)   3.69 / 5.71 (6.8)
    trailed 6 m, drawbar 4 m    hug    4.56 / 6.87 (6.4)   4.15 / 5.79 (8.1)

The body and mounted machines run 077e2b6's code but for how their
outlines' coordinates are put together (the same lines): their differences
here are the machine's (a run a minute before had mounted 6 m hug at 2.80 /
3.64 and 2.63 / 3.87); the slowest turn is one turn's median of 7 and moves
by a millisecond from run to run at this load.
What "now" changed, for the trailed implement only: its outline leaves out
the front and rear edges buried in the swept area (``Sweep.outlines``): on
hug its GEOS search takes a quarter to a third less (the median check +
clearance 10-15 % less in both runs), and 0.1-0.2 ms more (the test) where
the fence is far; the trailed sweep follows the hitch once and interpolates
its straights in one go (about a tenth less).  What is left, trailed on hug,
about 1.4 ms each: GEOS's ``shortest_line`` (now mostly the side edges'
zigzags and the corners' paths, all near the fence) and ``sweep``
(``Turn.at_s`` a third of it, the trailer's recurrence and the straights'
cuts in plain floats, the rest a few dozen numpy calls of a few
microseconds); the rest of the check 0.3-0.5 ms.  The samples cost less than
in proportion: 96 for the trailed implement against 41 for the body, set
by ``chord_bounds``, which on these turns is two to seven times the largest
|p''| of the implement's corners (followed every 2 mm; W 6 and 20 m).
Tried 2026-12-17 and dropped (branch h-f14b, not committed): a bound over
the hitch angles the implement can reach, with no second ``at_s`` or
trailer pass (the hitch angle's equation needs the curvature only: per
segment, the solutions for its smallest and largest curvature, in closed
form, hold psi between them by comparison, and the implement's exact p''
= (v_t' - w theta_t'' - u f^2) e + (v_t f - w f^2 + u theta_t'') J e,
bounded over that psi range in 0.5 rad parts, keeps the chord error <= tol
as a proof; 1.3 to 3 times the true |p''|).  It samples these turns at 72
instead of 96 (median; W 2 m: 86 instead of 122), and a hypothesis test
against 20 times denser poses held (40 turns and implements).  But, CPU
minimum of 15 runs, median over the turns, 05:35 UTC at load average 1.3
to 1.6, check ms, 3f6a0d4 / with it / with it and its bound given free:
roomy 2.97 / 2.87 / 2.63, tight 3.08 / 3.02 / 2.70, hug 4.81 / 4.33 /
4.63 (on hug the free one reads higher: a minimum of 15 still moves by
tenths of a ms at this load; per turn, with it / 3f6a0d4: 0.93, 0.99,
1.005): a quarter fewer samples take only a tenth off ``sweep`` plus ``fits``, and the bound
itself, 10-20 plain-float evaluations in Python, costs 0.14-0.20 ms against
``segment_steps``' 0.05-0.09; the whole bench (05:31 UTC, load 1.6 to 1.9)
had it within its noise, +0.5 to -0.5 ms.  And the trailer, integrated
along fewer and longer hitch chords, drifts further: on the omega turn
test_footprint's solve_ivp check reads 2.07e-3 rad (limit 2e-3) and the
corners' check 1.07 cm (limit tol, 1 cm), so keeping the accuracy would
also need a better trailer integration (exact on arcs and straights by the
same closed form; not tried).  Also tried and dropped
(slower here): an exact numpy point-segment search over boxes of steps (2-3
times GEOS's time: numpy's per-call cost, and temporaries of 100 kB and
more were several times slower per element than small ones), leaving out
lines inside the swept area found by shapely (a tenth to two fifths fewer
segments, but finding them cost more than GEOS saved), the outlines cut
into chunks or their edges split or reordered (GEOS was no faster), the
buried-edge outline for the body and mounted implements (its test costs
what GEOS saves, and a wide implement turning about a point of itself
keeps most of its edges as separate long lines, slower), one line walking
each edge over the samples (slower to build and search), and the
Pythagorean |p''| bound (sqrt(sigma^2 + kappa^4) for sigma + kappa^2: 92
samples instead of 96).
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
