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
A kinematic tractor for the simulator: wheel angles and speed in, the pose out.

The machine of Figure 5 rolls without slip about an instantaneous centre O on
the normal through its reference point OT (for model I that normal is the
unsteered rear axle, so only LTF and BTF matter).  Each steered wheel's angle
therefore names one curvature of OT, by inverting eqs. 15-18 (``steering``):

    delta = s atan(a kappa / (1 - b kappa))  <=>  kappa = t / (a + b t),  t = tan(s delta)

with s = +1, a = LTF, b = +-BTF/2 at the front and s = -1, a = LTR,
b = +-BTR/2 at the rear (model II).  Wheels the equations steer consistently
give the same kappa; wheels that disagree (a lagging actuator) would slip, and
the model takes the mean of their curvatures.  OT then moves along its heading:

    x' = v cos(yaw),  y' = v sin(yaw),  yaw' = v kappa

``Actuator`` is an optional first-order lag and rate limit between the
commanded and the actual wheel angles, with an exact response to a command
held over a step (zero-order hold).  ``step`` integrates one step: an exact arc
when the curvature is constant over it (an ideal actuator), otherwise RK4 with
the actuator's exact angles at the stage times.  ``closing_error`` measures
the pose against the start of the next pass.  Pure functions on small frozen
dataclasses, no ROS: the ``field_sim`` node is their adapter.
"""

from dataclasses import dataclass
import math

from headland_turns.core.curves import chord
# wrap_angle is also this module's name for it: field_sim and its tests import it from here.
from headland_turns.core.frames import wrap_angle
from headland_turns.core.steering import _wheel_terms, Vehicle, WHEELS
from headland_turns.core.validation import require_finite, require_non_negative


@dataclass(frozen=True)
class Actuator:
    """
    The steering actuator of every wheel: first-order lag and rate limit.

    ``time_constant`` (s) is the lag tau of d delta/dt = (command - delta) / tau,
    0 for none; ``max_rate`` (rad/s) clips that rate, None for no limit.  With
    neither the wheels take every command at once (an ideal actuator).
    """

    time_constant: float = 0.0
    max_rate: float | None = None

    def __post_init__(self):
        object.__setattr__(self, 'time_constant',
                           require_non_negative('actuator time constant',
                                                self.time_constant))
        if self.max_rate is not None:
            rate = require_finite('actuator max rate', self.max_rate)
            if rate <= 0.0:
                raise ValueError(f'actuator max rate must be > 0 rad/s (or None for no '
                                 f'limit), got {self.max_rate!r}')
            object.__setattr__(self, 'max_rate', rate)

    @property
    def ideal(self) -> bool:
        """Tell whether the wheels follow every command at once."""
        return self.time_constant == 0.0 and self.max_rate is None

    def respond(self, angle: float, command: float, t: float) -> float:
        """
        Return the wheel angle ``t`` seconds after ``angle``, ``command`` held, rad.

        Exact for d delta/dt = clip((command - delta) / tau, -r, r): at the rate
        limit r while the error exceeds r tau, then exponentially.
        """
        error = command - angle
        if error == 0.0 or self.ideal:
            return command
        tau, rate = self.time_constant, self.max_rate
        if tau == 0.0:
            # Without a lag the actuator has a rate limit, or it is ideal (above).
            assert rate is not None, 'an ideal actuator follows at once'
            return command if abs(error) <= rate * t else angle + math.copysign(rate * t, error)
        if rate is not None and abs(error) > rate * tau:
            t_linear = (abs(error) - rate * tau) / rate
            if t <= t_linear:
                return angle + math.copysign(rate * t, error)
            t -= t_linear
            error = math.copysign(rate * tau, error)
        return command - error * math.exp(-t / tau)


@dataclass(frozen=True)
class SimState:
    """Pose of the reference point OT (m, m, rad) and the actual wheel angles (WHEELS order)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0
    angles: tuple = (0.0, 0.0, 0.0, 0.0)


def wheel_curvatures(vehicle: Vehicle, angles) -> tuple:
    """
    Return the curvature of OT that each steered wheel's angle commands, 1/m.

    ``angles`` are the four wheel angles in WHEELS order (model I ignores the
    rear two).  Raises ValueError for an angle the geometry cannot turn with
    (|delta| >= 90 deg, or a centre inside the wheel's own track).
    """
    out = []
    for wheel, terms, delta in zip(WHEELS, _wheel_terms(vehicle), angles):
        if terms is None:
            continue
        sign, a, b = terms
        delta = require_finite(f'wheel angle {wheel}', delta)
        if abs(delta) >= 0.5 * math.pi:
            raise ValueError(f'wheel {wheel} is steered {math.degrees(delta):.4g} deg; '
                             'a wheel angle must stay within +-90 deg')
        t = math.tan(sign * delta)
        denominator = a + b * t
        if denominator <= 0.0:
            raise ValueError(f'wheel {wheel} at {math.degrees(delta):.4g} deg puts the turning '
                             'centre inside its own track: beyond the steering geometry')
        out.append(t / denominator)
    return tuple(out)


def curvature_from_wheels(vehicle: Vehicle, angles) -> float:
    """Return the curvature of OT the steered wheels give together (their mean), 1/m."""
    kappas = wheel_curvatures(vehicle, angles)
    return math.fsum(kappas) / len(kappas)


def _respond_all(vehicle, actuator, angles, command, t):
    steered = len(vehicle.steered_wheels)
    return tuple(actuator.respond(a, c, t) if i < steered else 0.0
                 for i, (a, c) in enumerate(zip(angles, command)))


def step(vehicle: Vehicle, actuator: Actuator, state: SimState, command, speed: float,
         dt: float, slip: float = 0.0) -> SimState:
    """
    Integrate ``dt`` seconds at ``speed`` with the wheel ``command`` held; return the state.

    ``command`` holds the four commanded wheel angles in WHEELS order (0 for
    unsteered wheels).  ``slip`` is the fraction of the wheels' curvature the
    machine loses by sliding sideways (an understeering tyre model: the path
    curvature is (1 - slip) times the wheels').  Exact when the actual angles
    are constant over the step; otherwise RK4, error O(dt^5) per step away
    from the rate limit's kink.
    """
    grip = 1.0 - require_non_negative('slip', slip)
    dt = require_non_negative('time step', dt)
    v = require_finite('speed', speed)
    command = tuple(float(c) for c in command)
    if len(command) != 4:
        raise ValueError(f'command must hold 4 wheel angles (fl, fr, rl, rr), got {command!r}')
    end = _respond_all(vehicle, actuator, state.angles, command, dt)
    if end == state.angles or actuator.ideal:
        kappa = grip * curvature_from_wheels(vehicle, end)
        x, y, yaw = arc(state.x, state.y, state.yaw, kappa, v * dt)
        return SimState(x, y, yaw, end)
    mid = _respond_all(vehicle, actuator, state.angles, command, 0.5 * dt)
    k0, k1, k2 = (grip * curvature_from_wheels(vehicle, a) for a in (state.angles, mid, end))
    # RK4 on (x, y, yaw) with stage headings p1..p4; yaw' depends on time only,
    # so its own update is Simpson's rule.
    h, p1 = dt, state.yaw
    p2 = p1 + 0.5 * h * v * k0
    p3 = p1 + 0.5 * h * v * k1
    p4 = p1 + h * v * k1
    x = state.x + h * v / 6.0 * (math.cos(p1) + 2 * math.cos(p2) + 2 * math.cos(p3)
                                 + math.cos(p4))
    y = state.y + h * v / 6.0 * (math.sin(p1) + 2 * math.sin(p2) + 2 * math.sin(p3)
                                 + math.sin(p4))
    yaw = p1 + h * v / 6.0 * (k0 + 4.0 * k1 + k2)
    return SimState(x, y, yaw, end)


def arc(x: float, y: float, yaw: float, kappa: float, length: float) -> tuple:
    """Return the pose after driving ``length`` m on an arc of curvature ``kappa`` (exact)."""
    turn = kappa * length
    # The chord points along the mean heading, half the turn on from the start.
    c = chord(length, kappa)
    mean = yaw + 0.5 * turn
    return x + c * math.cos(mean), y + c * math.sin(mean), yaw + turn


@dataclass(frozen=True)
class ClosingError:
    """
    A pose against the start of the next pass, in that pass's frame.

    ``along`` (m) is along the pass direction (negative: before the start
    line), ``lateral`` (m) to its left, ``heading`` (rad) the yaw difference
    wrapped to (-pi, pi].
    """

    along: float
    lateral: float
    heading: float


def closing_error(start: tuple, x: float, y: float, yaw: float) -> ClosingError:
    """Return the pose (x, y, yaw) against the next pass starting at ``start`` = (x, y, yaw)."""
    sx, sy, syaw = start
    c, s = math.cos(syaw), math.sin(syaw)
    dx, dy = x - sx, y - sy
    return ClosingError(c * dx + s * dy, -s * dx + c * dy, wrap_angle(yaw - syaw))


def crossing(start: tuple, before: SimState, after: SimState):
    """
    Find where a step crosses the start line of the next pass; return (fraction, error).

    The step from ``before`` to ``after`` crosses it when the along-track
    coordinate goes from below 0 to 0 or above; ``fraction`` in [0, 1] says
    where, and the ``ClosingError`` is that of the pose there, interpolated
    linearly (error ~ (v dt)^2 kappa / 8: micrometres at the simulator's
    steps).  None if the step does not cross the line.
    """
    e0 = closing_error(start, before.x, before.y, before.yaw)
    e1 = closing_error(start, after.x, after.y, after.yaw)
    if not (e0.along < 0.0 <= e1.along):
        return None
    f = -e0.along / (e1.along - e0.along)
    error = closing_error(start, before.x + f * (after.x - before.x),
                          before.y + f * (after.y - before.y),
                          before.yaw + f * (after.yaw - before.yaw))
    return f, error
