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
The field simulator node: a kinematic tractor driven by the planner's stream.

It drives straight passes of ``field.pass_length``; at each pass end it
publishes ``pass_end`` (the pose it reached), follows the planner's
per-wheel steering setpoints and speed through the turn, measures where it
crosses the start line of the next pass (the closing error), and drives that
pass.  It publishes ``odom`` (nav_msgs/Odometry), a TF-free ``sim_pose``
(geometry_msgs/PoseStamped) and one JSON line per event on ``sim_status``
(ready, pass_end, turn with its closing error, field_done, failed).  The
field itself (its phases, the tractor, crossings and results) is
``core.field``, the physics ``core.kinematic_model``; this node adapts them to
topics and the clock: the handshake with the planner, the /clock lockstep and
its pace, pairing the five setpoint topics, publishing.

A whole field (``field.file``: a WGS84 GeoJSON Polygon, its holes obstacles):
the simulator projects it into ``field.frame_id`` (a local ENU frame centred
on the field), lays swaths ``field.working_width`` apart along the AB line
(``field.ab_line``, default the longest edge) clipped to the boundary shrunk
by ``field.headland`` (``core.field_plan``), and drives them in turn, each as
long as its swath.  It publishes the field's edge and its obstacles on
``field_boundary`` (PolygonStamped, latched, once: the outer ring, then each
obstacle's, every ring closed by repeating its first point; the planner
keeps every turn's swept areas out of them) and, as each pass begins, where the pass
after it starts on ``next_pass_start`` (latched: the planner turns to it at
that pass's end).  Without a file the field is ``field.passes`` straight
passes of ``field.pass_length``, as before.

Two clocks:

- ``sim.publish_clock: true`` (sim time): the simulator owns time.  It
  integrates at ``sim.rate`` and publishes ``/clock`` at every control period,
  with every message it stamps and at the field's end (not at the silent steps
  in between, where nothing on sim time is due).  At every control period of
  the planner (``stream.control_rate``, which a shared parameter file keeps
  equal), it waits until it holds the setpoint stamped for that instant before
  integrating on (publishing ``odom`` first, for a planner that follows it), so the closed
  loop is deterministic and runs as fast as the two processes answer
  (``sim.real_time_factor`` can slow it).  The turn ends with the planner's
  ``completed`` event and its straight-ahead setpoint, whichever comes last,
  so a time-indexed and an odometry-indexed stream both work.  Run the
  planner with ``use_sim_time:=true``.
- ``false`` (wall time): a timer at ``sim.rate`` integrates the latest
  setpoints over the elapsed time of the node's clock, all of it however
  late the timer fires, and each setpoint is taken at the time the
  middleware received it, so a loaded simulator does not drive a different
  turn from the one streamed.

Load the planner's parameter file too: the vehicle's geometry
(``vehicle.*``), the control rate and ``base_frame`` are declared here from
the planner's own table (``core.config``), names, defaults and ranges, so
one file describes one machine.
"""

from dataclasses import dataclass
import math
import time
from typing import Any

from rclpy.clock import Clock, ClockType, ROSClock
from rclpy.node import Node

from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, String

from headland_turns.ros import interface
from geometry_msgs.msg import Point32, PolygonStamped
from headland_turns.core.config import check_all, GEOMETRY, parameters, vehicle_from
from headland_turns.core.field import (
    Aborted, Completed, Failed, Field, FieldDone, FieldSettings, Moved, OffSchedule,
    PassEndReached, Phase, Planned, Reading, Rejected, Replaced, Setpoint, Started, TurnResult)
from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import Actuator, SimState, wrap_angle
from headland_turns.core.sensors import Receiver, SensorModel
from headland_turns.core.steering import Vehicle, WHEELS
from headland_turns.core.validation import require_positive
from headland_turns.ros.entry import run_node
from headland_turns.ros.parameters import current_values, declare_all

#: The planner's names the simulator shares, with the planner's defaults: one
#: parameter file describes one machine.
SHARED = GEOMETRY + ('vehicle.joint_names', 'stream.control_rate', 'base_frame')
#: (name, default, description, (min, max) or None).  Lengths in m, angles in rad.
PARAMETERS = parameters(SHARED) + (
    ('sim.rate', 200.0, 'integration steps per second (of simulated time), Hz',
     (1.0, 10000.0)),
    ('sim.publish_clock', True, 'own the time: publish /clock and step in lockstep with '
     'the planner (run it with use_sim_time); false: follow the node clock', None),
    ('sim.real_time_factor', 0.0, 'with publish_clock: at most this many times real time '
     '(0: as fast as the planner answers)', (0.0, 1000.0)),
    ('sim.setpoint_timeout', 2.0, 'with publish_clock: longest wait for a setpoint, s of '
     'real time (then the last one is held)', (0.01, 60.0)),
    ('sim.wait_for_observer', False, 'before driving, also wait until something subscribes '
     'to sim_pose (a recorder that wants the whole track)', None),
    ('sim.publish_rate', 50.0, 'odom and sim_pose messages per second (of simulated '
     'time), Hz', (0.1, 10000.0)),
    ('actuator.time_constant', 0.0, 'first-order lag of every steered wheel, s (0: none)',
     (0.0, 10.0)),
    ('actuator.max_rate', 0.0, 'steering rate limit of every wheel, rad/s (0: none)',
     (0.0, 50.0)),
    ('field.passes', 6, 'straight passes to drive, with a turn between each two', (1, 1000)),
    ('field.pass_length', 30.0, 'length of each pass, m', (0.1, 10000.0)),
    ('field.speed', 2.0 * math.pi / 3.0, 'speed on the passes, m/s (in a turn the '
     "planner's reference speed)", (0.01, 50.0)),
    ('field.start_x', 0.0, 'start of the first pass in field.frame_id, m', None),
    ('field.start_y', 0.0, 'start of the first pass in field.frame_id, m', None),
    ('field.start_yaw', 0.0, 'direction of the first pass, rad', None),
    ('field.frame_id', 'odom', 'fixed frame of odom, sim_pose and pass_end', None),
    ('disturbance.speed_scale', 1.0, 'the tractor drives at this times the commanded speed '
     '(load, slope, an operator\'s throttle)', (0.1, 3.0)),
    ('disturbance.slip', 0.0, 'fraction of the wheels\' curvature lost to sideways slip',
     (0.0, 0.5)),
    ('sensor.position_sigma', 0.0, 'GNSS-like noise of odom\'s position, 1-sigma each '
     'axis, m (0: exact)', (0.0, 10.0)),
    ('sensor.heading_sigma', 0.0, 'noise of odom\'s heading, 1-sigma, rad', (0.0, 1.0)),
    ('sensor.speed_sigma', 0.0, 'noise of odom\'s speed, 1-sigma, m/s', (0.0, 10.0)),
    ('sensor.yaw_rate_sigma', 0.0, 'noise of odom\'s yaw rate, 1-sigma, rad/s', (0.0, 10.0)),
    ('sensor.rate', 0.0, 'odom fixes per second of sim time, Hz, each published once when '
     'it arrives (0: odom at sim.publish_rate and at every control period)', (0.0, 1000.0)),
    ('sensor.latency', 0.0, 'age of each odom fix when it is published, s', (0.0, 5.0)),
    ('sensor.seed', 0, 'seed of the sensor noise: the same seed gives the same run',
     (0, 2**31 - 1)),
    ('sim.joint_states', True, 'publish the actual wheel angles on joint_states '
     '(sensor_msgs/JointState) with odom, as a steering angle sensor would', None),
    ('disturbance.start_offset', 0.0, 'lateral offset of the tractor from the pass end it '
     'reports, to the left, m', (-5.0, 5.0)),
    ('field.file', '', 'a WGS84 GeoJSON Polygon to work whole, its swaths replacing '
     'field.passes, field.pass_length and field.start_* (empty: those passes)', None),
    ('field.working_width', 8.0, 'with field.file: distance between swaths, m',
     (0.1, 100.0)),
    ('field.headland', 12.0, 'with field.file: headland width, m (the swaths end this far '
     'inside the edge and round the obstacles)', (0.1, 500.0)),
    ('field.ab_line', '', "with field.file: the AB line 'xa,ya,xb,yb', m, in the field's "
     'local frame (empty: the longest edge)', None),
    ('field.first_swath', 0, 'with field.file: the first swath worked (0: the first)',
     (0, 100000)),
    ('field.swaths', 0, 'with field.file: how many swaths are worked (0: all from '
     'field.first_swath)', (0, 100000)),
)

_DECLARED = frozenset(name for name, *_ in PARAMETERS)
#: Parameters that may change while the simulator runs; they apply at once.
RUNTIME = ('actuator.time_constant', 'actuator.max_rate', 'sim.real_time_factor',
           'sim.setpoint_timeout')

#: Real time the planner has to answer a pass end with its first setpoint, s.
TURN_START_TIMEOUT = 10.0
#: Real time to let /clock settle in the planner before a pass end, s.
CLOCK_SETTLE = 0.02
#: Steps per executor turn when nothing paces the simulation.
BATCH = 50


@dataclass(frozen=True)
class SimSettings:
    """Validated simulator parameters."""

    vehicle: Vehicle
    actuator: Actuator
    control_period_ns: int
    step_ns: int
    publish_clock: bool
    wait_for_observer: bool
    real_time_factor: float
    setpoint_timeout: float
    publish_period_ns: int
    passes: int
    pass_length: float
    speed: float
    start: Pose2D
    frame_id: str
    base_frame: str
    speed_scale: float = 1.0
    slip: float = 0.0
    start_offset: float = 0.0
    sensor: SensorModel = SensorModel()
    joint_states: bool = True
    joint_names: tuple = ()
    plan: Any = None     # a core.field_plan.FieldPlan with field.file, else None


def _period_ns(rate: float) -> int:
    # As rclpy's create_timer turns a period into nanoseconds.
    return int(float(1.0 / rate) * 1e9)


def settings_from(values: dict) -> SimSettings:
    """Validate parameter ``values`` (name -> value) into SimSettings, or raise ValueError."""
    v = values
    check_all(v, SHARED)
    vehicle = vehicle_from(v)
    max_rate = float(v['actuator.max_rate'])
    frame_id = str(v['field.frame_id']).strip()
    if not frame_id:
        raise ValueError('field.frame_id must name the fixed frame (e.g. odom), got an '
                         'empty string')
    passes = v['field.passes']
    if isinstance(passes, bool) or not isinstance(passes, int) or passes < 1:
        raise ValueError(f'field.passes must be a whole number >= 1, got {passes!r}')
    plan = _field_plan(v)
    if plan is not None:
        first = plan.passes[0]
        passes, v = len(plan.passes), dict(v, **{
            'field.pass_length': first.length, 'field.start_x': first.start.x,
            'field.start_y': first.start.y, 'field.start_yaw': first.start.yaw})
    return SimSettings(
        vehicle=vehicle,
        actuator=Actuator(float(v['actuator.time_constant']), max_rate or None),
        control_period_ns=_period_ns(require_positive('stream.control_rate',
                                                      v['stream.control_rate'])),
        step_ns=_period_ns(require_positive('sim.rate', v['sim.rate'])),
        publish_clock=bool(v['sim.publish_clock']),
        wait_for_observer=bool(v['sim.wait_for_observer']),
        real_time_factor=float(v['sim.real_time_factor']),
        setpoint_timeout=require_positive('sim.setpoint_timeout', v['sim.setpoint_timeout']),
        publish_period_ns=_period_ns(require_positive('sim.publish_rate',
                                                      v['sim.publish_rate'])),
        passes=passes,
        pass_length=require_positive('field.pass_length', v['field.pass_length']),
        speed=require_positive('field.speed', v['field.speed']),
        start=Pose2D(v['field.start_x'], v['field.start_y'], v['field.start_yaw']),
        frame_id=frame_id,
        base_frame=str(v['base_frame']) or 'base_link',
        speed_scale=require_positive('disturbance.speed_scale', v['disturbance.speed_scale']),
        slip=float(v['disturbance.slip']),
        start_offset=float(v['disturbance.start_offset']),
        sensor=SensorModel(
            float(v['sensor.position_sigma']), float(v['sensor.heading_sigma']),
            float(v['sensor.speed_sigma']), float(v['sensor.yaw_rate_sigma']),
            float(v['sensor.rate']) or None, float(v['sensor.latency']), int(v['sensor.seed'])),
        joint_states=bool(v['sim.joint_states']),
        joint_names=_joint_names(v['vehicle.joint_names'], vehicle.steered_wheels),
        plan=plan)


def _field_plan(v: dict):
    """Return the FieldPlan of ``field.file``, or None without one; ValueError says why not."""
    path = str(v['field.file']).strip()
    if not path:
        return None
    # Only here: a whole field needs shapely and pyproj, which plain passes do not.
    from headland_turns.core.field_plan import parse_ab, plan_field, read_field_file
    count = int(v['field.swaths']) or None
    try:
        return plan_field(read_field_file(path), float(v['field.working_width']),
                          float(v['field.headland']), parse_ab(v['field.ab_line']),
                          int(v['field.first_swath']), count)
    except ValueError as exc:
        raise ValueError(f'field.file {path!r}: {exc}') from None


def _joint_names(names, wheels) -> tuple:
    """Return the steering joints of the steered ``wheels`` (fl, fr, rl, rr order)."""
    names = tuple(str(n) for n in names)
    if len(names) < len(wheels):
        raise ValueError(f'vehicle.joint_names names {len(names)} joints; the steered wheels '
                         f'{", ".join(wheels)} need {len(wheels)}')
    return names[:len(wheels)]


def field_settings(cfg: SimSettings) -> FieldSettings:
    """Return what the field model needs of the simulator's settings."""
    return FieldSettings(
        vehicle=cfg.vehicle, actuator=cfg.actuator, passes=cfg.passes,
        pass_length=cfg.pass_length, speed=cfg.speed, start=cfg.start,
        control_period_ns=cfg.control_period_ns, step_ns=cfg.step_ns,
        lockstep=cfg.publish_clock, speed_scale=cfg.speed_scale, slip=cfg.slip,
        start_offset=cfg.start_offset,
        pass_lengths=() if cfg.plan is None else tuple(p.length for p in cfg.plan.passes))


def planner_event(event: interface.Event):
    """Return what the field model needs of one of the planner's events; None if nothing."""
    match event:
        case interface.TurnRejected():
            return Rejected(event.reason)
        case interface.TurnPlanned():
            return Planned(event.turn_number, event.turn, event.side, event.length,
                           event.duration, event.end_pose)
        case interface.TurnStarted():
            stamp = event.start_stamp
            return Started(event.turn_number, stamp.sec * 10**9 + stamp.nanosec)
        case interface.TurnCompleted():
            return Completed(event.turn_number)
        case interface.TurnAborted():
            return Aborted(event.turn_number, event.reason)
        case interface.TurnReplaced():
            return Replaced(event.turn_number)
    return None


class _SetpointPairs:
    """
    The planner's setpoints as they arrive, one message per topic per setpoint.

    The wheel topics and ``reference`` are not ordered with each other: the
    i-th message of each belong together.
    """

    def __init__(self, wheels: tuple):
        self._wheels = wheels
        self.reset()

    def reset(self):
        """Forget every message so far (a new turn's stream starts)."""
        self._buffers = {key: [] for key in self._wheels + ('reference',)}
        self._consumed = 0

    def add(self, key: str, msg) -> list:
        """Keep ``msg`` of topic ``key``; return the setpoints it completes, in order."""
        self._buffers[key].append(msg)
        complete = min(len(b) for b in self._buffers.values())
        setpoints = []
        while self._consumed < complete:
            i = self._consumed
            self._consumed += 1
            angles = [0.0, 0.0, 0.0, 0.0]
            for w in self._wheels:
                angles[WHEELS.index(w)] = float(self._buffers[w][i].data)
            ref = self._buffers['reference'][i]
            setpoints.append(Setpoint(tuple(angles), float(ref.twist.linear.x),
                                      float(ref.twist.angular.z), _stamp_ns(ref.header.stamp)))
        return setpoints


def _stamp_ns(stamp) -> int:
    return stamp.sec * 10**9 + stamp.nanosec


def _time_msg(ns: int):
    msg = ClockMsg()
    msg.clock.sec, msg.clock.nanosec = ns // 10**9, ns % 10**9
    return msg


def _pose_message(frame_id, ns, state) -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = _time_msg(ns).clock
    msg.pose.position.x, msg.pose.position.y = state.x, state.y
    msg.pose.orientation.z = math.sin(0.5 * state.yaw)
    msg.pose.orientation.w = math.cos(0.5 * state.yaw)
    return msg


def _pose(pose) -> interface.Pose:
    return (pose.x, pose.y, wrap_angle(pose.yaw))


def turn_event(r: TurnResult) -> interface.SimTurn:
    """Return a turn's result as sim_status publishes it."""
    return interface.SimTurn(
        turn_number=r.turn_number, turn=r.kind, side=r.side, width=r.width, length=r.length,
        duration=r.duration, lateral_error=r.lateral_error, heading_error=r.heading_error,
        time_error=r.time_error, start_offset=r.start_offset, setpoints=r.setpoints,
        missed_setpoints=r.missed_setpoints, max_setpoint_gap=r.max_setpoint_gap,
        pass_end=_pose(r.pass_end), next_pass_start=_pose(r.next_pass_start))


def failed_event(failed: Failed) -> interface.SimFailed:
    """Return a failure as sim_status publishes it: the reason, and the turn that missed."""
    m = failed.missed
    if m is None:
        return interface.SimFailed(failed.reason)
    miss = None if m.miss is None else interface.Miss(
        along=m.miss.along, lateral=m.miss.lateral, heading=m.miss.heading)
    return interface.SimFailed(failed.reason, interface.MissedPass(
        turn_number=m.turn_number, turn=m.kind, side=m.side, width=m.width,
        duration=m.duration, miss=miss, pass_end=_pose(m.pass_end),
        next_pass_start=_pose(m.next_pass_start)))


class FieldSim(Node):
    """Drive passes and, between them, the planner's turns with a kinematic tractor."""

    def __init__(self, **kwargs):
        super().__init__('field_sim', **kwargs)
        declare_all(self, PARAMETERS)
        self._cfg = cfg = settings_from(self._values())
        self._field = Field(field_settings(cfg))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._pairs = _SetpointPairs(cfg.vehicle.steered_wheels)
        self._blocked_since = None            # wall time the lockstep started waiting
        self._clock_sent_wall = 0.0
        self._next_pose_ns = 0
        self._connect_since = time.monotonic()
        self._connect_logged = 0.0
        self._ready_at = None
        self._wall_start = None
        self._asked_wall = None               # wall time the last pass end was sent
        self._pace = None                     # (wall, sim ns) the real-time factor counts from

        self._odom_pub = self._publisher(Odometry, interface.ODOM, interface.BUFFERED)
        # odom through a GNSS-like receiver (noise, rate, latency), unless ideal.
        self._receiver = None if cfg.sensor.ideal else Receiver(cfg.sensor)
        self._last_fix_ns = None
        self._joint_pub = (self._publisher(JointState, interface.JOINT_STATES, interface.BUFFERED)
                           if cfg.joint_states else None)
        self._pose_pub = self._publisher(PoseStamped, interface.SIM_POSE, interface.BUFFERED)
        self._pass_end_pub = self._publisher(PoseStamped, interface.PASS_END, interface.DEFAULT)
        self._status_pub = self._publisher(String, interface.SIM_STATUS_TOPIC, interface.EVENTS)
        self._clock_pub = (self._publisher(ClockMsg, interface.CLOCK, interface.DEFAULT)
                           if cfg.publish_clock else None)
        # A whole field: its edge and, pass by pass, where the next pass starts.
        self._boundary_pub = self._next_start_pub = None
        if cfg.plan is not None:
            self._boundary_pub = self._publisher(
                PolygonStamped, interface.FIELD_BOUNDARY, interface.LATCHED)
            self._next_start_pub = self._publisher(
                PoseStamped, interface.NEXT_PASS_START, interface.LATCHED)
        self._wheel_subs = [
            self._subscription(Float64, interface.WHEEL_TOPICS[w], self._buffer(w),
                               interface.BUFFERED)
            for w in cfg.vehicle.steered_wheels]
        self._ref_sub = self._subscription(TwistStamped, interface.REFERENCE,
                                           self._buffer('reference'), interface.BUFFERED)
        self._status_sub = self._subscription(
            String, interface.TURN_STATUS_TOPIC, self._on_turn_status, interface.EVENTS)
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._watchdog = self.create_timer(0.01, self._on_watchdog, clock=self._steady)
        self._kick = self.create_guard_condition(self._advance)
        self._step_timer = None
        self._settle_timer = None
        mode = 'sim time (publishing /clock)' if cfg.publish_clock else 'wall time'
        if cfg.plan is not None:
            plan = cfg.plan
            self.get_logger().info(
                f'field {plan.field.name!r}: {len(plan.swaths.swaths)} swaths '
                f'{plan.swaths.width:g} m apart, headland {plan.swaths.headland:g} m; working '
                f'{len(plan.passes)} of them')
        self.get_logger().info(
            f'model {cfg.vehicle.model}, {cfg.passes} passes of {cfg.pass_length:g} m at '
            f'{cfg.speed:g} m/s, {mode}, actuator {self._actuator_text()}; waiting for the '
            'planner')

    @property
    def results(self) -> list:
        """Return the per-turn results so far, as published on sim_status."""
        return [turn_event(r) for r in self._field.results]

    def _publisher(self, msg_type, topic, qos):
        return interface.quiet_publisher(self, msg_type, topic, qos)

    def _subscription(self, msg_type, topic, callback, qos):
        return interface.quiet_subscription(self, msg_type, topic, callback, qos)

    # -- parameters -------------------------------------------------------

    def _values(self, overrides=()):
        return current_values(self, PARAMETERS, overrides)

    def _on_set_parameters(self, params):
        fixed = sorted(p.name for p in params if p.name in _DECLARED and p.name not in RUNTIME)
        if fixed:
            return SetParametersResult(
                successful=False,
                reason=f'{", ".join(fixed)} cannot change while the simulator runs; '
                       f'restart it (at run time only {", ".join(RUNTIME)} can)')
        try:
            cfg = settings_from(self._values(params))
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        self._cfg = cfg
        self._field.set_actuator(cfg.actuator)
        self._pace = None
        self.get_logger().info(f'actuator now {self._actuator_text()}')
        return SetParametersResult(successful=True)

    def _actuator_text(self):
        a = self._cfg.actuator
        parts = ([f'lag {a.time_constant:g} s'] if a.time_constant else []) + (
            [f'rate limit {a.max_rate:g} rad/s'] if a.max_rate is not None else [])
        return ', '.join(parts) or 'ideal'

    # -- the planner's stream and events ------------------------------------

    def _buffer(self, key):
        def store(msg, info):
            if not self._field.expects_setpoints:
                return
            completed = self._pairs.add(key, msg)
            if completed and self._step_timer is not None:
                # On the wall clock the tractor drives to when the setpoint
                # arrived before it takes it: a callback run late (a busy
                # executor) does not leave the old one held longer.
                self._handle(self._field.run_to(self._arrival_ns(info)))
            for setpoint in completed:
                self._handle(self._field.setpoint(setpoint))
                self._blocked_since = None
                self._kick.trigger()
        return store

    def _arrival_ns(self, info) -> int:
        """Return when the middleware received a message: ns of the node's clock, <= now."""
        clock = self.get_clock()
        now_ns = clock.now().nanoseconds
        if isinstance(clock, ROSClock) and clock.ros_time_is_active:
            return now_ns    # the receive stamp is system time; the node's clock is not
        return min(int(info['received_timestamp']), now_ns)

    def _on_turn_status(self, msg):
        if not self._field.expects_setpoints:
            return
        try:
            event = planner_event(interface.read_status(msg))
        except ValueError:
            return
        if event is not None:
            self._handle(self._field.event(event))
            self._kick.trigger()

    # -- getting going ------------------------------------------------------

    def _on_watchdog(self):
        phase = self._field.phase
        if phase is Phase.CONNECTING:
            self._try_connect()
        elif phase is Phase.AWAIT_TURN:
            if time.monotonic() - self._asked_wall > TURN_START_TIMEOUT:
                self._handle(self._field.planner_silent(TURN_START_TIMEOUT))
        elif self._cfg.publish_clock and phase in (Phase.PASS, Phase.TURN):
            self._check_blocked()
            if self._cfg.real_time_factor > 0.0:
                self._advance()

    def _try_connect(self):
        missing = self._missing()
        now = time.monotonic()
        if missing:
            self._ready_at = None
            if now - self._connect_logged > 5.0 and now - self._connect_since > 2.0:
                self._connect_logged = now
                self.get_logger().info('waiting for ' + ', '.join(missing))
            return
        if self._ready_at is None:
            # Let late-joining transient-local history arrive, to be ignored.
            self._ready_at = now + 0.5
        if now >= self._ready_at:
            self._start()

    def _missing(self) -> list:
        """Name what the handshake still waits for: the planner's ends of every topic."""
        missing = []
        if self._pass_end_pub.get_subscription_count() == 0:
            missing.append('a pass_end subscriber')
        for sub in self._wheel_subs + [self._ref_sub, self._status_sub]:
            if sub.get_publisher_count() == 0:
                missing.append(sub.topic_name)
        if self._clock_pub is not None and not self._clock_follower():
            missing.append(f'a /clock subscriber in {self.get_namespace()} (the planner with '
                           'use_sim_time:=true)')
        for pub in (self._boundary_pub, self._next_start_pub):
            if pub is not None and pub.get_subscription_count() == 0:
                missing.append(f'a {pub.topic_name} subscriber')
        if self._cfg.wait_for_observer and self._pose_pub.get_subscription_count() == 0:
            missing.append('a sim_pose subscriber (sim.wait_for_observer is true)')
        return missing

    def _clock_follower(self) -> bool:
        # /clock is global: a sim-time node elsewhere does not mean our planner follows it.
        ns = self.get_namespace()
        others = [info for info in self.get_subscriptions_info_by_topic('/clock')
                  if info.node_namespace == ns and info.node_name != self.get_name()]
        return bool(others) and self._clock_pub.get_subscription_count() > 0

    def _start(self):
        cfg = self._cfg
        self._field.start(0 if cfg.publish_clock else self.get_clock().now().nanoseconds)
        self._wall_start = time.monotonic()
        self._status(interface.SimReady(
            model=cfg.vehicle.model, passes=cfg.passes, pass_length=cfg.pass_length,
            speed=cfg.speed, clock='sim' if cfg.publish_clock else 'wall',
            actuator=interface.SimActuator(time_constant=cfg.actuator.time_constant,
                                           max_rate=cfg.actuator.max_rate),
            disturbance=interface.SimDisturbance(speed_scale=cfg.speed_scale, slip=cfg.slip,
                                                 start_offset=cfg.start_offset),
            control_rate=1e9 / cfg.control_period_ns, rate=1e9 / cfg.step_ns))
        self.get_logger().info('planner found: driving pass 1')
        if cfg.plan is not None:
            self._publish_boundary()
            self._publish_next_start(0)
        if cfg.publish_clock:
            self._publish_clock()
            self._publish_pose(self._field.reading(), force=True)
            self._kick.trigger()
        else:
            self._publish_pose(self._field.reading(), force=True)
            self._step_timer = self.create_timer(cfg.step_ns * 1e-9, self._on_wall_step)

    # -- stepping in lockstep (sim time) ----------------------------------------

    def _check_blocked(self):
        if not self._field.blocked:
            self._blocked_since = None
            return
        now = time.monotonic()
        if self._blocked_since is None:
            self._blocked_since = now
            return
        if now - self._clock_sent_wall > 0.25:
            self._publish_clock()   # /clock is best effort at the planner: say it again
        if now - self._blocked_since > self._cfg.setpoint_timeout:
            tick_ns = self._field.miss_setpoint()
            self.get_logger().warning(
                f'no setpoint for {tick_ns * 1e-9:.3f} s within '
                f'{self._cfg.setpoint_timeout:g} s: holding the last one')
            self._blocked_since = None
            self._kick.trigger()

    def _advance(self):
        """Integrate in lockstep until a setpoint is due (sim time only)."""
        cfg, field = self._cfg, self._field
        if not cfg.publish_clock:
            return
        if cfg.real_time_factor > 0.0:
            now = time.monotonic()
            if self._pace is None or field.blocked:
                self._pace = (now, field.time_ns)
            allowed = self._pace[1] + (now - self._pace[0]) * cfg.real_time_factor * 1e9
            while field.can_step and field.time_ns < allowed:
                self._handle(field.step())
            return
        for _ in range(BATCH):
            if not field.can_step:
                return
            self._handle(field.step())
        self._kick.trigger()

    # -- stepping on the wall clock -----------------------------------------------

    def _on_wall_step(self):
        self._handle(self._field.run_to(self.get_clock().now().nanoseconds))

    # -- what the field reports ---------------------------------------------------

    def _handle(self, outputs):
        for out in outputs:
            match out:
                case Moved():
                    self._on_moved(out)
                case PassEndReached():
                    self._on_pass_end(out)
                case TurnResult():
                    self._on_turn(out)
                case FieldDone():
                    self._on_done(out)
                case Failed():
                    self._on_failed(out)
                case OffSchedule():
                    self.get_logger().warning(
                        f'setpoint stamped {out.stamp_ns * 1e-9:.4f} s, expected '
                        f'{out.expected_ns * 1e-9:.4f} s: is stream.control_rate the '
                        'planner\'s?')

    def _on_moved(self, moved: Moved):
        if self._receiver is not None:
            r = moved.reading
            self._receiver.observe(r.t_ns, r.state.x, r.state.y, r.state.yaw, r.speed,
                                   r.yaw_rate)
        if moved.control_tick:
            # Odometry for this instant before the clock that fires the planner.
            self._publish_pose(moved.reading, force=True)
            self._publish_clock()
        elif self._has_news(moved.reading):
            self._publish_clock()
            self._publish_pose(moved.reading)
        # Otherwise a silent step: nothing on sim time is due before the next
        # control tick, so /clock waits for it.  At 200 steps a second against
        # 50 control ticks, that spares three of every four clock messages and
        # the wake-ups they cost every node on sim time.

    def _on_pass_end(self, reached: PassEndReached):
        cfg, r = self._cfg, reached.reading
        self._status(interface.SimPassEnd(pass_number=reached.number, pose=_pose(r.state),
                                          time=reached.time))
        self._publish_pose(r, force=True)
        if reached.last:
            return
        self._pairs.reset()
        self._asked_wall = time.monotonic()
        msg = _pose_message(cfg.frame_id, r.t_ns, r.state)
        if not cfg.publish_clock:
            self._pass_end_pub.publish(msg)
            return
        # The planner starts the turn at its own clock's now: let this /clock
        # reach it first (messages on different topics are not ordered), then ask.
        self._publish_clock()

        def ask():
            self.destroy_timer(self._settle_timer)
            self._settle_timer = None
            self._publish_clock()
            self._asked_wall = time.monotonic()
            self._pass_end_pub.publish(msg)

        self._settle_timer = self.create_timer(CLOCK_SETTLE, ask, clock=self._steady)

    def _on_turn(self, result: TurnResult):
        self._status(turn_event(result))
        if self._cfg.plan is not None:
            # On the next pass: say where the one after it starts, long before its end.
            self._publish_next_start(result.turn_number)
        self.get_logger().info(
            f'turn {result.turn_number}: {result.kind} to the {result.side}, closing error '
            f'{result.lateral_error * 1e3:+.3f} mm, '
            f'{math.degrees(result.heading_error):+.5f} deg')

    def _on_done(self, done: FieldDone):
        self._publish_clock()   # the field's end, which a silent step may not have said
        self._status(interface.SimFieldDone(
            passes=done.passes, turns=done.turns, worst_lateral_error=done.worst_lateral_error,
            worst_heading_error=done.worst_heading_error, sim_time=done.sim_time,
            wall_time=time.monotonic() - self._wall_start))
        self.get_logger().info(
            f'field done: {done.turns} turns, worst closing error '
            f'{done.worst_lateral_error:.6f} m, {math.degrees(done.worst_heading_error):.5f} deg')
        self._stop_stepping()

    def _on_failed(self, failed: Failed):
        self._publish_clock()
        self.get_logger().error(failed.reason)
        self._status(failed_event(failed))
        self._stop_stepping()

    def _stop_stepping(self):
        if self._step_timer is not None:
            self._step_timer.cancel()

    # -- output -----------------------------------------------------------

    def _status(self, event: interface.Event):
        self._status_pub.publish(interface.status_message(event))

    def _publish_boundary(self):
        """
        Publish the field (m, field.frame_id) on field_boundary, latched: its edge and obstacles.

        interface.FIELD_BOUNDARY's convention: with obstacles, the outer ring
        and then each obstacle's, every ring closed by repeating its first
        point; without, the edge alone, open as before.
        """
        cfg = self._cfg
        msg = PolygonStamped()
        msg.header.frame_id = cfg.frame_id
        msg.header.stamp = _time_msg(self._field.time_ns).clock
        polygon = cfg.plan.field.polygon
        if len(polygon.interiors):
            points = [xy for ring in (polygon.exterior, *polygon.interiors) for xy in ring.coords]
        else:
            points = polygon.exterior.coords[:-1]
        msg.polygon.points = [Point32(x=float(x), y=float(y)) for x, y in points]
        self._boundary_pub.publish(msg)

    def _publish_next_start(self, index: int):
        """Publish the start of the pass after the next pass end (turn ``index + 1``'s goal)."""
        goals = self._cfg.plan.goals
        if index >= len(goals):
            return
        start = goals[index].next_start
        self._next_start_pub.publish(_pose_message(self._cfg.frame_id, self._field.time_ns,
                                                   SimState(start.x, start.y, start.yaw)))

    def _publish_clock(self):
        if self._clock_pub is not None:
            self._clock_pub.publish(_time_msg(self._field.time_ns))
            self._clock_sent_wall = time.monotonic()

    def _has_news(self, reading: Reading) -> bool:
        """Whether this step publishes odometry or a pose (so /clock goes out first)."""
        if reading.t_ns >= self._next_pose_ns:
            return True
        if self._receiver is None or self._cfg.sensor.rate is None:
            return False
        fix = self._receiver.latest()
        return fix is not None and fix.stamp_ns != self._last_fix_ns

    def _publish_pose(self, reading: Reading, force=False):
        cfg = self._cfg
        if self._receiver is not None and cfg.sensor.rate is not None:
            # A receiver at its own rate: each fix once, when it arrives.
            self._publish_fix()
        if not force and reading.t_ns < self._next_pose_ns:
            return
        period = cfg.publish_period_ns
        self._next_pose_ns = (reading.t_ns // period + 1) * period
        pose = _pose_message(cfg.frame_id, reading.t_ns, reading.state)
        if self._receiver is None:
            self._odom_pub.publish(_odometry(pose, cfg.base_frame, reading.speed,
                                             reading.yaw_rate))
        elif cfg.sensor.rate is None:
            self._publish_fix(again=True)
        self._pose_pub.publish(pose)
        if self._joint_pub is not None:
            self._joint_pub.publish(_joint_state(pose.header, cfg, reading.state.angles))

    def _publish_fix(self, again=False):
        """Publish the receiver's newest fix as odom, if it is new (or ``again``)."""
        fix = self._receiver.latest()
        if fix is None or (fix.stamp_ns == self._last_fix_ns and not again):
            return
        self._last_fix_ns = fix.stamp_ns
        state = SimState(fix.x, fix.y, fix.yaw)
        pose = _pose_message(self._cfg.frame_id, fix.stamp_ns, state)
        self._odom_pub.publish(_odometry(pose, self._cfg.base_frame, fix.speed, fix.yaw_rate))


def _odometry(pose: PoseStamped, child_frame: str, speed: float, yaw_rate: float) -> Odometry:
    odom = Odometry()
    odom.header = pose.header
    odom.child_frame_id = child_frame
    odom.pose.pose = pose.pose
    odom.twist.twist.linear.x = speed
    odom.twist.twist.angular.z = yaw_rate
    return odom


def _joint_state(header, cfg: SimSettings, angles) -> JointState:
    """Return the steered wheels' actual angles as JointState, in the planner's joint names."""
    msg = JointState(header=header, name=list(cfg.joint_names))
    msg.position = [float(angles[WHEELS.index(w)]) for w in cfg.vehicle.steered_wheels]
    return msg


def main(args=None):
    """Run the simulator until Ctrl-C or shutdown; exit 2 on invalid parameters."""
    run_node(FieldSim, 'field_sim', args)


if __name__ == '__main__':
    main()
