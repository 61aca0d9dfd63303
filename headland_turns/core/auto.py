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
limit, and returns the shortest.

Under a steering-rate limit the curvature-rate bound is each candidate's own:
a trigonometric transition k1 -> k2 of length L peaks at a wheel rate
v (|k2 - k1| pi / (2 L)) G(k1, k2) (``limits.transition_rate_gains``), linear
in the curvature rate sigma at fixed curvatures, so a secant search on
log sigma from the conservative bound (the worst wheel's gain at full lock,
always within the limit) finds the sigma at which the family's exact peak
meets the limit (to 1e-5, never above it).  The paper's U- and Omega-turns
are candidates wherever their exact wheel rates and curvature fit.  The
binding rate is the machine's times ``design_rate_fraction`` (the node's
``turn.design_rate_fraction``), which keeps steering rate in reserve for
the follower; the paper's named turns are the user's choice and ``plan``
checks them against the machine's own limit.  The objective 'gentlest'
returns instead the turn of least peak wheel rate whose length and depth
fit ``max_length`` and ``max_depth``.  At one constant speed per turn the shortest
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

from dataclasses import dataclass, field, replace
import math

import numpy as np

from headland_turns.core import families as fam
from headland_turns.core.limits import (
    BOUND_RTOL, curvature_bounds, CurvatureBounds, peak_curvature, SteeringLimits,
    transition_rate_gains)
from headland_turns.core.request import TurnRequest
from headland_turns.core.solvers import brentq, minimize_scalar
from headland_turns.core.steering import Vehicle
from headland_turns.core.turn import Candidate, Turn
from headland_turns.core.validation import require_positive

#: Relative length difference below which two candidates count as equal.
_TIE_RTOL = 1e-12
#: Relative speed resolution of the speed searches.
_SPEED_RTOL = 1e-6
#: Speeds tried between the minimum and the turn speed for the fastest turn.
_SPEED_GRID = 17
#: A family's sharpest turn peaks within this fraction below the rate limit
#: (the issue asks for 1 %; 1e-5 costs one build less per family than 1e-9
#: and leaves the length within ~1e-6 of the limit's).
_RATE_RTOL = 1e-5
#: The rate searches aim this far below the limit, inside the window above.
_RATE_AIM = 0.5 * _RATE_RTOL
#: Steps of the search for a family's sharpest turn (it takes 1 to 4).
_RATE_STEPS = 12
#: The order in which the families are searched under a rate limit: the
#: u-arc (closed form) first, so that its length can spare the others' search.
_SEARCH_ORDER = ('u-arc', 'dip', 'omega-lobe', 'semicircle')
#: Relative resolution of the curvature rate of the gentlest turn, and the
#: log-sigma step (a factor 2) and number of steps of its scans.
_GENTLE_RTOL = 1e-9
_STEP = math.log(2.0)
_SCAN_STEPS = 10
#: Halvings of sigma that bracket the budget from the sharpest turn down.  A
#: budget always breaks on the way (each transition grows as 1/sigma), but
#: far below the sharpest: a slow turn under a fast steering limit may plan
#: 1000 times gentler than its limit allows (0.25 m/s at 3 rad/s: 2^10).
_BRACKET_STEPS = 80


@dataclass(frozen=True)
class _Option:
    """
    One candidate: a family's half, the bounds it was built within, its peak wheel rate.

    The peak (rad/s) is None where nothing needed it (no rate limit, the
    shortest turn asked for); ``_Machine.rated`` fills it in.
    """

    half: fam.Half
    bounds: CurvatureBounds
    peak_rate: float | None = None

    @property
    def rate(self) -> float:
        """Return the peak wheel rate, rad/s, of a rated candidate."""
        assert self.peak_rate is not None, 'an unrated candidate (see _Machine.rated)'
        return self.peak_rate

    @property
    def length(self) -> float:
        return self.half.length

    @property
    def depth(self) -> float:
        return self.half.depth

    @property
    def family(self) -> str:
        return self.half.family


@dataclass(frozen=True)
class _Machine:
    """What every candidate is built for and checked against at one speed."""

    width: float
    rmin: float
    speed: float
    vehicle: Vehicle
    limits: SteeringLimits
    bounds: CurvatureBounds

    @property
    def max_rate(self) -> float | None:
        return self.limits.max_rate

    #: Gain G of each transition (k1, k2) met so far (``limits.transition_rate_gains``):
    #: the families' rises to a kappa_max they reach share it.  One plan's scratch.
    known: dict = field(default_factory=dict, compare=False, repr=False)

    def gain(self, k1: float, k2: float) -> float:
        """Return the transition's G, m: a wheel's peak rate is v |dkappa/dl| G."""
        key = (k1, k2) if k1 <= k2 else (k2, k1)  # driven backwards: the same rates
        if key not in self.known:
            self.known[key] = float(transition_rate_gains(self.vehicle, [k1], [k2])[0][0])
        return self.known[key]

    def peak(self, half: fam.Half) -> float:
        """Return the exact peak wheel steering rate of the whole turn of ``half``, rad/s."""
        return self.speed * max([self.gain(seg.k1, seg.k2) * abs(seg.k2 - seg.k1) * math.pi
                                 / (2.0 * seg.length)
                                 for seg in half.segments if seg.is_transition] or [0.0])

    def rated(self, option: '_Option') -> '_Option':
        """Return ``option`` with its peak wheel rate."""
        if option.peak_rate is not None:
            return option
        return replace(option, peak_rate=self.peak(option.half))

    def fits(self, rate: float) -> bool:
        return self.max_rate is None or rate <= self.max_rate * (1.0 + BOUND_RTOL)


def design_limits(request: TurnRequest) -> SteeringLimits:
    """
    Return the limits auto plans within: the rate limit times the design fraction.

    The angle limit and Rmin stay the machine's: only steering rate is kept
    in reserve, for the follower's corrections and the lag inversion.
    """
    lim = SteeringLimits() if request.limits is None else request.limits
    if lim.max_rate is None or request.design_rate_fraction == 1.0:
        return lim
    return SteeringLimits(lim.max_angle, lim.max_rate * request.design_rate_fraction)


def _machine(request: TurnRequest, speed: float) -> _Machine:
    vehicle = Vehicle() if request.vehicle is None else request.vehicle
    limits = design_limits(request)
    bounds = curvature_bounds(request.rmin, speed, vehicle, limits)
    return _Machine(request.span, request.rmin, speed, vehicle, limits, bounds)


def candidates(width: float, rmin: float, bounds) -> tuple:
    """Return every family's half for ``width`` within ``bounds``, in FAMILIES order."""
    width = require_positive('working width', width)
    halves = (fam.family_half(name, bounds, width, rmin) for name in fam.FAMILIES)
    return tuple(h for h in halves if h is not None)


def _paper_option(name: str, m: _Machine) -> _Option | None:
    """
    Return the paper's turn ``name`` if it reaches the width within the limits, exactly.

    Without a rate limit the curvature rate is bounded by the paper's own
    sharpness, as for every family; with one, its wheel rates are checked
    (``limits.peak_transition_rate``), not a bound on its curvature rate.
    """
    build = fam.paper_u if name == 'u' else fam.paper_omega
    if m.max_rate is None:
        half = build(m.bounds, m.width, m.rmin)
        return None if half is None else _Option(half, m.bounds)
    half = build(None, m.width, m.rmin)
    if half is None or peak_curvature(half.segments) > m.bounds.kappa_max * (1.0 + BOUND_RTOL):
        return None
    rate = m.peak(half)
    return _Option(half, m.bounds, rate) if m.fits(rate) else None


def _build(name: str, m: _Machine, sigma: float, rated: bool = True) -> _Option | None:
    """Return the family's half at curvature rate ``sigma`` (with its peak wheel rate)."""
    bounds = replace(m.bounds, sigma=sigma)
    half = fam.family_half(name, bounds, m.width, m.rmin)
    if half is None:
        return None
    return _Option(half, bounds, m.peak(half) if rated else None)


#: Each family's first transition rises from 0 to min(kappa_max, sqrt(c sigma)),
#: c for its tightest shapes (the u-arc and the dip at r = 0: 1; the
#: semicircle, the dip at r = 1 and the Omega lobe at phi = 0: 2).
_RISE_FACTORS = {'u-arc': (1.0,), 'dip': (1.0, 2.0), 'semicircle': (2.0,), 'omega-lobe': (2.0,)}
#: Fixed-point steps of each first guess.
_GUESS_STEPS = 2


def _first_guesses(name: str, m: _Machine):
    """
    Yield curvature rates to start a family's search from, the conservative bound last.

    The family's first transition 0 -> kp, kp = min(kappa_max, sqrt(c sigma)),
    peaks at v sigma G(0, kp): a fixed point in sigma, a few cheap steps from
    the conservative bound, and exact for a family whose peak is there (the
    u-arc at kappa_max).  The conservative bound is always within the limit;
    a family that does not reach W there may at a higher sigma, which
    shrinks its smallest width.
    """
    assert m.max_rate is not None, 'only a rate limit is searched'
    for c in _RISE_FACTORS[name]:
        sigma = m.bounds.sigma
        for _ in range(_GUESS_STEPS):
            kp = min(m.bounds.kappa_max, math.sqrt(c * sigma))
            sigma = m.max_rate * (1.0 - _RATE_AIM) / (m.speed * m.gain(0.0, kp))
        yield sigma
    yield m.bounds.sigma


def _sharpest(name: str, m: _Machine) -> _Option | None:
    """
    Return the family's turn whose exact peak wheel rate meets the rate limit.

    The peak is v sigma G, G depending on sigma only through the family's
    curvatures, so a secant search on log sigma for peak = limit converges
    in a few steps, from the first of ``_first_guesses`` at which the family
    reaches W.  It keeps the sharpest turn found within the limit and never
    returns one beyond it: the conservative turn if the search misbehaves.
    """
    limit = m.max_rate
    assert limit is not None, 'only a rate limit is searched'
    target = limit * (1.0 - _RATE_AIM)
    best: _Option | None = None
    option: _Option | None = None
    guesses = _first_guesses(name, m)
    sigma = m.bounds.sigma
    while option is None:
        start = next(guesses, None)
        if start is None:
            return None
        sigma = start
        option = _build(name, m, sigma)
    prev = None
    for _ in range(_RATE_STEPS):
        # Past the end of the family's widths the search stops: there it is
        # the neighbouring family's turn (the u-arc, the semicircle), which
        # reaches W at a higher curvature rate and is shorter there.
        if option is None or option.rate <= 0.0:
            break
        # Within the limit itself, not its checking slack: the guard.
        if option.rate <= limit and (best is None or option.bounds.sigma > best.bounds.sigma):
            best = option
        if best is not None and best.rate >= limit * (1.0 - _RATE_RTOL):
            break
        err = math.log(option.rate / target)
        # Secant on log peak against log sigma; slope 1 (peak linear in sigma) at first.
        slope = 1.0
        if prev is not None and prev[0] != math.log(sigma):
            slope = (err - prev[1]) / (math.log(sigma) - prev[0])
            if not 0.2 < slope < 5.0:
                slope = 1.0
        prev = (math.log(sigma), err)
        sigma = math.exp(math.log(sigma) - err / slope)
        option = _build(name, m, sigma)
    if best is None:
        fallback = _build(name, m, m.bounds.sigma)
        best = fallback if fallback is not None and fallback.rate <= limit else None
    return best


def _options(m: _Machine, request) -> tuple:
    """
    Return every family's sharpest turn within the limits, in FAMILIES order.

    Under a rate limit the semicircle is left out where it cannot be the
    shortest turn within the budgets (see below).
    """
    if m.max_rate is None:
        plain = [_paper_option(n, m) for n in fam.PAPER_FAMILIES]
        plain += [_build(n, m, m.bounds.sigma, rated=False) for n in fam.FAMILIES
                  if n not in fam.PAPER_FAMILIES]
        return tuple(o for o in plain if o is not None)
    found: dict = {n: _paper_option(n, m) for n in fam.PAPER_FAMILIES}
    for n in _SEARCH_ORDER:
        # A semicircle's curvature never falls along its half, so by
        # Chebyshev's integral inequality (y_H is the integral of sin(theta)
        # / kappa over the heading, L/2 that of 1 / kappa) its length is at
        # least pi W / 2 at any curvature rate: the shortest turn needs no
        # search of it when a shorter one within the budgets is known.
        known = [o.length for o in found.values()
                 if o is not None and _within_budgets(o, request)]
        if (n == 'semicircle' and request.objective == 'shortest' and known
                and min(known) < 0.5 * math.pi * m.width * (1.0 - _TIE_RTOL)):
            continue
        # The dip reaches W only below the curvature rate where the u-arc
        # starts to (its r = 0 end is the u-arc with L3 = 0), and both
        # lengthen and deepen as sigma falls: a u-arc within the limits is
        # shorter and shallower than any dip.
        if n == 'dip' and found.get('u-arc') is not None:
            continue
        found[n] = _sharpest(n, m)
    return tuple(found[n] for n in fam.FAMILIES if found.get(n) is not None)


def _within_budgets(option, request) -> bool:
    return ((request.max_depth is None or option.depth <= request.max_depth * (1.0 + 1e-12))
            and (request.max_length is None
                 or option.length <= request.max_length * (1.0 + 1e-12)))


def shortest(halves, max_depth: float | None = None, max_length: float | None = None):
    """
    Return the shortest half whose depth and length fit the budgets (None: no limit).

    Ties within a relative 1e-12 go to the earlier family.  Returns None when
    nothing fits.
    """
    best = None
    for half in halves:
        if max_depth is not None and half.depth > max_depth * (1.0 + 1e-12):
            continue
        if max_length is not None and half.length > max_length * (1.0 + 1e-12):
            continue
        if best is None or half.length < best.length * (1.0 - _TIE_RTOL):
            best = half
    return best


def _gentlest_of(name: str, m: _Machine, request, sharpest, seeds=(),
                 scan: bool = True) -> _Option | None:
    """
    Return the family's turn of least curvature rate (so wheel rate) within the budgets.

    ``sharpest`` is its sharpest turn within the limits, or None.  Lowering
    sigma lowers the peak wheel rate (v sigma G) and lengthens and deepens
    the turn, so the gentlest one meets a budget or the end of the family's
    widths: Brent's method on log sigma, from a turn within the budgets.
    That is the sharpest, or one at a ``seeds`` sigma (where another
    family's gentlest turn ended: the families meet at the ends of their
    widths, and the dip may reach W only in a narrow band of sigma), or the
    first of a downward scan from above the conservative bound (``scan``).
    """
    if name in fam.PAPER_FAMILIES:
        return sharpest if sharpest is not None and _within_budgets(sharpest, request) else None
    top = math.inf if m.max_rate is not None else m.bounds.sigma * (1.0 + 1e-12)

    def fit(log_sigma):
        o = _build(name, m, math.exp(log_sigma))
        ok = (o is not None and math.exp(log_sigma) <= top and _within_budgets(o, request)
              and (m.max_rate is None or o.peak_rate <= m.max_rate))
        return o if ok else None

    def excess(log_sigma):
        o = _build(name, m, math.exp(log_sigma), rated=False)
        if o is None:
            return 1.0
        return max(-1.0 if request.max_depth is None else o.depth / request.max_depth - 1.0,
                   -1.0 if request.max_length is None else o.length / request.max_length - 1.0)
    if sharpest is not None and _within_budgets(sharpest, request):
        hi = math.log(sharpest.bounds.sigma)
    else:
        start = math.log(m.bounds.sigma) + (_STEP if m.max_rate is not None else 0.0)
        # Just past the ends found to Brent's tolerance on log sigma.
        near = [math.log(x) + d * 10.0 * _GENTLE_RTOL * (1.0 + abs(math.log(x)))
                for x in seeds for d in (-1.0, 1.0)]
        scanned = [start - k * _STEP for k in range(_SCAN_STEPS)] if scan else []
        first = next((x for x in near + scanned if fit(x) is not None), None)
        if first is None:
            return None
        hi = first
    lo = hi
    for _ in range(_BRACKET_STEPS):
        lo -= _STEP
        if fit(lo) is None:
            break
        hi = lo
    else:
        return fit(hi)
    root = brentq(excess, lo, hi, xtol=_GENTLE_RTOL, rtol=_GENTLE_RTOL)
    # Brent brackets the root; the side within the budgets is the one returned.
    for log_sigma in (root, root + 2.0 * _GENTLE_RTOL * max(1.0, abs(root)), hi):
        got = fit(log_sigma)
        if got is not None:
            return got
    return None


def _gentlest(options, m: _Machine, request):
    """Return the candidate of least peak wheel rate within the budgets, and all of them."""
    sharpest = {o.family: o for o in options}
    gentle: dict = {}
    seeds: tuple = ()
    # First each family on its own, then the ones not found again from where
    # the others' gentlest turns ended, until no new one is found.
    for scan in [True] + [False] * len(fam.FAMILIES):
        for n in fam.FAMILIES:
            if n not in gentle:
                found = _gentlest_of(n, m, request, sharpest.get(n), seeds, scan)
                if found is not None:
                    gentle[n] = found
        new = tuple(o.bounds.sigma for o in gentle.values() if o.bounds.sigma not in seeds)
        if not new:
            break
        seeds = new
    fitting = [m.rated(gentle[n]) for n in fam.FAMILIES if n in gentle]
    best = None
    for o in fitting:
        if best is None or o.rate < best.rate * (1.0 - _TIE_RTOL):
            best = o
    return best, tuple(fitting) if fitting else options


def _depth_error(request, halves, bounds, speed, note=''):
    need = min(halves, key=lambda h: h.depth)
    return ValueError(
        f'max headland depth: a working width of {request.span:.6g} m needs a headland depth '
        f'of {need.depth:.6g} m (family {need.family}) at {speed:.6g} m/s, '
        f'{need.depth - request.max_depth:.6g} m more than the limit of '
        f'{request.max_depth:.6g} m, with |kappa| <= {bounds.kappa_max:.6g} 1/m '
        f'({bounds.kappa_source}) and |dkappa/dl| <= {bounds.sigma:.6g} 1/m^2 '
        f'({bounds.sigma_source}){note}')


def _budget_error(request, options, bounds, speed, note=''):
    """Name the budget that nothing fits: the depth first, then the length."""
    if request.max_depth is not None and not any(
            o.depth <= request.max_depth * (1.0 + 1e-12) for o in options):
        return _depth_error(request, options, bounds, speed, note)
    fit = [o for o in options if request.max_depth is None
           or o.depth <= request.max_depth * (1.0 + 1e-12)]
    need = min(fit, key=lambda o: o.length)
    return ValueError(
        f'max turn length: a working width of {request.span:.6g} m needs a turn of '
        f'{need.length:.6g} m (family {need.family}) at {speed:.6g} m/s, '
        f'{need.length - request.max_length:.6g} m more than the limit of '
        f'{request.max_length:.6g} m{note}')


def _require_auto(request):
    if request.kind != 'auto':
        raise ValueError(f"the auto planner plans turn type 'auto', got {request.kind!r}; "
                         'plan_turn plans every type')


def _rate_limited(request) -> bool:
    """Tell whether a steering-rate limit ties the geometry to the speed."""
    return request.limits is not None and request.limits.max_rate is not None


def _plan_at(request, speed):
    """Return (best candidate or None, all candidates, conservative bounds) at one speed."""
    m = _machine(request, speed)
    options = _options(m, request)
    if not options:
        raise ValueError(f'internal: no turn family reaches W = {request.span!r} m')
    if request.objective == 'gentlest':
        best, options = _gentlest(options, m, request)
        return best, options, m.bounds
    return shortest(options, request.max_depth, request.max_length), options, m.bounds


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
                and request.objective == 'shortest' else '')
        raise _budget_error(request, halves, bounds, speed, hint)
    half = best.half
    info = replace(half.info, bounds=best.bounds,
                   candidates=tuple(Candidate(h.family, h.length, h.depth) for h in halves))
    return replace(half, info=info).turn(speed, request.side, kind=f'auto:{half.family}')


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
