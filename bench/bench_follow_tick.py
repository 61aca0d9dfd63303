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
What one control tick of the odometry-indexed follower costs, in-process (no ROS).

The default turn of config/planner.yaml, followed by odometry (follow.odometry)
sampled on the plan at 100 Hz, with and without the online identification
(follow.identify; the speed governor on, as by default).  Each mode is driven
``--repeat`` times; printed per mode: the median and the 99th percentile of
the wall time of ``Follower.step`` over every tick of every run, and of each
tick's least over the runs (the figure least disturbed by whatever else the
machine runs).  ``--profile`` ends with cProfile's spread of the identifying tick.

Run: ``python bench/bench_follow_tick.py [--repeat N] [--profile]``.
"""

import argparse
import cProfile
import pathlib
import pstats
import sys
import time

import numpy as np
import yaml

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT)]

from headland_turns.core.config import (  # noqa: E402
    follow_options, node_parameters, request, settings_from, with_defaults)
from headland_turns.core.follow import OdometrySample, start, STREAMING  # noqa: E402
from headland_turns.core.frames import Pose2D  # noqa: E402
from headland_turns.core.plan import plan_turn  # noqa: E402

#: Odometry's rate and the ticks' (one odometry sample a tick), Hz.
SAMPLE_RATE = 100.0
T0_NS = 10**12


def _setup(identify: bool) -> tuple:
    """Return (the turn, the follow options) of the node's defaults, odometry-indexed."""
    with open(ROOT / 'config' / 'planner.yaml') as stream:
        values = dict(node_parameters(yaml.safe_load(stream)))
    values.update({'follow.odometry': True, 'follow.identify': identify})
    settings = settings_from(with_defaults(values))
    return plan_turn(request(settings, 'left')), follow_options(settings)


def _drive(turn, options, on_tick=None):
    """Follow ``turn`` once, odometry on the plan; return each tick's wall time, s."""
    samples = turn.sample(1.0 / SAMPLE_RATE)
    period_ns = round(1e9 / SAMPLE_RATE)
    follower = start(turn, Pose2D(0.0, 0.0, 0.0), 'map', T0_NS, options,
                     OdometrySample.level(0.0, 0.0, 0.0, turn.speed, 0.0, 'map', T0_NS))
    times = []
    for i in range(1, len(samples.t) - 5):
        now = T0_NS + i * period_ns
        odometry = OdometrySample.level(float(samples.x[i]), float(samples.y[i]),
                                        float(samples.heading[i]), turn.speed,
                                        float(samples.kappa[i]) * turn.speed, 'map', now)
        begin = time.perf_counter()
        follower, _ = follower.step(now, odometry)
        times.append(time.perf_counter() - begin)
        if follower.status != STREAMING:
            break
    return np.array(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--repeat', type=int, default=5, help='runs per mode')
    parser.add_argument('--profile', action='store_true', help="cProfile's spread at the end")
    args = parser.parse_args()
    for identify in (False, True):
        turn, options = _setup(identify)
        runs = np.array([_drive(turn, options) for _ in range(args.repeat)]) * 1e6
        best = runs.min(axis=0)
        print(f'identify {str(identify):5s}: {runs.shape[1]} ticks x {args.repeat}, '
              f'median {np.median(runs):7.0f} us, p99 {np.percentile(runs, 99):7.0f} us; '
              f'least of the runs per tick: median {np.median(best):7.0f} us, '
              f'p99 {np.percentile(best, 99):7.0f} us')
    if args.profile:
        profile = cProfile.Profile()
        profile.runcall(_drive, *_setup(True))
        pstats.Stats(profile).sort_stats('tottime').print_stats(25)


if __name__ == '__main__':
    main()
