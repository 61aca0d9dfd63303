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

from dataclasses import dataclass
import math

import numpy as np
from scipy.optimize import minimize_scalar

from headland_turns.core.frames import wrap_angle
from headland_turns.core.validation import require_finite, require_non_negative, require_positive

#: Spacing of the coarse search along the window, m.
SEARCH_RESOLUTION = 0.05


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


def project(turn, x: float, y: float, heading: float, s_prev: float,
            max_advance: float) -> Progress:
    """
    Project the machine's pose (turn frame) onto ``turn`` near ``s_prev``.

    Only [s_prev, s_prev + max_advance] is searched: progress never goes back
    and never skips more than ``max_advance`` metres ahead, so that a loop
    passing close to an earlier part of the turn cannot capture it.  The
    nearest point is found on a grid and refined by a bounded scalar search.
    """
    for name, value in (('x', x), ('y', y), ('heading', heading), ('s_prev', s_prev)):
        require_finite(f'machine {name}', value)
    require_non_negative('max_advance', max_advance)
    lo = min(max(s_prev, 0.0), turn.length)
    hi = min(lo + max_advance, turn.length)
    n = max(3, math.ceil((hi - lo) / SEARCH_RESOLUTION) + 1)
    grid = np.linspace(lo, hi, n)
    smp = turn.at_s(grid)
    i = int(np.argmin((smp.x - x) ** 2 + (smp.y - y) ** 2))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
    s = float(grid[i])
    if b > a:
        res = minimize_scalar(lambda u: _distance2(turn, u, x, y), bounds=(a, b),
                              method='bounded', options={'xatol': 1e-10})
        if res.fun <= _distance2(turn, s, x, y):
            s = float(res.x)
    p = turn.at_s(np.array([s]))
    px, py, ph = float(p.x[0]), float(p.y[0]), float(p.heading[0])
    lateral = -(x - px) * math.sin(ph) + (y - py) * math.cos(ph)
    heading_error = wrap_angle(float(heading) - ph)
    return Progress(s, lateral, heading_error, float(p.kappa[0]), float(p.dkappa_ds[0]))


def _distance2(turn, s, x, y):
    p = turn.at_s(np.array([s]))
    return float((p.x[0] - x) ** 2 + (p.y[0] - y) ** 2)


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
    p = turn.at_s(np.array([min(s + preview, turn.length)]))
    return float(p.kappa[0]), float(p.dkappa_ds[0])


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
