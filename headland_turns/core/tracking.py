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
Following a planned turn by where the machine is, not by the clock.

A stream indexed by time alone drifts as soon as the tractor's speed differs
from the plan.  Here the setpoint follows the machine's measured pose instead:

- ``project`` finds the machine's arc-length progress s along the turn.  It
  searches only a window ahead of the last progress and never goes back, so
  it cannot jump back along the path or skip across to another part of a
  loop (the two halves of a tight Omega-turn pass within W of each other).
- ``commanded_curvature`` adds to the feedforward curvature kappa(s) of the
  plan a bounded feedback from the lateral and heading errors.  Linearised,
  the errors then obey e'' + (2 zeta / L) e' + e / L^2 = 0 in arc length, so
  an offset decays over the distance L (``FeedbackGains.lookahead``) whatever
  the speed.

Curvature is the one input that model I and model II share, so the wheel
angles and rates follow from it by eqs. 15-18 (``steering``); the rates use
the measured speed: d delta/dt = d delta/d kappa * v_measured * dkappa/ds.

- ``GripEstimate`` and ``update_grip`` measure how much of the wheels'
  curvature the machine really drives (tyres that slip sideways drive less):
  the least-squares ratio of the measured curvature (odometry's yaw rate over
  its speed) to the wheels' curvature, forgetting over a distance.  Steering
  the wheels to kappa / grip then drives kappa, as far as the machine's
  curvature limit allows: a turn planned with a curvature margin leaves room.
- ``lag_compensated`` turns those wheel angles into the commands of a steering
  actuator with a first-order lag: u = delta + tau d delta/dt, the lag's exact
  inverse.  It needs the steering rate to be continuous, which is what the
  paper's transition curves give; with it the lag costs micrometres, not
  centimetres, whether the stream is indexed by time or by odometry.
"""

import bisect
from dataclasses import dataclass, replace
import functools
import math

import numpy as np

from headland_turns.core.frames import wrap_angle
from headland_turns.core.steering import steered_terms
from headland_turns.core.validation import require_finite, require_non_negative, require_positive

#: Spacing of the coarse search along the window, m.
SEARCH_RESOLUTION = 0.05
#: Newton steps refining the nearest grid point (quadratic: 3 reach 1e-10 m).
NEWTON_STEPS = 4


def clip(values, low, high) -> np.ndarray:
    """
    Clip ``values`` to [``low``, ``high``]: np.clip's values, signed zeros and NaN too.

    A control tick clips a dozen small arrays, where np.clip's own overhead
    would cost more than the clipping.
    """
    return np.minimum(high, np.maximum(low, values))


def linspace(start: float, stop: float, n: int) -> np.ndarray:
    """Return ``n`` >= 2 points evenly from ``start`` to ``stop``: np.linspace's, cheaper."""
    # numpy's own steps: the step times the index, plus the start; the end exact.
    values = np.arange(n) * ((stop - start) / (n - 1)) + start
    values[-1] = stop
    return values


@dataclass(frozen=True)
class Progress:
    """
    Where the machine is relative to the planned turn.

    ``s`` is the arc length of the nearest path point, ``lateral_error`` the
    signed distance to it (m, positive with the machine left of the path,
    REP-103), ``heading_error`` the machine's heading minus the path's (rad,
    wrapped to (-pi, pi] by ``frames.wrap_angle``), ``kappa`` and ``dkappa_ds`` the plan there.
    """

    s: float
    lateral_error: float
    heading_error: float
    kappa: float
    dkappa_ds: float

    @property
    def distance(self) -> float:
        """Return the distance from the path, m."""
        return abs(self.lateral_error)


#: The path table's stored points are at most this far apart, m.
TABLE_SPACING = SEARCH_RESOLUTION
#: Gauss-Legendre nodes and weights on [0, 1] that integrate a position
#: between two table points (4 points: exact to 1e-15 m over 5 cm).
_GL_NODES = tuple(float(0.5 * (u + 1.0)) for u in np.polynomial.legendre.leggauss(4)[0])
_GL_WEIGHTS = tuple(float(0.5 * w) for w in np.polynomial.legendre.leggauss(4)[1])
#: A point this close before a joint belongs to the next segment (as Turn.at_s).
_JOINT_EPS = 1e-12


@dataclass(frozen=True, eq=False)
class PathTable:
    """
    A turn evaluated once, for the follower's every tick: its points and plain-float queries.

    ``Turn.at_s`` integrates each transition from its start by composite
    Gauss-Legendre, a numpy pass worth a millisecond even for one point; the
    follower asks for a few points at every tick.  The table stores the
    turn's points ``TABLE_SPACING`` apart and at every joint (``s``, ``x``,
    ``y``, from one ``Turn.at_s``), and evaluates a point between two by
    integrating eq. (4) from the stored one before it with 4-point
    Gauss-Legendre over the exact heading of eq. (3): the same pose to
    1e-12 m, in plain floats.  Curvatures need no positions: eq. (3) and its
    derivative, vectorised.
    """

    turn: object
    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    starts: tuple
    segments: tuple

    @classmethod
    def of(cls, turn) -> 'PathTable':
        """Return the table of ``turn`` (a ``turn.Turn``)."""
        joints = np.asarray(turn.segment_starts, dtype=float)
        n = max(2, math.ceil(turn.length / TABLE_SPACING) + 1)
        grid = np.unique(np.concatenate([np.linspace(0.0, turn.length, n), joints]))
        smp = turn.at_s(grid)
        segments = []
        for start, theta0, seg in zip(joints[:-1], turn.at_s(joints[:-1]).heading,
                                      turn.segments):
            mean, half = 0.5 * (seg.k1 + seg.k2), 0.5 * (seg.k2 - seg.k1)
            segments.append((float(start), float(theta0), mean, half, math.pi / seg.length))
        return cls(turn, grid, smp.x, smp.y, tuple(float(v) for v in joints[:-1]),
                   tuple(segments))

    @functools.cached_property
    def length(self) -> float:
        """Return the turn's length, m."""
        return float(self.s[-1])

    def _index(self, s: float) -> int:
        """Return the index of the segment holding arc length ``s`` (a joint: the next one)."""
        i = bisect.bisect_right(self.starts, s + _JOINT_EPS) - 1
        return min(max(i, 0), len(self.segments) - 1)

    def _segment(self, s: float) -> tuple:
        return self.segments[self._index(s)]

    def heading_at(self, s: float) -> float:
        """Return the path's heading at arc length ``s`` (eq. 3 integrated), rad."""
        return _heading(self._segment(s), s)

    def curvature_at(self, s: float) -> tuple:
        """Return (kappa, dkappa/ds) at arc length ``s`` (clipped to the turn), as floats."""
        s = min(max(float(s), 0.0), self.length)
        return _curvature(self._segment(s), s)

    def pose_at(self, s: float) -> tuple:
        """Return (x, y, heading, kappa, dkappa/ds) at arc length ``s`` (clipped), floats."""
        s = min(max(float(s), 0.0), self.length)
        segment = self._segment(s)
        return self._point(s) + (_heading(segment, s),) + _curvature(segment, s)

    def point_at(self, s: float) -> tuple:
        """Return (x, y) at arc length ``s`` (clipped), floats."""
        return self._point(min(max(float(s), 0.0), self.length))

    def _point(self, s: float) -> tuple:
        grid = self._grid
        j = min(max(bisect.bisect_right(grid, s) - 1, 0), len(grid) - 1)
        x, y = self._points[j]
        d = s - grid[j]
        if d > 0.0:
            cx, cy = self._chord(grid[j], d)
            x, y = x + d * cx, y + d * cy
        return x, y

    def _chord(self, s0: float, d: float) -> tuple:
        """
        Return the mean (cos, sin) of the heading over [s0, s0 + d], within one table cell.

        Eq. (4) by 4-point Gauss-Legendre.  The nodes increase: when the first
        and the last are on one segment, so are all four, looked up once.
        """
        nodes = [s0 + u * d for u in _GL_NODES]
        first, last = self._index(nodes[0]), self._index(nodes[-1])
        if first == last:
            segment = self.segments[first]
            headings = [_heading(segment, at) for at in nodes]
        else:
            headings = [_heading(self._segment(at), at) for at in nodes]
        cx = cy = 0.0
        for h, weight in zip(headings, _GL_WEIGHTS):
            cx += weight * math.cos(h)
            cy += weight * math.sin(h)
        return cx, cy

    def curvatures(self, s) -> tuple:
        """Return (kappa, dkappa/ds) arrays at arc lengths ``s`` (clipped), vectorised."""
        s = clip(np.asarray(s, dtype=float), 0.0, self.length)
        # Counted among the starts after the first: the segment's index,
        # clipped to the segments (as _index).
        i = np.searchsorted(self._starts[1:], s + _JOINT_EPS, side='right')
        start, mean, half, w, hw = (column[i] for column in self._columns)
        wu = w * (s - start)
        return mean - half * np.cos(wu), hw * np.sin(wu)

    def peak_curvature(self, s: float) -> float:
        """
        Return a bound on |kappa| from arc length ``s`` to the end, 1/m.

        Each segment's curvature runs between its ends' (eq. 3's cosine):
        the largest of theirs from the segment holding ``s`` on, made a
        little larger for the rounding of the curvature evaluated.
        """
        return self._peaks[self._index(s)]

    @functools.cached_property
    def _peaks(self) -> list:
        peaks = [(abs(mean) + abs(half)) * (1.0 + 1e-9) for _, _, mean, half, _ in self.segments]
        for i in range(len(peaks) - 2, -1, -1):
            peaks[i] = max(peaks[i], peaks[i + 1])
        return peaks

    @functools.cached_property
    def _grid(self) -> list:
        return [float(v) for v in self.s]

    @functools.cached_property
    def _points(self) -> list:
        return list(zip(self.x.tolist(), self.y.tolist()))

    @functools.cached_property
    def _starts(self) -> np.ndarray:
        return np.array(self.starts)

    @functools.cached_property
    def _columns(self) -> tuple:
        """Return the segments' start, mean, half, w and half w: one array each."""
        return tuple(np.array(c) for c in zip(*[(start, mean, half, w, half * w)
                                                for start, _, mean, half, w in self.segments]))


def _heading(segment: tuple, s: float) -> float:
    """Return the heading at ``s`` on ``segment`` (a ``PathTable`` row): eq. (3), rad."""
    start, theta0, mean, half, w = segment
    u = s - start
    return theta0 + mean * u - half / w * math.sin(w * u)


def _curvature(segment: tuple, s: float) -> tuple:
    """Return (kappa, dkappa/ds) at ``s`` on ``segment``, plain floats."""
    start, _, mean, half, w = segment
    u = s - start
    return mean - half * math.cos(w * u), half * w * math.sin(w * u)


def project(turn, x: float, y: float, heading: float, s_prev: float,
            max_advance: float) -> Progress:
    """
    Project the machine's pose (turn frame) onto ``turn`` near ``s_prev``.

    ``turn`` is a ``turn.Turn`` (its window sampled) or, at every tick, its
    ``PathTable`` (the table's points; the same answer, faster).  Only
    [s_prev, s_prev + max_advance] is searched: progress never goes back
    and never skips more than ``max_advance`` metres ahead, so that a loop
    passing close to an earlier part of the turn cannot capture it.  The
    nearest point is found among the table's points in the window (and its
    two ends) and refined by Newton steps within the cell around it.
    """
    for name, value in (('x', x), ('y', y), ('heading', heading), ('s_prev', s_prev)):
        require_finite(f'machine {name}', value)
    require_non_negative('max_advance', max_advance)
    if not isinstance(turn, PathTable):
        return _project_turn(turn, x, y, heading, s_prev, max_advance)
    table = turn
    lo = min(max(s_prev, 0.0), table.length)
    hi = min(lo + max_advance, table.length)
    j0 = bisect.bisect_right(table._grid, lo)
    j1 = bisect.bisect_left(table._grid, hi, lo=j0)
    ends = [table.point_at(lo), table.point_at(hi)]
    grid = [lo] + table._grid[j0:j1] + [hi]
    gx = np.concatenate(([ends[0][0]], table.x[j0:j1], [ends[1][0]]))
    gy = np.concatenate(([ends[0][1]], table.y[j0:j1], [ends[1][1]]))
    i = int(np.argmin((gx - x) ** 2 + (gy - y) ** 2))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    s, (px, py, ph, kappa, dkappa) = _abeam(table.pose_at, x, y, grid[i], a, b)
    lateral = -(x - px) * math.sin(ph) + (y - py) * math.cos(ph)
    heading_error = wrap_angle(float(heading) - ph)
    return Progress(s, lateral, heading_error, kappa, dkappa)


def _abeam(pose_at, x, y, s, a, b) -> tuple:
    """
    Return (s, its pose): where in [a, b] the machine at (x, y) is abeam of the path.

    Newton on the along-track offset from ``s``: the nearest point is where
    d/ds |p(s) - m|^2 = 0, whose slope is 1 - kappa e; ``pose_at(s)`` gives
    the path's x, y, heading and curvature there (and whatever follows them,
    returned as it is: the caller's pose at the answer).
    """
    pose = pose_at(s)
    for _ in range(NEWTON_STEPS):
        px, py, h, k = pose[:4]
        dx, dy = x - px, y - py
        along = dx * math.cos(h) + dy * math.sin(h)
        lateral = -dx * math.sin(h) + dy * math.cos(h)
        slope = 1.0 - k * lateral
        step = along / slope if slope > 0.1 else along
        s_new = min(max(s + step, a), b)
        if abs(s_new - s) < 1e-10:
            break
        s = s_new
        pose = pose_at(s)
    return s, pose


def _project_turn(turn, x, y, heading, s_prev, max_advance) -> Progress:
    """``project`` on a ``turn.Turn`` itself: its window sampled, Newton by ``Turn.at_s``."""
    lo = min(max(s_prev, 0.0), turn.length)
    hi = min(lo + max_advance, turn.length)
    n = max(3, math.ceil((hi - lo) / SEARCH_RESOLUTION) + 1)
    grid = np.linspace(lo, hi, n)
    smp = turn.at_s(grid)
    i = int(np.argmin((smp.x - x) ** 2 + (smp.y - y) ** 2))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]

    def pose_at(u):
        p = turn.at_s(np.array([u]))
        return (float(p.x[0]), float(p.y[0]), float(p.heading[0]), float(p.kappa[0]),
                float(p.dkappa_ds[0]))
    s, (px, py, ph, kappa, dkappa) = _abeam(pose_at, x, y, float(grid[i]), a, b)
    lateral = -(x - px) * math.sin(ph) + (y - py) * math.cos(ph)
    heading_error = wrap_angle(float(heading) - ph)
    return Progress(s, lateral, heading_error, kappa, dkappa)


@dataclass(frozen=True)
class FeedbackGains:
    """
    The feedback on curvature: how fast offsets decay and how hard it may steer.

    ``lookahead`` (m) is the distance over which a lateral offset decays,
    ``damping`` the damping ratio, ``max_correction`` (1/m) the largest
    curvature the feedback may add to the plan's.  A machine that understeers
    (tyre slip) would keep a steady offset of about slip * kappa * lookahead^2:
    ``update_grip`` measures the slip instead, and the wheels steer by it.
    """

    lookahead: float = 3.0
    damping: float = 0.9
    max_correction: float = 0.1

    def __post_init__(self):
        require_positive('feedback lookahead', self.lookahead)
        require_positive('feedback damping', self.damping)
        require_non_negative('feedback max_correction', self.max_correction)


def feedforward(turn, s: float, preview: float) -> tuple:
    """
    Return the plan's (kappa, dkappa/ds) ``preview`` metres ahead of progress ``s``.

    A setpoint acts a little after the pose it was computed from (the
    odometry's age, and the hold until the next control tick): previewing by
    the distance driven meanwhile cancels that delay.
    """
    require_non_negative('preview distance', preview)
    return turn.curvature_at(min(s + preview, turn.length))


def commanded_curvature(progress: Progress, gains: FeedbackGains, kappa_max: float,
                        kappa_ff: float | None = None) -> float:
    """
    Return the feedforward curvature plus a bounded feedback, 1/m.

    ``kappa_ff`` is the plan's curvature to follow (default: at the machine's
    progress; see ``feedforward``).  The feedback
    -(e / L^2 + 2 zeta sin(e_theta) / L) is clipped to ``max_correction``, and
    the sum to ``kappa_max`` so that the machine's curvature limit holds.
    """
    require_positive('kappa_max', kappa_max)
    kappa_ff = progress.kappa if kappa_ff is None else kappa_ff
    L = gains.lookahead
    correction = -(progress.lateral_error / L ** 2
                   + 2.0 * gains.damping * math.sin(progress.heading_error) / L)
    correction = max(-gains.max_correction, min(gains.max_correction, correction))
    return max(-kappa_max, min(kappa_max, kappa_ff + correction))


def lag_compensated(angles, rates, time_constant: float, max_angle: float | None = None):
    """
    Return the wheel commands under which a lagging actuator follows ``angles``, rad.

    An actuator with tau d delta/dt + delta = u, given u = delta_plan + tau
    d delta_plan/dt, follows delta_plan exactly once its initial error has
    decayed.  ``angles`` (rad) and ``rates`` (rad/s) are the plan's, of any
    shape alike; ``time_constant`` is tau (s, 0: the plan unchanged);
    ``max_angle`` (rad) clips the commands to the wheels' range.
    """
    tau = require_non_negative('steering time constant', time_constant)
    commands = np.asarray(angles, dtype=float) + tau * np.asarray(rates, dtype=float)
    if max_angle is not None:
        limit = require_positive('max wheel angle', max_angle)
        commands = np.clip(commands, -limit, limit)
    return commands


#: The grip estimate stays within these, whatever the measurements say.
MIN_GRIP, MAX_GRIP = 0.5, 1.2
#: Curvature the estimate must have seen, as if driven over its whole
#: forgetting distance, before it trusts itself, 1/m.
GRIP_EVIDENCE_CURVATURE = 0.01


@dataclass(frozen=True)
class GripEstimate:
    """
    How much of the wheels' curvature the machine drives: 1 on firm ground.

    A tyre that slips sideways (understeer) drives less: the simulator's slip s
    gives 1 - s.  ``value`` is the least-squares ratio of measured to wheel
    curvature over about the last ``distance`` metres (exponential forgetting),
    1 until curvature enough to tell has been driven, and clipped to
    [MIN_GRIP, MAX_GRIP].  ``product`` and ``square`` are the forgetting sums of
    kappa_measured * kappa_wheels and kappa_wheels^2 over distance.
    """

    distance: float = 5.0
    product: float = 0.0
    square: float = 0.0
    value: float = 1.0

    def __post_init__(self):
        require_positive('grip estimate distance', self.distance)


def update_grip(estimate: GripEstimate, kappa_measured: float, kappa_wheels: float,
                ds: float) -> GripEstimate:
    """
    Return ``estimate`` after ``ds`` metres driven at these two curvatures, 1/m.

    ``kappa_wheels`` is what the wheels were steered to (their curvature by
    eqs. 15-18), ``kappa_measured`` what the machine drove meanwhile.
    """
    require_finite('measured curvature', kappa_measured)
    require_finite('wheel curvature', kappa_wheels)
    require_non_negative('distance driven', ds)
    keep = math.exp(-ds / estimate.distance)
    product = estimate.product * keep + kappa_measured * kappa_wheels * ds
    square = estimate.square * keep + kappa_wheels * kappa_wheels * ds
    value = estimate.value
    if square > GRIP_EVIDENCE_CURVATURE ** 2 * estimate.distance:
        value = min(MAX_GRIP, max(MIN_GRIP, product / square))
    return GripEstimate(estimate.distance, product, square, value)


# -- identifying the machine online: steering lag and grip -------------------------

#: The lags the identification tells apart, s (0.01 s apart; refined between).
LAG_CANDIDATES = np.linspace(0.0, 0.5, 51)
#: Squared spread (1/m)^2 s between the curvatures that the shortest and the
#: longest candidate lag predict, integrated over time, before the lag is
#: trusted: a quarter of a second on a transition; never on a straight or arc.
LAG_EVIDENCE = 1e-3
#: Squared curvature (1/m)^2 s the wheels must have held before the grip is
#: trusted: 0.01 1/m for two seconds.
GRIP_EVIDENCE_SECONDS = 2e-4
#: A fix weighs at most this long, s (a gap in the fixes is no evidence).
MAX_FIX_WEIGHT = 0.2


def wheel_curvature_of_angles(vehicle, angles) -> np.ndarray:
    """
    Return the curvature of OT that steered-wheel ``angles`` give together, 1/m.

    ``angles`` has the steered wheels last (``vehicle.steered_wheels`` order);
    the result is the mean of every wheel's curvature (the inverse of eqs.
    15-18, as ``kinematic_model.curvature_from_wheels``), vectorised.
    """
    sign, a, b = steered_terms(vehicle)
    # Any column after the steered wheels' (the bicycle angle) is not a wheel.
    t = np.tan(sign * np.asarray(angles, dtype=float)[..., :len(sign)])
    each = t / (a + b * t)
    # Summed wheel by wheel from 0, as one wheel at a time would.
    total = 0.0 + each[..., 0]
    for i in range(1, len(sign)):
        total = total + each[..., i]
    return total / len(sign)


@dataclass(frozen=True)
class Identification:
    """
    What the follower has learnt of the machine: its steering lag and its grip.

    A bank of first-order lags, one per ``LAG_CANDIDATES`` entry, filters the
    wheel commands the follower streamed; the measured curvature (odometry's
    yaw rate over its speed) is then fitted, candidate by candidate, as
    ``grip`` times the curvature of the filtered angles (least squares,
    forgetting over ``memory`` metres).  The candidate of least residual,
    refined by a parabola through its neighbours, is ``lag`` (s); until the
    wheels have moved enough to tell (``LAG_EVIDENCE``) it stays the prior.

    ``history`` holds (t_ns, filtered angles at t_ns, command held from t_ns)
    over the last ``HISTORY`` ticks, so that a fix measured a latency ago
    meets the wheels of its own instant.
    """

    prior_lag: float = 0.0
    memory: float = 30.0
    lag: float = -1.0
    grip: float = 1.0
    sxy: np.ndarray | None = None
    sxx: np.ndarray | None = None
    spread: float = 0.0
    square: float = 0.0
    history: tuple = ()
    stamp_ns: int = -1
    s: float = 0.0
    max_rate: float | None = None

    HISTORY = 64

    def __post_init__(self):
        require_non_negative('prior steering lag', self.prior_lag)
        require_positive('identification memory', self.memory)
        if self.max_rate is not None:
            require_positive('actuator max rate', self.max_rate)
        if self.lag < 0.0:
            object.__setattr__(self, 'lag', self.prior_lag)

    def filtered_at(self, t_ns: int, rows: slice = slice(None)) -> np.ndarray | None:
        """Return each candidate's (or ``rows``') wheel angles at ``t_ns``, (lags, wheels)."""
        if not self.history:
            return None
        # A tick asks for the wheels at its own instant several times (the fix
        # of a sensor without latency is stamped then): computed once.
        if t_ns not in self._filtered:
            self._filtered[t_ns] = self._filter(t_ns)
        return self._filtered[t_ns][rows]

    def _filter(self, t_ns: int) -> np.ndarray:
        for t0, y0, u0 in reversed(self.history):
            if t0 <= t_ns:
                return _lagged(y0, u0, (t_ns - t0) * 1e-9, LAG_CANDIDATES, self.max_rate)
        return self.history[0][1]

    @functools.cached_property
    def _filtered(self) -> dict:
        """Return the bank's wheel angles memoised by instant, t_ns (this history's)."""
        return {}

    @functools.cached_property
    def _stamps(self) -> np.ndarray:
        return np.array([t for t, _, _ in self.history], dtype=np.int64)

    @functools.cached_property
    def _between(self) -> tuple:
        """(j, f): the identified lag is candidate j's, f of the way to j + 1's."""
        i = float(np.interp(self.lag, LAG_CANDIDATES, np.arange(len(LAG_CANDIDATES))))
        j = min(int(i), len(LAG_CANDIDATES) - 2)
        return j, i - j

    def commanded(self, t_ns: int, commands) -> 'Identification':
        """Return the estimate once ``commands`` (rad) are held from ``t_ns`` on."""
        u = np.asarray(commands, dtype=float)
        y = self.filtered_at(t_ns)
        if y is None:
            # The wheels start where the first command puts them (a straight pass).
            y = np.broadcast_to(u, (len(LAG_CANDIDATES), u.size)).copy()
        history = (self.history + ((t_ns, y, u),))[-self.HISTORY:]
        return replace(self, history=history)

    def observed(self, vehicle, stamp_ns: int, kappa_measured: float, s: float):
        """Return the estimate after a fix measured at ``stamp_ns`` at progress ``s``."""
        require_finite('measured curvature', kappa_measured)
        y = self.filtered_at(stamp_ns)
        if y is None or stamp_ns <= self.stamp_ns:
            return self
        # Each fix weighs the time since the last one: evidence per second
        # whatever the sensor's rate.
        weight = min(MAX_FIX_WEIGHT, (stamp_ns - self.stamp_ns) * 1e-9) \
            if self.stamp_ns >= 0 else 0.0
        k = wheel_curvature_of_angles(vehicle, y)
        keep = math.exp(-max(0.0, s - self.s) / self.memory)
        sxy = (0.0 if self.sxy is None else self.sxy) * keep + weight * kappa_measured * k
        sxx = (0.0 if self.sxx is None else self.sxx) * keep + weight * k * k
        spread = self.spread * keep + weight * float(k[-1] - k[0]) ** 2
        square = self.square * keep + weight * float(np.min(k * k))
        lag, grip = self.lag, self.grip
        if square > GRIP_EVIDENCE_SECONDS:
            index = np.arange(len(LAG_CANDIDATES))
            if spread > LAG_EVIDENCE:
                lag, i = _refined_minimum(-sxy * sxy / np.maximum(sxx, 1e-300))
            else:
                i = float(np.interp(lag, LAG_CANDIDATES, index))
            grip = float(np.interp(i, index, sxy / np.maximum(sxx, 1e-300)))
            grip = min(MAX_GRIP, max(MIN_GRIP, grip))
        updated = replace(self, lag=lag, grip=grip, sxy=sxy, sxx=sxx, spread=spread,
                          square=square, stamp_ns=stamp_ns, s=max(s, self.s))
        # The same commands held: the same wheels at every instant.
        updated._filtered.update(self._filtered)
        return updated

    def curvature_between(self, vehicle, t0_ns: int, t1_ns: int) -> float:
        """Return the mean curvature the machine drives from t0 to t1 by this estimate, 1/m."""
        return float(self.mean_curvatures(vehicle, [t0_ns, t1_ns])[0])

    def mean_curvatures(self, vehicle, times_ns) -> np.ndarray:
        """
        Return the mean curvature the machine drives between each two of ``times_ns``, 1/m.

        ``times_ns`` increase, with every command change between them among
        them (each interval holds one command).  The grip times the curvature
        of the wheels' mean angle over the interval (``period_mean``: exact
        for the rate limit's ramp, which a mean of the ends is not), the two
        candidate lags about the identified one interpolated; 0 before any
        command.
        """
        times = np.asarray(times_ns, dtype=np.int64)
        if not self.history:
            return np.zeros(len(times) - 1)
        j, f = self._between
        stamps = self._stamps
        start, end = times[:-1], times[1:]
        k = np.searchsorted(stamps, start, side='right') - 1
        before = k < 0
        k = np.maximum(k, 0)
        y0 = np.stack([self.history[i][1][j:j + 2] for i in k])     # (n, 2, wheels)
        u0 = np.stack([self.history[i][2] for i in k])[:, None, :]  # (n, 1, wheels)
        dt = (start - stamps[k]) * 1e-9
        if before.any():
            # Before the first command the wheels are where it found them.
            u0 = np.where(before[:, None, None], y0, u0)
            dt = np.where(before, 0.0, dt)
        tau = LAG_CANDIDATES[j:j + 2][None, :, None]
        y = actuator_response(y0, u0, dt[:, None, None], tau, self.max_rate)
        span = np.maximum((end - start) * 1e-9, 1e-12)[:, None, None]
        mean = period_mean(y, u0, span, tau, self.max_rate)
        kw = wheel_curvature_of_angles(vehicle, mean)
        return self.grip * ((1.0 - f) * kw[:, 0] + f * kw[:, 1])

    def curvatures_at(self, vehicle, times_ns) -> np.ndarray:
        """
        Return the curvature the machine drives at each of ``times_ns`` by this estimate, 1/m.

        The grip times the curvature of the wheels lagging by the identified
        lag (the two candidates about it, interpolated); 0 before any command.
        """
        times = np.asarray(times_ns, dtype=np.int64)
        if not self.history:
            return np.zeros(times.shape)
        j, f = self._between
        stamps = self._stamps
        k = np.searchsorted(stamps, times, side='right') - 1
        before = k < 0
        k = np.maximum(k, 0)
        y0 = np.stack([self.history[i][1][j:j + 2] for i in k])     # (n, 2, wheels)
        u0 = np.stack([self.history[i][2] for i in k])[:, None, :]  # (n, 1, wheels)
        dt = np.where(before, 0.0, (times - stamps[k]) * 1e-9)
        tau = LAG_CANDIDATES[j:j + 2]
        # Before the first command the wheels are where it found them (dt 0).
        y = actuator_response(y0, u0, dt[:, None, None], tau[None, :, None], self.max_rate)
        kw = wheel_curvature_of_angles(vehicle, y)
        return self.grip * ((1.0 - f) * kw[:, 0] + f * kw[:, 1])

    def wheel_angles_now(self, t_ns: int) -> np.ndarray | None:
        """Return the wheel angles this estimate expects at ``t_ns``, rad (steered wheels)."""
        j, f = self._between
        y = self.filtered_at(t_ns, slice(j, j + 2))
        if y is None:
            return None
        return (1.0 - f) * y[0] + f * y[1]


def _lagged(y0, u0, t, lags=LAG_CANDIDATES, max_rate=None):
    """Every candidate's actuator (``lags``), ``t`` s after y0 with u0 held."""
    return actuator_response(y0, u0, t, lags[:, None], max_rate)


def actuator_response(y0, u0, t, tau, max_rate=None):
    """
    Return the wheel angles ``t`` s after ``y0`` with the command ``u0`` held, rad.

    The actuator of ``kinematic_model.Actuator``, vectorised (every argument
    broadcast): d delta/dt = (u - delta) / tau clipped to ``max_rate`` (rad/s,
    None: none), so at the rate limit while the error exceeds max_rate tau,
    then exponentially; tau 0 with a rate limit steps at the rate limit.  A
    rate-limited actuator without a lag takes a held step over a share of
    the period: modelled as a lag it is a few milliseconds, and the wheels'
    mean over the period falls short of the command in proportion to the
    step (``rate_matched``).
    """
    y0, u0, t, tau = (np.asarray(a, dtype=float) for a in (y0, u0, t, tau))
    error = u0 - y0
    lagging = tau > 0.0
    with np.errstate(divide='ignore', invalid='ignore'):
        if max_rate is None:
            keep = np.where(lagging, np.exp(-t / np.where(lagging, tau, 1.0)), 0.0)
            return u0 - error * keep
        size, sign, reach = np.abs(error), np.sign(error), max_rate * tau
        t_linear = np.maximum(0.0, (size - reach) / max_rate)
        left = np.minimum(size, reach)
        # An exponential within [0, 1], so masking by the lag multiplies
        # (np.where's values, at a numpy call less).
        keep = np.exp(-np.maximum(t - t_linear, 0.0) / np.where(lagging, tau, 1.0)) * lagging
        ramp = y0 + sign * max_rate * t
        settle = u0 - sign * left * keep
        return np.where(t < t_linear, ramp, settle)


def period_mean(y0, u0, period: float, tau, max_rate=None):
    """
    Return the wheels' mean angle over ``period`` s from ``y0`` with ``u0`` held, rad.

    The actuator of ``actuator_response`` (vectorised), integrated exactly:
    the ramp at the rate limit, then the exponential settling.
    """
    y0, u0, tau = (np.asarray(a, dtype=float) for a in (y0, u0, tau))
    error = u0 - y0
    sign, size = np.sign(error), np.abs(error)
    if max_rate is None:
        t_linear, left, ramp = np.zeros(size.shape), size, 0.0
    else:
        t_linear = np.minimum(period, np.maximum(0.0, (size - max_rate * tau) / max_rate))
        left, ramp = np.minimum(size, max_rate * tau), max_rate * t_linear ** 2 / 2.0
    rest = period - t_linear
    lagging = tau > 0.0
    with np.errstate(divide='ignore', invalid='ignore'):
        # Within [0, tau]: masking by the lag multiplies (np.where's values).
        settled = tau * (1.0 - np.exp(-rest / np.where(lagging, tau, 1.0))) * lagging
    area = y0 * t_linear + sign * ramp + u0 * rest - sign * left * settled
    return area / period


def rate_matched(y0, wanted, previous, period: float, tau, max_rate: float) -> np.ndarray:
    """
    Return the commands under which rate-limited wheels average what unlimited ones would.

    ``wanted`` (rad) are the lag-inverted commands for an actuator without a
    rate limit, ``y0`` the wheels now, ``previous`` the commands streamed
    last: each command is moved (within ``max_rate`` * ``period`` of
    ``previous``) until the wheels' mean over the period with the rate limit
    (``period_mean``) is the mean they would have without.  Where the rate
    limit is not met in the period this is ``wanted`` itself; otherwise the
    step is made larger so that the ramp's shortfall is made up.  Bisection:
    the mean grows with the command.
    """
    wanted = np.asarray(wanted, dtype=float)
    y0 = np.asarray(y0, dtype=float)
    if np.all(np.abs(wanted - y0) <= max_rate * tau):
        return wanted   # no ramp: the rate limit is not met in the period
    target = period_mean(y0, wanted, period, tau)
    step = max_rate * period
    if tau == 0.0:
        # The ramp's mean, y0 + d - |d| d / (2 r T) for a step d within r T,
        # inverted; a mean beyond the ramp's reach takes the whole step.
        D = target - y0
        d = np.sign(D) * step * (1.0 - np.sqrt(np.maximum(0.0, 1.0 - 2.0 * np.abs(D) / step)))
        return np.where(np.abs(D) <= 0.5 * step, d + y0, y0 + np.sign(D) * step)
    lo, hi = np.asarray(previous, dtype=float) - step, np.asarray(previous, dtype=float) + step
    lo, hi = np.minimum(lo, wanted), np.maximum(hi, wanted)
    for _ in range(24):
        mid = 0.5 * (lo + hi)
        low = period_mean(y0, mid, period, tau, max_rate) < target
        lo, hi = np.where(low, mid, lo), np.where(low, hi, mid)
    return 0.5 * (lo + hi)


def _refined_minimum(residual) -> tuple:
    """Return (lag, fractional index) at the least residual, by a parabola through three."""
    best = int(np.argmin(residual))
    i = float(best)
    # At an end the residual is not a parabola about its minimum (it rises
    # from the end one-sided): a parabola through the three last put a lag
    # of 4 ms on a machine with none.  The actuator's rate limit, which
    # does lag a rate-limited machine by a few ms, is modelled instead
    # (``actuator_response``).
    if 0 < best < len(residual) - 1:
        a, b, c = residual[best - 1], residual[best], residual[best + 1]
        den = a - 2.0 * b + c
        if den > 0.0:
            i = min(max(best + 0.5 * (a - c) / den, best - 1.0), best + 1.0)
    return float(np.interp(i, np.arange(len(LAG_CANDIDATES)), LAG_CANDIDATES)), i


def rate_limited(commands, previous, period: float, max_rate: float, future=None) -> np.ndarray:
    """
    Return ``commands`` (rad) moved from ``previous`` by at most ``max_rate`` * ``period``.

    ``future`` (shape (n, wheels): the commands wanted one, two, ... periods
    on) makes the limit anticipate: the command now stays where every future
    one is still within reach, |u_k - u_now| <= max_rate k period, so that a
    transition steeper than the rate limit is spread over both its sides
    rather than lagged behind; where not every one can be reached, midway.
    """
    require_positive('max steering rate', max_rate)
    u = np.asarray(commands, dtype=float)
    prev = np.asarray(previous, dtype=float)
    if future is not None and len(future):
        future = np.asarray(future, dtype=float)
        reach = max_rate * period * np.arange(1, len(future) + 1)[:, None]
        lo, hi = np.max(future - reach, axis=0), np.min(future + reach, axis=0)
        u = np.where(lo <= hi, clip(u, lo, hi), 0.5 * (lo + hi))
    step = max_rate * period
    return clip(u, prev - step, prev + step)


@dataclass(frozen=True)
class PredictedMiss:
    """
    The closing error the follower expects at the next pass: lateral (m), heading (rad).

    ``within`` says whether that is within the follower's tolerance.
    """

    lateral: float
    heading: float
    within: bool


def predict_miss(turn, progress: Progress, gains: FeedbackGains, kappa_limit: float,
                 tolerance: tuple) -> PredictedMiss:
    """
    Return the closing error expected from ``progress`` on, the feedback acting.

    Linearised about the path, in arc length: the lateral error obeys
    e'' + (2 zeta / L) e' + e / L^2 = -d(s), where d is the curvature the
    plan asks beyond ``kappa_limit`` (what the machine can drive: its limit
    times its grip).  The present errors decay as that equation says over
    the distance left, and d enters through its impulse response.  The
    feedback's own clip and the steering rate are not modelled: an estimate.
    """
    L, zeta = gains.lookahead, gains.damping
    remaining = max(turn.length - progress.s, 0.0)
    wn = 1.0 / L
    wd = wn * math.sqrt(max(1.0 - zeta * zeta, 1e-6))

    def response(x):
        # Impulse response h (e'' + 2 zeta wn e' + wn^2 e = delta) and its slope.
        x = np.asarray(x, dtype=float)
        env = np.exp(-zeta * wn * x)
        h = env * np.sin(wd * x) / wd
        dh = env * (np.cos(wd * x) - zeta * wn / wd * np.sin(wd * x))
        return h, dh

    e0, de0 = progress.lateral_error, math.tan(progress.heading_error)
    h, dh = response(remaining)
    # Free response: e(x) = e0 (dh + 2 zeta wn h) + de0 h.
    lateral = float(e0 * (dh + 2 * zeta * wn * h) + de0 * h)
    slope = float(e0 * (-wn * wn * h) + de0 * dh)   # e' of the free response
    # Where the plan never asks more than the machine can drive, the
    # deficit is nothing (and costs the most of the estimate to find so).
    if remaining > 0.0 and not (isinstance(turn, PathTable)
                                and turn.peak_curvature(progress.s) < kappa_limit):
        n = max(2, math.ceil(remaining / 0.1) + 1)
        s = linspace(progress.s, turn.length, n)
        k = turn.curvatures(s)[0] if isinstance(turn, PathTable) else turn.at_s(s).kappa
        deficit = np.abs(k) - kappa_limit
        d = np.where(deficit > 0.0, np.sign(k) * deficit, 0.0)
        if np.any(d):
            hs, dhs = response(turn.length - s)
            ds = s[1] - s[0]
            lateral -= float(np.trapezoid(hs * d, dx=ds))
            slope -= float(np.trapezoid(dhs * d, dx=ds))
    heading = math.atan(slope)
    lat_tol, head_tol = tolerance
    return PredictedMiss(lateral, heading, abs(lateral) <= lat_tol and abs(heading) <= head_tol)


#: Weight of the integrated angle error (the heading it costs) in the
#: predictive step, against the angle error itself: errors over this long, s.
HEADING_HORIZON = 0.25
#: The predictive step's moves: the rate is held over blocks of these many
#: periods (the first ones single: only the first move is streamed); the
#: last block holds on to the horizon's end, however many periods that is
#: (51 cover ANTICIPATION at up to 51 Hz; at 100 Hz the last holds 58).
MOVE_BLOCKS = (1, 1, 1, 1, 2, 2, 3, 3, 4, 4, 6, 6, 8, 9)


@functools.lru_cache(maxsize=64)
def _predictive_matrix(lag: float, period: float, n: int) -> tuple:
    """
    Return (A, A'A): the blocked rate moves to [angle errors; their integrals].

    y_{k+1} = a y_k + (1 - a) u_k with a = exp(-period / lag); the mean angle
    over period k is alpha y_k + (1 - alpha) u_k, alpha = lag (1 - a) / period.
    """
    a = math.exp(-period / lag) if lag > 0.0 else 0.0
    alpha = lag * (1.0 - a) / period if lag > 0.0 else 0.0
    k = np.arange(n)
    diff = k[:, None] - k[None, :]
    G = np.where(diff >= 1, (1.0 - a) * a ** np.maximum(diff - 1, 0), 0.0)
    mean = alpha * G + (1.0 - alpha) * np.eye(n)
    cumulative = np.tril(np.ones((n, n)))
    # Rate moves held over MOVE_BLOCKS: u = u_last + cumsum(block rates).
    edges = np.cumsum((0,) + MOVE_BLOCKS)
    edges[-1] = max(edges[-1], n)
    blocks = np.zeros((n, len(MOVE_BLOCKS)))
    for j, (lo, hi) in enumerate(zip(edges[:-1], edges[1:])):
        blocks[lo:min(hi, n), j] = 1.0
    angle = mean @ cumulative @ blocks
    A = np.vstack([angle, cumulative @ angle * (period / HEADING_HORIZON)])
    # The normal equations, a little regularised: the moves far ahead are
    # hardly seen within the horizon.
    return A, A.T @ A + 1e-9 * np.eye(A.shape[1])


def _box_least_squares(H, g, bound: float, faces=None, iterations: int = 100) -> tuple:
    """
    Minimise x'Hx/2 - g'x over |x_i| <= bound: a primal active-set method.

    From a feasible point, each step solves for the free variables with the
    fixed ones at their faces and moves towards that solution as far as the
    box allows, fixing the variable that stops it; at a solution, the fixed
    variable whose gradient points most into the box is released, until the
    Karush-Kuhn-Tucker conditions hold.  ``faces`` (-1, 0, +1 per variable:
    at the lower face, free, at the upper) is the start, the last tick's
    answer: the next one is usually a step or two away.  Returns (x, faces).
    """
    n = len(g)
    signs = np.zeros(n) if faces is None else np.asarray(faces, dtype=float)
    fixed = signs != 0.0
    x = signs * bound
    for _ in range(iterations):
        free = ~fixed
        target = x.copy()
        if free.any():
            rows = H[free]
            target[free] = np.linalg.solve(rows[:, free], g[free] - rows[:, fixed] @ x[fixed])
        move = target - x
        with np.errstate(divide='ignore', invalid='ignore'):
            room = (np.copysign(bound, move) - x) / move
        room[fixed | (move == 0.0)] = np.inf
        i = int(np.argmin(room))
        if room[i] < 1.0:
            x = np.clip(x + room[i] * move, -bound, bound)
            x[i] = math.copysign(bound, move[i])
            fixed[i] = True
            continue
        x = target
        grad = H @ x - g
        # At the upper face the gradient must point out (negative), at the lower in.
        pull = np.where(x > 0.0, grad, -grad)
        pull[free] = 0.0
        j = int(np.argmax(pull))
        if pull[j] <= 1e-15:
            break
        fixed[j] = False
    x = np.clip(x, -bound, bound)
    return x, tuple(int(f) for f in np.where(fixed, np.sign(x), 0.0))


def predictive_curvature(kappa_now: float, kappa_last: float, wanted, lag: float,
                         period: float, max_dkappa: float, faces=None) -> tuple:
    """
    Return (the wheels' curvature to command now, 1/m; the step's active faces).

    ``kappa_now`` is the curvature the wheels have now (as the identified lag
    has them), ``kappa_last`` the one commanded last, ``wanted`` that the plan
    wants of the wheels over the next n periods (at their middles).  The
    commands over those periods change by at most ``max_dkappa`` a period
    (the steering-rate limit) and are chosen so that the wheels, lagging by
    ``lag`` (first order, held commands), follow the wanted curvature in
    least squares of its error and of the error's integral over
    HEADING_HORIZON (what it costs in heading): a transition that the lag
    inversion would need more rate for is steered early and late instead.
    Box-bounded linear least squares (``_box_least_squares``) over the rate
    held in MOVE_BLOCKS; only the first period's command is returned, with
    the moves at the rate limit (``faces``: pass them back at the next tick).
    """
    wanted = np.asarray(wanted, dtype=float)
    n = len(wanted)
    lag = round(lag, 3)
    A, H = _predictive_matrix(lag, period, n)
    a = math.exp(-period / lag) if lag > 0.0 else 0.0
    alpha = lag * (1.0 - a) / period if lag > 0.0 else 0.0
    decay = a ** np.arange(n)
    # The wheels with the last command held: the free response.
    free = alpha * (decay * kappa_now + (1.0 - decay) * kappa_last) + (1.0 - alpha) * kappa_last
    error = wanted - free
    b = np.concatenate([error, np.cumsum(error) * (period / HEADING_HORIZON)])
    moves, faces = _box_least_squares(H, A.T @ b, max_dkappa, faces)
    return kappa_last + float(moves[0]), faces
