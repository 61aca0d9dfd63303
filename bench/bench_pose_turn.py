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

Run: ``.venv/bin/python bench/bench_pose_turn.py [--grid | --timing |
--search W,X,DEG ... | --against REV]`` (grid and timing by default; ``--grid``
is the table of issue 13's note, ``--timing`` the planning times side by side
with the aligned auto turn; ``--search`` the references of the rows over 1.20,
goals given as width m, stagger in Rmin, angle in deg; ``--against`` plans the
grid with pose_turn.py as it was at git revision REV too, and prints goal by
goal whether the two agree (word, length, segments, candidates, refusal, and
every candidate the goal has, as a field boundary's fit may try them) and
both planning times, wall and thread CPU, interleaved in one run).  Two references, the crop
edge kept: the shortest chain of the paper's trigonometric transitions at the
exact wheel-rate limit found by a multi-start search over knots (curvatures
joined by transitions, arcs at each; the planner's words are such chains),
checked exactly with limits.limit_violations; and the shortest path with any
rate-limited curvature (piecewise linear, the rate bound taken at the
piece's smallest |kappa|: a relaxation, clothoid-like) found likewise, which
no drivable turn can undercut (up to the search being local).  The paper's data (Rmin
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
import importlib.util
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time
import timeit

import numpy as np
from scipy.interpolate import RegularGridInterpolator
from scipy.optimize import minimize

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / 'test'))

from dubins_support import dubins_length  # noqa: E402
from headland_turns.core import pose_turn as pt  # noqa: E402
from headland_turns.core.analysis import _dubins_words, drive_word  # noqa: E402
from headland_turns.core.auto import design_limits  # noqa: E402
from headland_turns.core.curves import Segment  # noqa: E402
from headland_turns.core.limits import (  # noqa: E402
    curvature_bounds, limit_violations, peak_wheel_rate, SteeringLimits,
    transition_rate_gains)
from headland_turns.core.steering import _dangle_dkappa, _wheel_terms  # noqa: E402
from headland_turns.core.turn import Turn  # noqa: E402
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
    parser.add_argument('--search', nargs='+', metavar='W,X,DEG',
                        help='references for these goals (width m, stagger Rmin, deg) only')
    parser.add_argument('--against', metavar='REV',
                        help='compare with pose_turn.py at this git revision, goal by goal')
    args = parser.parse_args()
    limited = TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=Vehicle(), limits=LIMITS)
    free = TurnRequest('auto', 16.0, RMIN, SPEED)
    if args.against:
        against(args.against, [('paper limits', limited), ('no limits', free)])
        return
    if args.search:
        search_rows(limited, [tuple(float(v) for v in a.split(',')) for a in args.search])
        return
    if not args.timing:
        grid(limited, free)
    if not args.grid:
        print(f'\ntiming: load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores '
              '(shared machine)')
        timing(limited, 'paper limits')
        timing(free, 'no limits')


def old_module(rev):
    """Return pose_turn.py as it was at git revision ``rev``, imported as its own module."""
    text = subprocess.run(['git', '-C', str(ROOT), 'show',
                           f'{rev}:headland_turns/core/pose_turn.py'],
                          check=True, capture_output=True, text=True).stdout
    path = pathlib.Path(tempfile.mkdtemp()) / 'pose_turn_old.py'
    path.write_text(text)
    spec = importlib.util.spec_from_file_location('pose_turn_old', path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _plan_or_reason(module, request, goal):
    """Return the module's turn to the goal, or its refusal's message."""
    try:
        return module.plan_pose_turn(request, *goal)
    except ValueError as exc:
        return str(exc)


def _kept(turn):
    """Return (length, k1, k2) of the turn's segments over 1e-12 m (rounding's arcs dropped)."""
    return [(s.length, s.k1, s.k2) for s in turn.segments if s.length > 1e-12]


def _agreement(a, b):
    """Return (same word or refusal, length difference m, largest segment difference)."""
    if isinstance(a, str) or isinstance(b, str):
        return (isinstance(a, str) and isinstance(b, str) and a == b), 0.0, 0.0
    sa, sb = _kept(a), _kept(b)
    seg = (max((abs(p - q) for u, v in zip(sa, sb) for p, q in zip(u, v)), default=0.0)
           if len(sa) == len(sb) else math.inf)
    ca, cb = a.info.candidates, b.info.candidates
    same = (a.kind == b.kind and len(ca) == len(cb)
            and all(x.family == y.family and abs(x.length - y.length) < 1e-9
                    and abs(x.depth - y.depth) < 1e-9 for x, y in zip(ca, cb)))
    return same, abs(a.length - b.length), seg


def _same_words(old, request, goal):
    """
    Tell whether both modules' candidates to the goal agree, all of them in order.

    Those of the goal's whole sequence (``solve_words``), not only the ones a
    plan tries: a field boundary's fit (``headland.fit_pose_turn``) may try
    any of them.
    """
    limits = None if request.limits is None else design_limits(request)
    x, y, yaw = goal
    psi = math.fmod(yaw, 2.0 * math.pi) % (2.0 * math.pi)
    got = []
    for module in (old, pt):
        el = module.elementary_turns(request.rmin, request.speed, request.vehicle, limits)[1]
        got.append(module.solve_words(complex(x, y), psi, el))
    return len(got[0]) == len(got[1]) and all(
        p.word == q.word and abs(p.length - q.length) < 1e-9
        and max(abs(u - v) for u, v in zip(p.pieces, q.pieces)) < 1e-9
        for p, q in zip(*got))


def _best_times(plan):
    """Return the best wall and thread CPU time of TIMED_REPEAT plans, s."""
    wall = cpu = math.inf
    for _ in range(TIMED_REPEAT):
        w0, c0 = time.perf_counter(), time.thread_time()
        plan()
        c1, w1 = time.thread_time(), time.perf_counter()
        wall, cpu = min(wall, w1 - w0), min(cpu, c1 - c0)
    return wall, cpu


def against(rev, requests):
    """Print, per request, the old and new plans' agreement over the grid and both timings."""
    old = old_module(rev)
    print(f'pose_turn.py at {rev} (old) against the work tree (new); uptime: '
          + subprocess.run(['uptime'], capture_output=True, text=True).stdout.strip())
    for name, request in requests:
        differ, worst_len, worst_seg, refused, times = [], 0.0, 0.0, 0, []
        for x, w, a, goal in goals():
            was, now = _plan_or_reason(old, request, goal), _plan_or_reason(pt, request, goal)
            same, dlen, dseg = _agreement(was, now)
            if not same or dlen > 1e-9 or dseg > 1e-9:
                differ.append((w, x / RMIN, a, was if isinstance(was, str) else was.family,
                               now if isinstance(now, str) else now.family, dlen, dseg))
            worst_len, worst_seg = max(worst_len, dlen), max(worst_seg, dseg)
            if isinstance(now, str):
                refused += isinstance(was, str)
                continue
            times.append(_best_times(lambda: old.plan_pose_turn(request, *goal))
                         + _best_times(lambda: pt.plan_pose_turn(request, *goal)))
        aligned = [(_kept(old.plan_pose_turn(request, 0.0, s * w, math.pi))
                    == _kept(pt.plan_pose_turn(request, 0.0, s * w, math.pi)))
                   for w in WIDTHS for s in (1.0, -1.0)]
        words = sum(not _same_words(old, request, goal) for *_, goal in goals())
        t = np.array(times) * 1e3
        print(f'\n{name}: {len(list(goals()))} goals, {len(differ)} differ (word, refusal, '
              f'candidates or > 1e-9 m), {refused} refused by both; max length difference '
              f'{worst_len:.2e} m, max segment difference {worst_seg:.2e}; aligned goals '
              f'segment for segment equal: {sum(aligned)} of {len(aligned)}; every candidate '
              f'(solve_words: word, pieces to 1e-9, length to 1e-9 m) differs on {words} goals')
        for row in differ:
            print('  differs: W {} m, x {:+.2f} Rmin, {:+.1f} deg: {} -> {} ({:.2e}, {:.2e})'
                  .format(*row))
        print(f'  time per planned goal (n={len(t)}, best of {TIMED_REPEAT}), ms:'
              f'{"":4}{"median":>8} {"p90":>8} {"max":>8}')
        for label, col in (('old wall', 0), ('old CPU', 1), ('new wall', 2), ('new CPU', 3)):
            print(f'    {label:<10}{"":28}{np.median(t[:, col]):8.3f} '
                  f'{np.percentile(t[:, col], 90):8.3f} {t[:, col].max():8.3f}')
        print(f'    new / old CPU per goal: median {np.median(t[:, 3] / t[:, 1]):.3f}')
    aligned = TurnRequest('auto', 16.0, RMIN, SPEED, vehicle=Vehicle(), limits=LIMITS)
    wall, cpu = _best_times(lambda: plan_turn(aligned))
    print(f'\naligned auto turn W = 16 m (plan_turn), for scale: wall {wall * 1e3:.3f} ms, '
          f'CPU {cpu * 1e3:.3f} ms; load average {os.getloadavg()[0]:.2f}')


def grid(limited, free):
    """Print both tables and their verdicts."""
    rows_l = table(limited, 'paper limits 0.6 rad, 1 rad/s (rate column: / 1 rad/s)', 1.0)
    rows_f = table(free, 'no limits, paper sharpness 1/Rmin^2 (rate column: / 1 rad/s)', 1.0)
    print()
    verdict(rows_l, 'paper limits', 1.0)
    verdict(rows_f, 'no limits', 1.0)


#: Gauss-Legendre rule and sub-pieces per piece of the searches' geometry.
_XG, _WG = np.polynomial.legendre.leggauss(6)
_UG = 0.5 * (_XG + 1.0)
_SUB = 8
#: Random seeds per goal of the knot search (besides the planner's and Dubins's words).
_RANDOM_SEEDS = 30


class KnotChains:
    """Chains of trigonometric transitions at the wheel-rate limit between knot curvatures."""

    def __init__(self, request, n=41):
        """Tabulate the transitions' gains G(k1, k2) (max of each cell's corners)."""
        b = curvature_bounds(request.rmin, request.speed, request.vehicle, request.limits)
        self.kmax, self.speed, self.request = b.kappa_max, request.speed, request
        k = np.linspace(-self.kmax, self.kmax, n)
        a, c = np.meshgrid(k, k, indexing='ij')
        g = np.zeros_like(a)
        off = a != c
        g[off] = transition_rate_gains(request.vehicle, a[off], c[off])[0]
        for i in range(n):
            g[i, i] = max(g[i, j] for j in (i - 1, i + 1) if 0 <= j < n)
        g[:-1, :-1] = np.maximum.reduce([g[:-1, :-1], g[1:, :-1], g[:-1, 1:], g[1:, 1:]])
        self.gain = RegularGridInterpolator((k, k), g, bounds_error=False, fill_value=None)

    def pieces(self, knots, arcs):
        """Return (length, k1, k2) of the chain's pieces in driving order."""
        ks = np.concatenate(([0.0], knots, [0.0]))
        rate = self.request.limits.max_rate / (
            self.speed * self.gain(np.stack([ks[:-1], ks[1:]], -1)))
        lengths = np.abs(np.diff(ks)) * math.pi / (2.0 * rate)
        out = []
        for i in range(len(knots) + 1):
            out.append((lengths[i], ks[i], ks[i + 1]))
            if i < len(knots):
                out.append((arcs[i], knots[i], knots[i]))
        return out

    def turn(self, knots, arcs):
        """Return the chain as a Turn (exact evaluation)."""
        # The search's knots within 1e-9 kappa_max of 0 or of their neighbour are
        # those: a transition of 1e-13 m would otherwise be dropped as a jump.
        knots = np.where(np.abs(knots) < 1e-9 * self.kmax, 0.0, np.array(knots, dtype=float))
        for i in range(1, len(knots)):
            if abs(knots[i] - knots[i - 1]) < 1e-9 * self.kmax:
                knots[i] = knots[i - 1]
        segs = tuple(Segment(float(n), float(a), float(b)) for n, a, b in
                     self.pieces(knots, arcs) if n > 1e-12)
        total = float(sum(seg.length for seg in segs))
        return Turn('search', segs, {'P0': 0.0, 'E': total}, self.speed)


def _geometry(lengths, k1, k2):
    """Return (points as complex, total heading, length) of trigonometric pieces, sub-sampled."""
    mean, half = 0.5 * (k1 + k2), 0.5 * (k2 - k1)
    turned = mean * lengths
    th0 = np.concatenate(([0.0], np.cumsum(turned)))[:-1]
    frac = (np.arange(_SUB)[:, None] + _UG[None, :]).ravel() / _SUB
    u = lengths[:, None] * frac[None, :]
    span = np.where(lengths > 0.0, lengths, 1.0)[:, None]
    th = th0[:, None] + mean[:, None] * u - (half[:, None] * span / math.pi) * np.sin(
        math.pi * u / span)
    steps = (np.exp(1j * th).reshape(len(lengths), _SUB, len(_WG)) @ _WG
             * (0.5 * lengths / _SUB)[:, None])
    return (np.concatenate(([0j], np.cumsum(steps.ravel()))), float(np.sum(turned)),
            float(np.sum(lengths)))


def _solve(length_of, geometry, goal, target, z0, bounds, edge):
    """Minimise length_of(z) with the goal reached and the edge kept (SLSQP); (L, z) or None."""
    def eq(z):
        pts, heading, _ = geometry(z)
        return np.array([pts[-1].real - goal[0], pts[-1].imag - goal[1], heading - target])

    def keep(z):
        pts = geometry(z)[0]
        return edge.side(pts.real, pts.imag)
    res = minimize(length_of, z0, method='SLSQP', bounds=bounds,
                   constraints=[{'type': 'eq', 'fun': eq}, {'type': 'ineq', 'fun': keep}],
                   options={'maxiter': 300, 'ftol': 1e-12})
    if (not np.all(np.isfinite(res.x)) or np.max(np.abs(eq(res.x))) > 1e-7
            or np.min(keep(res.x)) < -1e-6):
        return None
    return float(res.fun), res.x


def _seeds(request, goal, rng):
    """Return (heading to reach, knots, arcs): the planner's candidates, Dubins's words, random."""
    b = curvature_bounds(request.rmin, request.speed, request.vehicle, request.limits)
    el = pt.Elementary.of(b)
    psi = goal[2] % (2.0 * math.pi)
    out = []
    for path in list(pt.candidates(complex(goal[0], goal[1]), psi, el))[:10]:
        knots, arcs = [], []
        for seg in pt.path_segments(path, el):
            if seg.length > 0.0 and seg.k1 == seg.k2:
                knots.append(seg.k1)
                arcs.append(seg.length)
            elif seg.length > 0.0 and seg.k2 != 0.0:
                knots.append(seg.k2)
                arcs.append(0.0)
        heading = sum(seg.heading_change for seg in pt.path_segments(path, el))
        out.append((heading, np.array(knots), np.array(arcs)))
    d, th = math.hypot(goal[0], goal[1]) / RMIN, math.atan2(goal[1], goal[0])
    for word, t, p, q in _dubins_words(d, -th % (2 * math.pi), (psi - th) % (2 * math.pi)):
        pieces = np.array([t, p, q]) * RMIN
        ex, ey, eh = drive_word(word, pieces, RMIN)
        if math.hypot(ex - goal[0], ey - goal[1]) < 1e-6:
            knots = [0.0 if c == 'S' else (1.0 if c == 'L' else -1.0) * b.kappa_max for c in word]
            out.append((eh, np.array(knots), np.maximum(pieces - 1.0, 0.0)))
    for _ in range(_RANDOM_SEEDS):
        m = int(rng.integers(2, 5))
        knots = rng.uniform(-b.kappa_max, b.kappa_max, m)
        knots[rng.random(m) < 0.3] = 0.0
        out.append((psi + 2.0 * math.pi * int(rng.integers(-1, 1)), knots,
                    rng.uniform(0.0, 4.0, m)))
    return out


def knot_search(chains, goal, seeds, edge):
    """Return the shortest knot chain found to the goal (length, knots, arcs) or None."""
    best = None
    for target, knots, arcs in seeds:
        m = len(knots)

        def geometry(z, m=m):
            lengths, k1, k2 = (np.array(v) for v in zip(*chains.pieces(z[:m], z[m:])))
            return _geometry(lengths, k1, k2)
        z0 = np.concatenate((np.clip(knots, -chains.kmax, chains.kmax), arcs))
        got = _solve(lambda z, g=geometry: g(z)[2], geometry, goal, target, z0,
                     [(-chains.kmax, chains.kmax)] * m + [(0.0, None)] * m, edge)
        if got is not None and (best is None or got[0] < best[0]):
            best = (got[0], got[1][:m], got[1][m:])
    return best


def relaxed_search(request, goal, seeds, edge, n=60):
    """Return the shortest path found with any rate-limited piecewise-linear curvature, m."""
    b = curvature_bounds(request.rmin, request.speed, request.vehicle, request.limits)
    kmax, v = b.kappa_max, request.speed
    best = None
    for target, knots, arcs in seeds[:12]:
        def geometry(z):
            k = np.concatenate(([0.0], z[1:], [0.0]))
            h = np.full(n, z[0] / n)
            return _geometry(h, k[:-1], k[1:])

        def rate_kept(z):
            k = np.concatenate(([0.0], z[1:], [0.0]))
            low = np.where(k[:-1] * k[1:] <= 0.0, 0.0,
                           np.where(np.abs(k[:-1]) < np.abs(k[1:]), k[:-1], k[1:]))
            cap = request.limits.max_rate / (v * _slope(request.vehicle, low)) * z[0] / n
            return np.concatenate((cap - np.diff(k), cap + np.diff(k)))
        lengths = [seg[0] for seg in _knot_pieces_plain(knots, arcs, b.sigma)]
        total = float(sum(lengths))
        s = np.linspace(0.0, total, n + 1)
        k0 = np.interp(s, *_knot_profile(knots, arcs, b.sigma))
        z0 = np.concatenate(([total], k0[1:-1]))

        def eq(z, target=target):
            pts, heading, _ = geometry(z)
            return np.array([pts[-1].real - goal[0], pts[-1].imag - goal[1], heading - target])
        res = minimize(lambda z: z[0], z0, method='SLSQP',
                       bounds=[(0.1, None)] + [(-kmax, kmax)] * (n - 1),
                       constraints=[{'type': 'eq', 'fun': eq},
                                    {'type': 'ineq', 'fun': rate_kept},
                                    {'type': 'ineq', 'fun': lambda z: edge.side(
                                        geometry(z)[0].real, geometry(z)[0].imag)}],
                       options={'maxiter': 300, 'ftol': 1e-10})
        ok = (np.all(np.isfinite(res.x)) and np.max(np.abs(eq(res.x))) < 1e-6
              and np.min(rate_kept(res.x)) > -1e-6)
        if ok and (best is None or res.x[0] < best):
            best = float(res.x[0])
    return best


def _slope(vehicle, kappa):
    """Return the largest |d delta / d kappa| over the steered wheels at each curvature, m."""
    out = np.zeros_like(kappa)
    for terms in _wheel_terms(vehicle):
        if terms is not None:
            out = np.maximum(out, np.abs(_dangle_dkappa(terms[1], terms[2], kappa)))
    return out


def _knot_pieces_plain(knots, arcs, sigma):
    """Return (length, k1, k2) of a knot chain at one curvature rate (a seed's shape)."""
    ks = np.concatenate(([0.0], knots, [0.0]))
    out = []
    for i in range(len(knots) + 1):
        out.append((abs(ks[i + 1] - ks[i]) * math.pi / (2.0 * sigma), ks[i], ks[i + 1]))
        if i < len(knots):
            out.append((arcs[i], knots[i], knots[i]))
    return out


def _knot_profile(knots, arcs, sigma):
    """Return (s, kappa) breakpoints of a seed's curvature profile (piecewise linear)."""
    s, k = [0.0], [0.0]
    for length, _, k2 in _knot_pieces_plain(knots, arcs, sigma):
        s.append(s[-1] + length)
        k.append(k2)
    return np.array(s), np.array(k)


def search_rows(request, rows):
    """Print, for each (W, stagger Rmin, deg), the planner's length and both references."""
    chains = KnotChains(request)
    rng = np.random.default_rng(1)
    print(f'load average {os.getloadavg()[0]:.2f}')
    for w, x, a in rows:
        goal = (x * RMIN, w, math.pi + math.radians(a))
        shortest, word = dubins_length(*goal, RMIN)
        try:
            ours = f'{plan_pose_turn(request, *goal).length / shortest:.4f}'
        except ValueError:
            ours = 'refused'
        edge = pt.edge_through(goal[0], goal[1])
        seeds = _seeds(request, goal, rng)
        best = knot_search(chains, goal, seeds, edge)
        if best is None:
            knot = 'none found'
        else:
            turn = chains.turn(best[1], best[2])
            ex, ey, _ = turn.end_pose
            rate = peak_wheel_rate(turn, request.vehicle)[0]
            knot = (f'{best[0] / shortest:.4f} (peak rate {rate:.6f} rad/s, end off by '
                    f'{math.hypot(ex - goal[0], ey - goal[1]):.1e} m)')
        relaxed = relaxed_search(request, goal, seeds, edge)
        relaxed = 'none found' if relaxed is None else f'{relaxed / shortest:.4f}'
        print(f'W {w:g} m, x {x:+g} Rmin, {a:+g} deg: Dubins {word} {shortest:.3f} m; '
              f'planned {ours}; trigonometric chains at the limit {knot}; '
              f'any rate-limited curvature {relaxed}')


if __name__ == '__main__':
    main()
