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
Benchmark of the core: planning time, sampling time, and Algorithm 1 side by side.

Run: ``make bench`` (or ``.venv/bin/python bench/bench_core.py``).  Figures are
measured in one run on this machine and printed with their ratios; they are
never asserted in tests, because these machines are shared and noisy.
"""

import math
import pathlib
import sys
import time

import mpmath
import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from headland_turns.core import width  # noqa: E402
from headland_turns.core.plan import plan_turn, TurnRequest  # noqa: E402

RMIN, SPEED = 3.25, 2.0 * math.pi / 3.0


def timed(fn, repeat, clock=time.perf_counter):
    """Run ``fn`` ``repeat`` times; return the per-call times in seconds."""
    out = []
    for _ in range(repeat):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return np.array(out)


def paired(baseline, candidate, rounds, per_round=100, clock=time.perf_counter):
    """
    Time ``baseline`` once and ``candidate`` ``per_round`` times, ``rounds`` times over.

    Interleaved, so that both see the same load on a shared machine: their
    ratio is then a figure of the code, not of the moment.  ``clock`` is the
    wall clock, or time.thread_time: this thread's CPU time, which other
    processes' turns on the cores do not advance (a 13 ms call is preempted
    far more often than a 0.1 ms one, which inflates the wall-clock ratio
    under load).
    """
    base, cand = [], []
    for _ in range(rounds):
        base.extend(timed(baseline, 1, clock))
        cand.extend(timed(candidate, per_round, clock))
    return np.array(base), np.array(cand)


def describe(name, times):
    """Print median and p95 of ``times`` in ms."""
    print(f'{name:<44} median {np.median(times) * 1e3:8.3f} ms   '
          f'p95 {np.percentile(times, 95) * 1e3:8.3f} ms   (n={len(times)})')


def exact_theta(wset):
    """Return theta for ``wset`` to 30 digits (mpmath), the precision reference."""
    mpmath.mp.dps = 30
    k = 1 / mpmath.mpf(RMIN)

    def w(theta):
        L1, L3 = 2 * RMIN * theta, 4 * RMIN * theta
        y = mpmath.quad(lambda u: mpmath.sin(k / 2 * (u - L1 / mpmath.pi
                                                      * mpmath.sin(mpmath.pi * u / L1))), [0, L1])
        y += mpmath.quad(lambda u: mpmath.sin(theta + k / 2 * (
            u + L1 / mpmath.pi * mpmath.sin(mpmath.pi * u / L1))), [0, L1])
        y += mpmath.quad(lambda u: mpmath.sin(2 * theta - k / 2 * (
            u - L3 / mpmath.pi * mpmath.sin(mpmath.pi * u / L3))), [0, L3])
        return 2 * (RMIN - y) - wset

    return mpmath.findroot(w, mpmath.mpf('0.27'))


def main():
    """Print the figures."""
    print(f'Rmin {RMIN} m, v {SPEED:.4f} m/s (the paper\'s data)\n')
    u = timed(lambda: plan_turn(TurnRequest('u', 16.0, RMIN, SPEED)), 2000)

    def alg1():
        return width.algorithm1(math.radians(9.0), math.radians(0.025), RMIN, SPEED, 2.0)

    def omega():
        return plan_turn(TurnRequest('omega', 2.0, RMIN, SPEED, 'right'))

    def omega_evaluated():
        # The turn's evaluation arrays are built on its first sample: what a
        # consumer pays once on top of planning.
        return omega().at_s(0.0)

    alg, om = paired(alg1, omega, 15)
    alg_cpu, om_cpu = paired(alg1, omega, 15, clock=time.thread_time)
    alg_eval, om_eval = paired(alg1, omega_evaluated, 15)
    solve = timed(lambda: width.omega_theta(2.0, RMIN), 2000)
    describe('plan U-turn, W 16 m (L3 solve + build)', u)
    describe('plan Omega-turn, W 2 m (theta solve + build)', om)
    describe('  the same and its first sample', om_eval)
    describe('  of which the theta solve (Newton)', solve)
    turn = plan_turn(TurnRequest('omega', 2.0, RMIN, SPEED, 'right'))
    s = np.linspace(0.0, turn.length, 10_000)
    samp = timed(lambda: turn.at_s(s), 200)
    describe('sample 10,000 points (x, y, heading, kappa..)', samp)
    describe('Algorithm 1, theta_init 9 deg, dtheta 0.025', alg)

    ref = exact_theta(2.0)
    ours = width.omega_theta(2.0, RMIN)
    res = width.algorithm1(math.radians(9.0), math.radians(0.025), RMIN, SPEED, 2.0)
    err_ours = abs(float(mpmath.mpf(ours) - ref))
    err_alg = abs(float(mpmath.mpf(res.theta) - ref))
    print()
    print(f'theta reference (30 digits)   {mpmath.nstr(mpmath.degrees(ref), 20)} deg')
    print(f'theta, Newton                 error {err_ours:.3e} rad')
    print(f'theta, Algorithm 1            error {err_alg:.3e} rad '
          f'({res.iterations} iterations, W = {res.width:.6f} m)')
    print()
    ratio = np.median(alg) / np.median(om)
    precision = err_alg / max(err_ours, np.finfo(float).eps * float(ref))
    print(f'theta solve vs Algorithm 1:   {np.median(alg) / np.median(solve):,.0f} x faster '
          '(the same job: theta for Wset)')
    print(f'Omega planning vs Algorithm 1: {ratio:,.0f} x faster (target >= 100 x; planning '
          'also builds the turn, which Algorithm 1 does not; timed interleaved)')
    print(f'  the same in thread CPU time: {np.median(alg_cpu) / np.median(om_cpu):,.0f} x '
          f'(Algorithm 1 {np.median(alg_cpu) * 1e3:.3f} ms, Omega {np.median(om_cpu) * 1e3:.3f} '
          f'ms); with its first sample: {np.median(alg_eval) / np.median(om_eval):,.0f} x')
    print(f'precision vs Algorithm 1:      {precision:.2e} x more precise (target >= 1e6 x)'
          + ('  [error at or below one ulp; ulp used]' if err_ours == 0 else ''))
    print(f'planning median: U {np.median(u) * 1e3:.3f} ms, Omega {np.median(om) * 1e3:.3f} ms '
          '(target < 1 ms)')


if __name__ == '__main__':
    main()
