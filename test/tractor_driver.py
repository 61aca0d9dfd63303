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
The planner's side of driving a simulated tractor through a turn, without ROS.

The pure closed-loop tests drive the core's kinematic tractor with what the
planner node streams: ``test_follow`` against the follower in lockstep, and
``test_field_model`` a whole core ``Field``.  Both build the follower the way
the node does and turn its setpoint into the four wheel angles the simulator
takes, so both do it here, once.  (``test_tracking`` drives a point at the
curvature level instead, with the core's exact arc step.)
"""

from dataclasses import dataclass
import math

from headland_turns.core.follow import FollowOptions, OdometrySample, start, STREAMING
from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import (
    Actuator, closing_error, ClosingError, crossing, curvature_from_wheels, SimState, step)
from headland_turns.core.limits import curvature_bounds
from headland_turns.core.sensors import Receiver, SensorModel
from headland_turns.core.steering import Vehicle, WHEELS


def follow_options(model, speed, control_rate, rmin, limits, /, **kwargs) -> FollowOptions:
    """
    Return the node's follow options for steering ``model`` ('I' or 'II').

    Clipped to ``limits.max_angle``, with the largest curvature the node plans
    with (``curvature_bounds`` at ``rmin`` and ``speed``); ``kwargs`` override
    any option, ``speed`` too (the others are positional-only for that).
    """
    vehicle = Vehicle(model)
    options = {'vehicle': vehicle, 'speed': speed, 'control_rate': control_rate,
               'max_angle': limits.max_angle,
               'kappa_max': curvature_bounds(rmin, speed, vehicle, limits).kappa_max}
    return FollowOptions(**{**options, **kwargs})


def wheel_command(setpoint) -> tuple:
    """Return a follower setpoint's commands as the four wheel angles, WHEELS order, rad."""
    command = [0.0] * 4
    for wheel, value in zip(setpoint.wheels, setpoint.commands):
        command[WHEELS.index(wheel)] = value
    return tuple(command)


# -- a machine the planner is not told about, driven in lockstep sim time ----------

#: The simulator's integration steps within each control period (200 Hz at 50 Hz).
SIM_STEPS = 4
#: Where the simulator's first 4 m pass ends.
FIELD_PASS_END = Pose2D(4.0, 0.0, 0.0)
#: Metres driven after the stream without meeting the next pass before giving up.
GIVE_UP = 10.0
#: Nanoseconds of sim time at the turn's start (any instant will do).
T0_NS = 7 * 10**9


@dataclass(frozen=True)
class Machine:
    """
    The real machine against its plan: what the planner is not told.

    ``lag`` (s) is its steering actuators' first-order time constant,
    ``max_rate`` (rad/s, None: none) their rate limit, ``speed_scale`` how much
    faster than commanded it drives, ``slip`` the fraction of the wheels'
    curvature it loses sideways, ``start_offset`` (m) how far left of the pass
    end it reported it starts the turn.
    """

    lag: float = 0.0
    max_rate: float | None = None
    speed_scale: float = 1.0
    slip: float = 0.0
    start_offset: float = 0.0


@dataclass(frozen=True)
class Drive:
    """
    One turn driven: where the machine met the next pass and what was streamed.

    ``error`` is the ``ClosingError`` where it crossed the next pass's start
    line (``crossed``) or, if it never did, where the stream ended;
    ``peak_rate`` (rad/s) the largest rate of any streamed wheel command
    (their change between setpoints over the period); ``follower`` the
    follower at the end and ``setpoints`` every setpoint streamed.
    """

    error: ClosingError
    crossed: bool
    peak_rate: float
    follower: object
    setpoints: tuple


def _fix_sample(fix, now_ns):
    return OdometrySample.level(fix.x, fix.y, fix.yaw, fix.speed, fix.yaw_rate, 'odom',
                                fix.stamp_ns, now_ns)


def drive_turn(turn, options, machine: Machine = Machine(), sensor: SensorModel = SensorModel(),
               pass_end: Pose2D = FIELD_PASS_END) -> Drive:
    """
    Drive ``turn`` from ``pass_end`` as field_sim does in lockstep; return the ``Drive``.

    The follower (``options``: by time or by odometry) streams one setpoint a
    control period; between two, the core's kinematic tractor integrates
    SIM_STEPS steps of ``machine`` and ``sensor`` observes each.  The
    odometry a tick reads is the newest fix the sensor has delivered by then
    (the ideal sensor: the tick's own instant, as field_sim in lockstep).
    """
    vehicle = options.vehicle
    actuator = Actuator(machine.lag, machine.max_rate)
    period_ns = round(1e9 / options.control_rate)
    dt = period_ns * 1e-9 / SIM_STEPS
    receiver = Receiver(sensor)
    v = options.speed * machine.speed_scale
    now = T0_NS
    # The machine has been on the pass: the sensor's fixes of it are in flight.
    for k in range(-round(0.5 / dt), 1):
        back = v * k * dt
        receiver.observe(now + round(k * dt * 1e9), pass_end.x + back * math.cos(pass_end.yaw),
                         pass_end.y + back * math.sin(pass_end.yaw), pass_end.yaw, v, 0.0)
    odom = OdometrySample.level(pass_end.x, pass_end.y, pass_end.yaw, v, 0.0, 'odom', now, now)
    follower = start(turn, pass_end, 'odom', now, options, odom)
    off = machine.start_offset
    state = SimState(pass_end.x - off * math.sin(pass_end.yaw),
                     pass_end.y + off * math.cos(pass_end.yaw), pass_end.yaw)
    target = tuple(float(c) for c in pass_end.apply(*turn.end_pose))
    crossed, stream_end, odometer = None, None, 0.0
    last_command, peak, setpoints = (0.0,) * 4, 0.0, []
    while True:
        if follower.status == STREAMING:
            if options.odometry:
                fix = receiver.latest()
                sample = _fix_sample(fix, now) if fix is not None and fix.stamp_ns >= T0_NS \
                    else odom
                follower, sp = follower.at_odometry(now, sample)
            else:
                follower, sp = follower.at_time(now)
            setpoints.append(sp)
            command, v = wheel_command(sp), sp.speed * machine.speed_scale
            peak = max(peak, max(abs(a - b) for a, b in zip(command, last_command))
                       / (period_ns * 1e-9))
            last_command = command
        elif stream_end is None:
            # The simulator takes over: wheels straight, the pass speed.
            stream_end = (closing_error(target, state.x, state.y, state.yaw), odometer)
            command, v = (0.0,) * 4, options.speed * machine.speed_scale
        for i in range(1, SIM_STEPS + 1):
            before = state
            state = step(vehicle, actuator, state, command, v, dt, machine.slip)
            odometer += v * dt
            if crossed is None:
                crossed = crossing(target, before, state)
            if stream_end is not None and crossed:
                return Drive(crossed[1], True, peak, follower, tuple(setpoints))
            if stream_end is not None and odometer > stream_end[1] + GIVE_UP:
                return Drive(stream_end[0], False, peak, follower, tuple(setpoints))
            kappa = (1.0 - machine.slip) * curvature_from_wheels(vehicle, state.angles)
            receiver.observe(now + i * period_ns // SIM_STEPS, state.x, state.y, state.yaw,
                             v, v * kappa)
        now += period_ns
