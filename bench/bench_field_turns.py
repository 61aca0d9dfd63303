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
What the planner spends per turn of the shipped field on its footprint and boundary (issue 14).

``bench_footprint`` times one candidate's sweep and check.  The node does
more at a pass end: ``headland.fit_pose_turn`` tries the turns to the next
pass's start shortest first, sweeps each and checks it against the field
boundary until one fits.  This times that call as the planner makes it
(``report=False``, the boundary seen from the pass end, config/planner.yaml
with the demo's working width), on every turn of
config/fields/lublin_oblique.geojson (oblique headland, a power pole),
with the whole-field demo's machines: the body alone, the demo's mounted
implement (as wide as the swaths) and its trailed one.  Beside it, in the
same run and turn by turn, the same call without a boundary (the pose turn,
and a trailed implement's run-in): their difference is what the footprint
and boundary cost the node per turn, every candidate tried included.  CPU
time (process_time), the median of ``--repeat`` runs per turn; the number
of candidates swept is from one run with ``report=True``.  Figures are
printed, never asserted in tests.

Run: ``.venv/bin/python bench/bench_field_turns.py [--repeat N]``.
"""

import argparse
import os
import pathlib
import platform
import sys
import time

import numpy as np
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from headland_turns.core.boundary import boundary_seen_from  # noqa: E402
from headland_turns.core.config import (  # noqa: E402
    node_parameters, request, settings_from, with_defaults)
from headland_turns.core.field_plan import plan_field, read_field_file  # noqa: E402
from headland_turns.core.headland import fit_pose_turn  # noqa: E402
from headland_turns.tools import field_demo, whole_field  # noqa: E402

FIELD = ROOT / 'config' / 'fields' / 'lublin_oblique.geojson'
WIDTH = 8.0
#: Each machine and the headland (m) it is worked with: the demo's 12 m, and
#: 20 m for the trailed implement, whose run-out and run-in need more.
MACHINES = (('none', 12.0), ('mounted', 12.0), ('trailed', 20.0))


def settings():
    """Return the planner's settings: config/planner.yaml, turns WIDTH m wide."""
    with open(ROOT / 'config' / 'planner.yaml', encoding='utf-8') as stream:
        values = dict(node_parameters(yaml.safe_load(stream)))
    values['turn.width'] = WIDTH
    return settings_from(with_defaults(values))


def cpu_median(f, repeat: int) -> float:
    """Return the median CPU time of ``repeat`` calls of ``f``, s."""
    times = []
    for _ in range(repeat):
        start = time.process_time()
        f()
        times.append(time.process_time() - start)
    return float(np.median(times))


def turn_figures(s, plan, goal, machine, repeat: int) -> tuple:
    """Return (CPU with the boundary, without it, candidates swept) of one turn, s."""
    req = request(s, 'left' if goal.lateral > 0 else 'right')
    target = (goal.stagger, goal.lateral, goal.heading)

    def bounded(report=False):
        boundary = boundary_seen_from(goal.pass_end, plan.field.polygon, s.boundary_margin)
        return fit_pose_turn(req, target, machine, boundary, report=report)

    def unbounded():
        return fit_pose_turn(req, target, machine, None, report=False)
    swept = len(bounded(report=True).tried)
    with_boundary = cpu_median(bounded, repeat)
    without = cpu_median(unbounded, repeat)
    return with_boundary, without, swept


def main():
    """Print each machine's per-turn figures and the conditions they were measured in."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--repeat', type=int, default=7, help='runs per turn and call')
    args = parser.parse_args()
    print(f'{platform.python_version()}, {os.cpu_count()} cores, load average '
          f'{", ".join(f"{v:.2f}" for v in os.getloadavg())} (before)')
    s = settings()
    field = read_field_file(FIELD)
    print(f'{FIELD.name}, swaths {WIDTH:g} m apart; per turn, CPU ms, median of '
          f'{args.repeat} runs\n')
    print(f'{"machine":<9}{"headland":>9}{"turns":>6}{"swept":>7}{"with boundary":>15}'
          f'{"max":>7}{"without":>9}{"boundary part":>15}{"max":>7}')
    for name, headland in MACHINES:
        plan = plan_field(field, WIDTH, headland)
        machine = whole_field.machine_of(field_demo.parse_args(
            ['--field', str(FIELD), '--implement', name]), ROOT / 'config')
        rows = np.array([turn_figures(s, plan, goal, machine, args.repeat)
                         for goal in plan.goals])
        part = (rows[:, 0] - rows[:, 1]) * 1e3
        print(f'{name:<9}{headland:>9g}{len(rows):>6}{np.median(rows[:, 2]):>7.0f}'
              f'{np.median(rows[:, 0]) * 1e3:>15.2f}{rows[:, 0].max() * 1e3:>7.2f}'
              f'{np.median(rows[:, 1]) * 1e3:>9.2f}{np.median(part):>15.2f}{part.max():>7.2f}')
    print(f'\nload average {", ".join(f"{v:.2f}" for v in os.getloadavg())} (after)')


if __name__ == '__main__':
    main()
