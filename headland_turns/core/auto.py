"""
The automatic planner: the shortest smooth turn within the machine's limits.

For a working width W (times the skip: the next pass k working widths away)
the planner turns Rmin, the steering limits and the turn speed into bounds on
curvature and curvature rate (``limits``), asks every family of ``families``
for its turn of width W, keeps those within the bounds and the headland depth
limit, and returns the shortest.  At one constant speed per turn the shortest
is also the fastest; when the speed may vary (a minimum speed is given) the
planner searches the speeds for the turn of least duration.  Every candidate
drives forward only, keeps x >= 0 (never behind the pass-end line), has
continuous curvature and curvature rate (the paper's trigonometric
transitions, eqs. 3-8) and ends on the next pass.

The families' working widths overlap and meet where they are the same curve
(u-arc at L3 = 0 is the dip at r = 0; the dip at r = 1, the tightest
semicircle and the Omega lobe at phi = 0 coincide), so the chosen length is
continuous in W.  The depth can step where two families of equal length but
different shape trade places (the dip and the semicircle; see ``sweep``).

``max_auto_speed`` is the speed advisor for a depth limit: transitions
lengthen with speed under a steering-rate limit, and so does the depth.
"""

from dataclasses import replace
import math

import numpy as np
from scipy.optimize import minimize_scalar

from headland_turns.core import families as fam
from headland_turns.core.limits import curvature_bounds, SteeringLimits
from headland_turns.core.steering import Vehicle
from headland_turns.core.turn import Candidate, Turn
from headland_turns.core.validation import require_positive

#: Relative length difference below which two candidates count as equal.
_TIE_RTOL = 1e-12
#: Relative speed resolution of the speed searches.
_SPEED_RTOL = 1e-6
#: Speeds tried between the minimum and the turn speed for the fastest turn.
_SPEED_GRID = 17


def candidates(width: float, rmin: float, bounds) -> tuple:
    """Return every family's half for ``width`` within ``bounds``, in FAMILIES order."""
    width = require_positive('working width', width)
    halves = (fam.family_half(name, bounds, width, rmin) for name in fam.FAMILIES)
    return tuple(h for h in halves if h is not None)


def shortest(halves, max_depth: float | None = None):
    """
    Return the shortest half whose depth fits ``max_depth`` (None: no limit).

    Ties within a relative 1e-12 go to the earlier family.  Returns None when
    nothing fits.
    """
    best = None
    for half in halves:
        if max_depth is not None and half.depth > max_depth * (1.0 + 1e-12):
            continue
        if best is None or half.length < best.length * (1.0 - _TIE_RTOL):
            best = half
    return best


def _depth_error(width, halves, bounds, max_depth, speed, note=''):
    need = min(halves, key=lambda h: h.depth)
    return ValueError(
        f'max headland depth: a working width of {width:.6g} m needs a headland depth of '
        f'{need.depth:.6g} m (family {need.family}) at {speed:.6g} m/s, '
        f'{need.depth - max_depth:.6g} m more than the limit of {max_depth:.6g} m, with '
        f'|kappa| <= {bounds.kappa_max:.6g} 1/m ({bounds.kappa_source}) and '
        f'|dkappa/dl| <= {bounds.sigma:.6g} 1/m^2 ({bounds.sigma_source}){note}')


def _plan_at(width, rmin, speed, vehicle, limits, max_depth):
    """Return (best half or None, all halves, bounds) at one speed."""
    bounds = curvature_bounds(rmin, speed, vehicle, limits)
    halves = candidates(width, rmin, bounds)
    if not halves:
        raise ValueError(f'internal: no turn family reaches W = {width!r} m')
    return shortest(halves, max_depth), halves, bounds


def plan_auto(width: float, rmin: float, speed: float, side: str = 'left',
              vehicle: Vehicle | None = None, limits: SteeringLimits | None = None,
              max_depth: float | None = None, min_speed: float | None = None) -> Turn:
    """
    Plan the shortest smooth turn to the next pass ``width`` metres to ``side``.

    ``vehicle`` defaults to the paper's machine and ``limits`` to none (the
    paper's transition sharpness).  With ``max_depth`` (m) every turn deeper
    than that is refused.  With ``min_speed`` the speed may vary between it
    and ``speed``: the planner then drives the fastest turn (least duration)
    that fits, which may be a slower one when that fits the depth or allows a
    shorter family.  Raises ValueError naming the binding limit and the
    excess if nothing fits.

    The turn's kind is ``auto:<family>``; its info (``TurnInfo``) holds the
    family, its solved parameter, the bounds and every candidate's length and
    depth.
    """
    width = require_positive('working width', width)
    speed = require_positive('turn speed', speed)
    if max_depth is not None:
        max_depth = require_positive('max headland depth', max_depth)
    limits = SteeringLimits() if limits is None else limits
    best, halves, bounds = _plan_at(width, rmin, speed, vehicle, limits, max_depth)
    if min_speed is not None and limits.max_rate is not None:
        min_speed = require_positive('minimum turn speed', min_speed)
        if min_speed < speed:
            # Only a steering-rate limit ties the geometry to the speed.
            speed, best, halves, bounds = _fastest(width, rmin, min_speed, speed, vehicle,
                                                   limits, max_depth)
    if best is None:
        hint = ('; a lower turn speed shortens the transitions (give a minimum speed)'
                if bounds.sigma_source == 'max steering rate' and min_speed is None else '')
        raise _depth_error(width, halves, bounds, max_depth, speed, hint)
    info = replace(best.info, bounds=bounds,
                   candidates=tuple(Candidate(h.family, h.length, h.depth) for h in halves))
    return replace(best, info=info).turn(speed, side, kind=f'auto:{best.family}')


def _fastest(width, rmin, v_lo, v_hi, vehicle, limits, max_depth):
    """
    Return (speed, best half, halves, bounds) of least duration over [v_lo, v_hi].

    Duration L(v)/v is not monotonic in v (a slower turn may fit a shorter
    family), so a geometric grid of speeds is searched and the best refined
    by a bounded scalar search between its neighbours; speeds whose turn does
    not fit the depth count as infinitely slow.  When nothing fits, the
    speed needing the least depth is returned with best None.
    """
    grid = np.geomspace(v_lo, v_hi, _SPEED_GRID)
    plans = [_plan_at(width, rmin, v, vehicle, limits, max_depth) for v in grid]
    durations = np.array([math.inf if p[0] is None else p[0].length / v
                          for v, p in zip(grid, plans)])
    if not np.isfinite(durations).any():
        i = min(range(len(grid)), key=lambda k: min(h.depth for h in plans[k][1]))
        return (grid[i],) + plans[i]
    i = int(np.argmin(durations))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    penalty = 2.0 * float(durations[i])

    def duration(v):
        half = _plan_at(width, rmin, v, vehicle, limits, max_depth)[0]
        return penalty if half is None else half.length / v
    res = minimize_scalar(duration, bounds=(lo, hi), method='bounded',
                          options={'xatol': _SPEED_RTOL * hi})
    v = float(res.x) if res.fun < durations[i] else float(grid[i])
    return (v,) + _plan_at(width, rmin, v, vehicle, limits, max_depth)


def max_auto_speed(width: float, rmin: float, max_depth: float,
                   vehicle: Vehicle | None = None,
                   limits: SteeringLimits | None = None) -> float:
    """
    Return the highest constant speed at which the planner fits ``max_depth``, m/s.

    Only a steering-rate limit ties the geometry to the speed (sigma falls as
    1/v); without one the answer is infinite if the turn fits at all, and 0 if
    it does not.  The least depth over the families grows with speed (their
    transitions only lengthen as sigma falls; test_auto checks it), so the
    answer is found by bisection to a relative 1e-6.  0 means no speed fits.
    """
    width = require_positive('working width', width)
    max_depth = require_positive('max headland depth', max_depth)
    limits = SteeringLimits() if limits is None else limits

    def fits(v):
        return _plan_at(width, rmin, v, vehicle, limits, max_depth)[0] is not None
    if limits.max_rate is None:
        return math.inf if fits(1.0) else 0.0
    lo, hi = 1.0, 1.0
    if fits(lo):
        while fits(hi * 2.0):
            hi *= 2.0
            if hi > 1e6:
                return math.inf
        lo, hi = hi, hi * 2.0
    else:
        while not fits(lo):
            lo *= 0.5
            if lo < 1e-6:
                return 0.0
        hi = lo * 2.0
    while hi - lo > _SPEED_RTOL * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo
