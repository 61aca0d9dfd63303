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
from headland_turns.core.limits import curvature_bounds
from headland_turns.core.request import TurnRequest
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


def _depth_error(request, halves, bounds, speed, note=''):
    need = min(halves, key=lambda h: h.depth)
    return ValueError(
        f'max headland depth: a working width of {request.span:.6g} m needs a headland depth '
        f'of {need.depth:.6g} m (family {need.family}) at {speed:.6g} m/s, '
        f'{need.depth - request.max_depth:.6g} m more than the limit of '
        f'{request.max_depth:.6g} m, with |kappa| <= {bounds.kappa_max:.6g} 1/m '
        f'({bounds.kappa_source}) and |dkappa/dl| <= {bounds.sigma:.6g} 1/m^2 '
        f'({bounds.sigma_source}){note}')


def _require_auto(request):
    if request.kind != 'auto':
        raise ValueError(f"the auto planner plans turn type 'auto', got {request.kind!r}; "
                         'plan_turn plans every type')


def _rate_limited(request) -> bool:
    """Tell whether a steering-rate limit ties the geometry to the speed."""
    return request.limits is not None and request.limits.max_rate is not None


def _plan_at(request, speed):
    """Return (best half or None, all halves, bounds) for ``request`` at one speed."""
    bounds = curvature_bounds(request.rmin, speed, request.vehicle, request.limits)
    halves = candidates(request.span, request.rmin, bounds)
    if not halves:
        raise ValueError(f'internal: no turn family reaches W = {request.span!r} m')
    return shortest(halves, request.max_depth), halves, bounds


def plan_auto(request: TurnRequest) -> Turn:
    """
    Plan the shortest smooth turn to the next pass that ``request`` asks for.

    The request is of type 'auto'; its span (skip working widths) is the
    distance to the next pass, towards its side.  Its vehicle defaults to the
    paper's machine and its limits to none (the paper's transition
    sharpness).  With a max depth every turn deeper than that is refused.
    With a min speed the speed may vary between it and the request's speed:
    the planner then drives the fastest turn (least duration) that fits,
    which may be a slower one when that fits the depth or allows a shorter
    family.  Raises ValueError naming the binding limit and the excess if
    nothing fits.

    The turn's kind is ``auto:<family>``; its info (``TurnInfo``) holds the
    family, its solved parameter, the bounds and every candidate's length and
    depth.
    """
    _require_auto(request)
    speed = request.speed
    best, halves, bounds = _plan_at(request, speed)
    # Only a steering-rate limit ties the geometry to the speed.
    if request.min_speed is not None and _rate_limited(request) and request.min_speed < speed:
        speed, best, halves, bounds = _fastest(request)
    if best is None:
        hint = ('; a lower turn speed shortens the transitions (give a minimum speed)'
                if bounds.sigma_source == 'max steering rate' and request.min_speed is None
                else '')
        raise _depth_error(request, halves, bounds, speed, hint)
    info = replace(best.info, bounds=bounds,
                   candidates=tuple(Candidate(h.family, h.length, h.depth) for h in halves))
    return replace(best, info=info).turn(speed, request.side, kind=f'auto:{best.family}')


def _fastest(request):
    """
    Return (speed, best half, halves, bounds) of least duration from min speed to speed.

    Duration L(v)/v is not monotonic in v (a slower turn may fit a shorter
    family), so a geometric grid of speeds is searched and the best refined
    by a bounded scalar search between its neighbours; speeds whose turn does
    not fit the depth count as infinitely slow.  When nothing fits, the
    speed needing the least depth is returned with best None.
    """
    grid = np.geomspace(request.min_speed, request.speed, _SPEED_GRID)
    plans = [_plan_at(request, v) for v in grid]
    durations = np.array([math.inf if p[0] is None else p[0].length / v
                          for v, p in zip(grid, plans)])
    if not np.isfinite(durations).any():
        i = min(range(len(grid)), key=lambda k: min(h.depth for h in plans[k][1]))
        return (grid[i],) + plans[i]
    i = int(np.argmin(durations))
    lo, hi = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    penalty = 2.0 * float(durations[i])

    def duration(v):
        half = _plan_at(request, v)[0]
        return penalty if half is None else half.length / v
    res = minimize_scalar(duration, bounds=(lo, hi), method='bounded',
                          options={'xatol': _SPEED_RTOL * hi})
    v = float(res.x) if res.fun < durations[i] else float(grid[i])
    return (v,) + _plan_at(request, v)


def max_auto_speed(request: TurnRequest) -> float:
    """
    Return the highest constant speed at which the planner fits the request's depth, m/s.

    The request is of type 'auto' with a max depth; its own speed and min
    speed play no part.  Only a steering-rate limit ties the geometry to the
    speed (sigma falls as 1/v); without one the answer is infinite if the
    turn fits at all, and 0 if it does not.  The least depth over the
    families grows with speed (their transitions only lengthen as sigma
    falls; test_auto checks it), so the answer is found by bisection to a
    relative 1e-6.  0 means no speed fits.
    """
    _require_auto(request)
    if request.max_depth is None:
        raise ValueError('the highest speed that fits a headland depth needs a max headland '
                         'depth in the request')

    def fits(v):
        return _plan_at(request, v)[0] is not None
    if not _rate_limited(request):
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
