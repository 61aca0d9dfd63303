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
Sweeps over the working width: the auto planner against the paper's turns.

For every working width of a range this plans the auto turn (``core.auto``),
the paper's modified U- and Omega-turns (Tables 1, 2) and the classical turns
(Figure 1), and tabulates length, headland depth, duration and the peak wheel
steering rate, with what each breaks: Rmin, the steering limits, the pass-end
line (x < 0: a cut back into the crop) or simplicity (a path crossing itself:
a loop), and where a turn is absurd for its width (``analysis.absurdities``:
over 3 times the Dubins length or deeper than 10 Rmin).  ``family_changes``
locates every width where the auto planner switches family and measures the
step in length and depth there.

``pose_sweep`` sweeps the next pass's pose instead (issue 13): a stagger
along the pass, a relative heading off pi and the working width, planned by
``core.pose_turn``, each row with its length against the Dubins length (the
shortest forward path within Rmin, a lower bound of any turn) and its peak
wheel steering rate as a fraction of the limit.

The figure needs matplotlib, imported only by ``plot_sweep``.
"""

from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.analysis import absurdities, dubins_pose_length
from headland_turns.core.frames import wrap_angle
from headland_turns.core.limits import (
    limit_violations, peak_wheel_angle, peak_wheel_rate, SteeringLimits)
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.pose_turn import plan_pose_turn
from headland_turns.core.solvers import brentq
from headland_turns.core.steering import Vehicle
from headland_turns.core.validation import require_positive

#: What a sweep compares, in table order.
SWEEP_KINDS = ('auto', 'u', 'omega', 'classic-u', 'classic-omega')
#: Path spacing of the loop and pass-end checks, m (at most 4000 samples).
CHECK_SPACING = 0.05
#: At most this many widths in one sweep.
MAX_WIDTHS = 10_000
#: Widths examined between two sweep rows of different auto families.
_CHANGE_GRID = 17


@dataclass(frozen=True)
class SweepRow:
    """
    One turn of a sweep, or why there is none (``error``).

    Lengths in m, ``duration`` in s, ``peak_rate`` in rad/s (infinite where the
    curvature jumps), ``peak_angle`` in rad, ``min_x`` the furthest point
    behind the pass-end line (negative: into the crop), ``end_error`` the
    largest miss of the next pass's pose (m or rad), ``loop`` whether the path
    crosses itself, ``violations`` the broken limits (``limit_violations``),
    ``absurd`` how the turn is absurd for its width (``analysis.absurdities``).
    """

    width: float
    kind: str
    family: str = ''
    length: float = math.nan
    depth: float = math.nan
    duration: float = math.nan
    peak_rate: float = math.nan
    peak_angle: float = math.nan
    min_x: float = math.nan
    end_error: float = math.nan
    loop: bool = False
    violations: tuple = ()
    error: str = ''
    absurd: tuple = ()

    @property
    def ok(self) -> bool:
        """Tell whether the turn exists and breaks nothing: limits, field, loop, end."""
        return (not self.error and not self.violations and not self.loop
                and self.min_x >= -1e-9 and self.end_error <= 1e-9)


def parse_widths(text: str) -> np.ndarray:
    """Parse ``A:B:STEP`` (m) into the widths A, A + STEP, ... up to B inclusive."""
    try:
        a, b, step = (float(p) for p in text.split(':'))
    except ValueError:
        raise ValueError(f'widths must be A:B:STEP in metres, got {text!r}') from None
    require_positive('first width A', a)
    require_positive('width step', step)
    if not math.isfinite(b) or b < a:
        raise ValueError(f'widths A:B:STEP need a finite B >= A, got {text!r}')
    n = int(math.floor((b - a) / step * (1 + 1e-12) + 1e-9)) + 1
    if n > MAX_WIDTHS:
        raise ValueError(f'widths {text!r} are {n:,} widths, over {MAX_WIDTHS:,}; '
                         f'give a larger STEP')
    return a + step * np.arange(n)


def self_intersects(x, y) -> bool:
    """Tell whether the polyline through (x, y) crosses itself (non-adjacent pieces)."""
    p = np.column_stack([x, y])
    a, b = p[:-1], p[1:]
    n = len(a)
    if n < 3:
        return False
    d = b - a
    for start in range(0, n, 512):
        i = np.arange(start, min(start + 512, n))[:, None]
        j = np.arange(n)[None, :]

        def cross(u, v):
            return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
        r = a[None, :, :] - a[i[:, 0], None, :]
        denom = cross(d[i[:, 0], None, :], d[None, :, :])
        ok = (j > i + 1) & (np.abs(denom) > 1e-15)
        with np.errstate(divide='ignore', invalid='ignore'):
            t = cross(r, d[None, :, :]) / denom
            u = cross(r, d[i[:, 0], None, :]) / denom
        hit = ok & (t > 1e-12) & (t < 1 - 1e-12) & (u > 1e-12) & (u < 1 - 1e-12)
        if hit.any():
            return True
    return False


@dataclass(frozen=True)
class SweepSettings:
    """
    What every turn of a sweep shares: Rmin (m), the turn speed (m/s) and the rest.

    ``vehicle`` is the machine (None: the paper's), ``limits`` its
    ``SteeringLimits`` (None: none), ``side``, ``skip`` and ``max_depth`` (m)
    the turn's as in ``TurnRequest``.  The auto turn is planned within the
    limits and the depth, the paper's and the classical turns as printed and
    then checked against the limits.  The requests check the values: the
    first bad one raises ValueError.
    """

    rmin: float
    speed: float
    vehicle: Vehicle | None = None
    limits: SteeringLimits | None = None
    side: str = 'left'
    skip: int = 1
    max_depth: float | None = None
    #: The auto planner's options (``TurnRequest``): the node's, so that a
    #: sweep plans the turns the node would.
    design_rate_fraction: float = 1.0
    objective: str = 'shortest'
    max_length: float | None = None

    def __post_init__(self):
        if self.vehicle is None:
            object.__setattr__(self, 'vehicle', Vehicle())

    def request(self, kind: str, width: float) -> TurnRequest:
        """Return the request of one turn of the sweep: ``kind`` at working width ``width``."""
        auto = kind == 'auto'
        return TurnRequest(kind, width, self.rmin, self.speed, self.side, skip=self.skip,
                           max_depth=self.max_depth if auto else None, vehicle=self.vehicle,
                           limits=self.limits if auto else None,
                           design_rate_fraction=self.design_rate_fraction,
                           objective=self.objective, max_length=self.max_length)


def check_turn(turn, span: float, settings: SweepSettings) -> dict:
    """Measure what a sweep row reports about a turn planned ``span`` m to the next pass."""
    n = min(4000, max(200, math.ceil(turn.length / CHECK_SPACING)))
    smp = turn.at_s(np.linspace(0.0, turn.length, n))
    x, y, heading = turn.end_pose
    sign = 1.0 if settings.side == 'left' else -1.0
    end_error = max(abs(x), abs(y - sign * span), abs(wrap_angle(heading - sign * math.pi)))
    vehicle = settings.vehicle
    assert vehicle is not None, "__post_init__ stands the paper's machine in for None"
    return dict(family=turn.family, length=turn.length,
                depth=turn.headland_depth, duration=turn.duration,
                peak_rate=peak_wheel_rate(turn, vehicle)[0],
                peak_angle=peak_wheel_angle(turn, vehicle)[0],
                min_x=min(turn.x_range()[0], float(smp.x.min())), end_error=end_error,
                loop=self_intersects(smp.x, smp.y),
                violations=limit_violations(turn, settings.rmin, vehicle, settings.limits),
                absurd=absurdities(turn, span, settings.rmin))


def sweep(widths, settings: SweepSettings, kinds=SWEEP_KINDS) -> tuple:
    """
    Plan every kind at every working width and check each turn.

    The paper's and the classical turns are planned as printed (no limits)
    and then checked, so that the table shows what they break; the auto turn
    is planned within the limits and the depth.  Every request is built
    before any turn is planned, so that a bad value (a span over 50 Rmin)
    raises ValueError at once.
    """
    requests = [(float(w), kind, settings.request(kind, float(w)))
                for w in widths for kind in kinds]
    rows = []
    for w, kind, request in requests:
        try:
            turn = plan_turn(request)
        except ValueError as exc:
            rows.append(SweepRow(w, kind, error=str(exc)))
            continue
        rows.append(SweepRow(w, kind, **check_turn(turn, request.span, settings)))
    return tuple(rows)


@dataclass(frozen=True)
class PoseRow:
    """
    One pose-to-pose turn of a sweep, or why there is none (``error``).

    The next pass starts at (``stagger``, +-``width``) heading pi +
    ``angle`` (m, m, rad) in the pass-end frame.  ``length`` and ``dubins``
    (the shortest forward path within Rmin) in m and their ``ratio``;
    ``peak_rate`` the peak wheel steering rate, rad/s, and ``rate_fraction``
    that over the steering-rate limit (NaN without limits); ``loop`` whether
    the path crosses itself, ``violations`` the broken limits.
    """

    width: float
    stagger: float
    angle: float
    family: str = ''
    length: float = math.nan
    dubins: float = math.nan
    ratio: float = math.nan
    peak_rate: float = math.nan
    rate_fraction: float = math.nan
    loop: bool = False
    violations: tuple = ()
    error: str = ''


def parse_range(text, name: str, unit: str) -> np.ndarray:
    """Return N values from A to B inclusive, from the strings (A, B, N) of a CLI option."""
    try:
        a, b, n = float(text[0]), float(text[1]), int(text[2])
    except (ValueError, IndexError):
        raise ValueError(f'{name} takes A B N ({unit}, {unit}, a count), got {text!r}') from None
    if not (math.isfinite(a) and math.isfinite(b)) or n < 1 or n > MAX_WIDTHS:
        raise ValueError(f'{name} needs finite A and B and 1 <= N <= {MAX_WIDTHS:,}, '
                         f'got {text!r}')
    if n == 1 and a != b:
        raise ValueError(f'{name} with N = 1 needs A == B, got {text!r}')
    return np.linspace(a, b, n)


def pose_sweep(widths, staggers, angles, settings: SweepSettings) -> tuple:
    """
    Plan the turn to every next-pass pose of the grid widths x staggers x angles.

    Widths in m (the side is ``settings.side``), staggers in m along the
    pass, angles in rad off pi; the auto request of ``settings`` plans each
    (``plan_pose_turn``), and a refusal is a row with its reason.
    """
    sign = 1.0 if settings.side == 'left' else -1.0
    vehicle = settings.vehicle
    assert vehicle is not None, "__post_init__ stands the paper's machine in for None"
    limit = settings.limits.max_rate if settings.limits else None
    rows = []
    for w in widths:
        request = settings.request('auto', float(w))
        for x in staggers:
            for a in angles:
                goal = (float(x), sign * float(w), math.pi + float(a))
                try:
                    turn = plan_pose_turn(request, *goal)
                except ValueError as exc:
                    rows.append(PoseRow(float(w), float(x), float(a), error=str(exc)))
                    continue
                shortest = dubins_pose_length(*goal, settings.rmin)[0]
                rate = peak_wheel_rate(turn, vehicle)[0]
                smp = turn.sample_spacing(CHECK_SPACING)
                rows.append(PoseRow(
                    float(w), float(x), float(a), turn.family, turn.length, shortest,
                    turn.length / shortest, rate, rate / limit if limit else math.nan,
                    self_intersects(smp.x, smp.y),
                    limit_violations(turn, settings.rmin, vehicle, settings.limits)))
    return tuple(rows)


def format_pose_table(rows) -> str:
    """Format a pose sweep as a markdown table, one line per pose."""
    head = ['W m', 'stagger m', 'angle deg', 'family', 'L m', 'Dubins m', 'L/Dubins',
            'rate/limit', 'notes']
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for r in rows:
        cells = [f'{r.width:.2f}', f'{r.stagger:.3f}', f'{math.degrees(r.angle):.2f}']
        if r.error:
            cells += ['refused', '', '', '', '', r.error]
        else:
            notes = ('loop; ' if r.loop else '') + '; '.join(r.violations)
            cells += [r.family, f'{r.length:.3f}', f'{r.dubins:.3f}', f'{r.ratio:.4f}',
                      f'{r.rate_fraction:.4f}' if math.isfinite(r.rate_fraction) else '-',
                      notes]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def summarise_poses(rows) -> dict:
    """Return a pose sweep's verdict: refusals, the median and worst L/Dubins and where."""
    good = [r for r in rows if not r.error]
    ratios = [r.ratio for r in good]
    worst = max(good, key=lambda r: r.ratio, default=None)
    return {
        'poses': len(rows),
        'refused': len(rows) - len(good),
        'median_ratio': float(np.median(ratios)) if ratios else math.nan,
        'worst_ratio': worst.ratio if worst else math.nan,
        'worst_at': ([worst.width, worst.stagger, math.degrees(worst.angle)]
                     if worst else []),
        'max_rate_fraction': max((r.rate_fraction for r in good), default=math.nan),
        'loops': sum(1 for r in good if r.loop),
        'violations': sum(1 for r in good if r.violations),
    }


def family_changes(rows, settings: SweepSettings) -> list:
    """
    Locate each width where auto changes family and measure the steps there.

    Between two sweep rows of different families the interval is searched on
    a finer grid, each switch bracketed to ~1e-12 m and the turns either side
    of it (1e-9 m away) compared.
    Returns dicts: width, before, after, d_length (m), d_depth (m).

    At W_semi (Omega lobe to semicircle or dip) the length is continuous but
    steep: a rate-limited lobe's lateral swing grows as the cube of its
    length, so the step measured 1e-9 m either side is ~2e-4 m and shrinks as
    the cube root of the distance.  Where the dip and the semicircle trade
    places their lengths are equal but their depths differ (a few cm).
    """
    auto = [r for r in rows if r.kind == 'auto' and not r.error]
    out = []

    def family(w):
        return plan_turn(settings.request('auto', w)).family
    for r0, r1 in zip(auto[:-1], auto[1:]):
        if r0.family == r1.family:
            continue
        # A row interval may hold more than one switch: look closer first.
        grid = np.linspace(r0.width, r1.width, _CHANGE_GRID)
        fams = [r0.family] + [family(w) for w in grid[1:-1]] + [r1.family]
        for lo, hi, before, after in zip(grid[:-1], grid[1:], fams[:-1], fams[1:]):
            if before != after:
                out.append(_measure_change(lo, hi, before, family, settings))
    return out


def _measure_change(lo, hi, before, family, settings, eps=1e-9):
    """Bisect the switch away from ``before`` in [lo, hi]; compare turns eps either side."""
    wb = brentq(lambda w: -1.0 if family(w) == before else 1.0, lo, hi, xtol=1e-12)
    a = plan_turn(settings.request('auto', wb - eps))
    b = plan_turn(settings.request('auto', wb + eps))
    return dict(width=wb, before=a.family, after=b.family,
                d_length=b.length - a.length, d_depth=b.headland_depth - a.headland_depth)


def _cell(row):
    if row.error:
        return '-'
    mark = '!' if row.violations else ''
    mark += 'x' if row.min_x < -1e-9 else ''
    mark += 'o' if row.loop else ''
    return f'{row.length:.2f}{mark}'


def format_table(rows, kinds=SWEEP_KINDS) -> str:
    """
    Format the sweep as a markdown table, one line per working width.

    The auto turn gets its family, length, depth, duration and peak rate; the
    other kinds their length, '-' where they do not exist, with '!' where they
    break a limit, 'x' where they cut behind the pass-end line, 'o' for a loop.
    """
    by_width: dict[float, dict[str, SweepRow]] = {}
    for row in rows:
        by_width.setdefault(row.width, {})[row.kind] = row
    others = [k for k in kinds if k != 'auto']
    head = ['W m', 'auto family', 'L m', 'depth m', 'T s', 'rate deg/s', 'ok']
    head += [f'{k} L m' for k in others]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    for w, kinds_row in by_width.items():
        a = kinds_row.get('auto')
        if a is None or a.error:
            cells = [f'{w:.2f}', 'FAILED: ' + (a.error if a else 'not planned'),
                     '', '', '', '', 'no']
        else:
            cells = [f'{w:.2f}', a.family, f'{a.length:.3f}', f'{a.depth:.3f}',
                     f'{a.duration:.3f}', f'{math.degrees(a.peak_rate):.2f}',
                     'yes' if a.ok else 'NO']
        cells += [_cell(kinds_row[k]) if k in kinds_row else '' for k in others]
        lines.append('| ' + ' | '.join(cells) + ' |')
    return '\n'.join(lines)


def summarise(rows) -> dict:
    """Return the sweep's verdict on the auto turns: failures, loops, incursions, margins."""
    auto = [r for r in rows if r.kind == 'auto']
    good = [r for r in auto if not r.error]
    return {
        'widths': len(auto),
        'failures': sum(1 for r in auto if r.error),
        'violations': sum(1 for r in good if r.violations),
        'loops': sum(1 for r in good if r.loop),
        'incursions': sum(1 for r in good if r.min_x < -1e-9),
        'min_x': min((r.min_x for r in good), default=math.nan),
        'max_end_error': max((r.end_error for r in good), default=math.nan),
        'max_peak_rate': max((r.peak_rate for r in good), default=math.nan),
        'absurd': sum(1 for r in good if r.absurd),
        'families': sorted({r.family for r in good}),
    }


def plot_sweep(rows, path: str, rate_limit: float | None = None, title: str = ''):
    """Write length, depth, duration and peak steering rate against W to ``path`` (PNG)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 2, figsize=(13, 9), constrained_layout=True)
    fig.suptitle(title or 'headland turns against the working width')
    panels = (('length', 'length [m]', 1.0), ('depth', 'headland depth [m]', 1.0),
              ('duration', 'duration [s]', 1.0),
              ('peak_rate', 'peak wheel steering rate [deg/s]', math.degrees(1.0)))
    kinds = [k for k in SWEEP_KINDS if any(r.kind == k for r in rows)]
    for ax, (field, label, scale) in zip(axes.flat, panels):
        for kind in kinds:
            sel = [r for r in rows if r.kind == kind and not r.error]
            w = np.array([r.width for r in sel])
            v = np.array([getattr(r, field) for r in sel]) * scale
            finite = np.isfinite(v)
            if kind == 'auto':
                ax.plot(w[finite], v[finite], 'k-', lw=2.0, label='auto', zorder=3)
                for fam in sorted({r.family for r in sel}):
                    m = np.array([r.family == fam for r in sel]) & finite
                    ax.plot(w[m], v[m], 'o', ms=3, label=f'auto: {fam}', zorder=4)
            elif finite.any():
                bad = np.array([bool(r.violations) for r in sel]) & finite
                line, = ax.plot(w[finite], v[finite], '-', lw=1.0, label=kind)
                ax.plot(w[bad], v[bad], 'x', color=line.get_color(), ms=4)
        if field == 'peak_rate' and rate_limit is not None:
            ax.axhline(math.degrees(rate_limit), color='tab:red', ls='--', lw=1.0,
                       label='steering-rate limit')
        if field == 'peak_rate':
            ax.set_title('classical turns: infinite (curvature jumps); x: breaks a limit',
                         fontsize=9)
        ax.set(xlabel='working width W [m]', ylabel=label)
        ax.grid(True, alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=2)
    axes[1, 1].legend(fontsize=7)
    fig.savefig(path, dpi=90)
    plt.close(fig)
