"""
The field simulator node: a kinematic tractor driven by the planner's stream.

It drives straight passes of ``field.pass_length``; at each pass end it
publishes ``pass_end`` (the pose it reached), follows the planner's
per-wheel steering setpoints and speed through the turn, measures where it
crosses the start line of the next pass (the closing error), and drives that
pass.  It publishes ``odom`` (nav_msgs/Odometry), a TF-free ``sim_pose``
(geometry_msgs/PoseStamped) and one JSON line per event on ``sim_status``
(ready, pass_end, turn with its closing error, field_done, failed).  The
physics is ``core.kinematic_model``; this node only moves messages.

Two clocks:

- ``sim.publish_clock: true`` (sim time): the simulator owns time.  It steps
  ``/clock`` by ``sim.rate`` and, at every control period of the planner
  (``stream.control_rate``, which a shared parameter file keeps equal), waits
  until it holds the setpoint stamped for that instant before integrating on
  (publishing ``odom`` first, for a planner that follows it), so the closed
  loop is deterministic and runs as fast as the two processes answer
  (``sim.real_time_factor`` can slow it).  The turn ends with the planner's
  ``completed`` event and its straight-ahead setpoint, whichever comes last,
  so a time-indexed and an odometry-indexed stream both work.  Run the
  planner with ``use_sim_time:=true``.
- ``false`` (wall time): a timer at ``sim.rate`` integrates the latest
  setpoints over the elapsed time of the node's clock.

Load the planner's parameter file too: the vehicle (``vehicle.*``) and the
control rate are declared here under the planner's names, so one file
describes one machine.
"""

from dataclasses import dataclass
import json
import math
import time

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import SetParametersResult
from rosgraph_msgs.msg import Clock as ClockMsg
from std_msgs.msg import Float64, String

from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import (
    Actuator, closing_error, crossing, curvature_from_wheels, SimState, step, wrap_angle)
from headland_turns.core.steering import Vehicle, WHEELS
from headland_turns.core.validation import require_positive
from headland_turns.entry import run_node
from headland_turns.parameters import declare_all

#: (name, default, description, (min, max) or None).  Lengths in m, angles in rad.
PARAMETERS = (
    ('vehicle.model', 'II', 'steering model: I (front axle) or II (all wheels); '
     "the planner's", None),
    ('vehicle.ltf', 0.65, 'reference point to front axle (LTF), m', (0.001, 50.0)),
    ('vehicle.ltr', 0.8, 'reference point to rear axle (LTR), m', (0.001, 50.0)),
    ('vehicle.btf', 1.65, 'front track width (BTF), m', (0.001, 20.0)),
    ('vehicle.btr', 0.8, 'rear track width (BTR), m', (0.001, 20.0)),
    ('stream.control_rate', 50.0, "the planner's setpoints per second, Hz: with "
     'sim.publish_clock the simulator waits for one per period', (1.0, 1000.0)),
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
    ('base_frame', 'base_link', 'child_frame_id of odom', None),
    ('disturbance.speed_scale', 1.0, 'the tractor drives at this times the commanded speed '
     '(load, slope, an operator\'s throttle)', (0.1, 3.0)),
    ('disturbance.slip', 0.0, 'fraction of the wheels\' curvature lost to sideways slip',
     (0.0, 0.5)),
    ('disturbance.start_offset', 0.0, 'lateral offset of the tractor from the pass end it '
     'reports, to the left, m', (-5.0, 5.0)),
)

_DECLARED = frozenset(name for name, *_ in PARAMETERS)
#: Parameters that may change while the simulator runs; they apply at once.
RUNTIME = ('actuator.time_constant', 'actuator.max_rate', 'sim.real_time_factor',
           'sim.setpoint_timeout')

LATCHED_EVENTS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
SETPOINTS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
POSES = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)

_WHEEL_TOPIC = {'fl': 'front_left', 'fr': 'front_right', 'rl': 'rear_left', 'rr': 'rear_right'}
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


def _period_ns(rate: float) -> int:
    # As rclpy's create_timer turns a period into nanoseconds.
    return int(float(1.0 / rate) * 1e9)


def settings_from(values: dict) -> SimSettings:
    """Validate parameter ``values`` (name -> value) into SimSettings, or raise ValueError."""
    v = values
    vehicle = Vehicle(v['vehicle.model'], v['vehicle.ltf'], v['vehicle.ltr'],
                      v['vehicle.btf'], v['vehicle.btr'])
    max_rate = float(v['actuator.max_rate'])
    frame_id = str(v['field.frame_id']).strip()
    if not frame_id:
        raise ValueError('field.frame_id must name the fixed frame (e.g. odom), got an '
                         'empty string')
    passes = v['field.passes']
    if isinstance(passes, bool) or not isinstance(passes, int) or passes < 1:
        raise ValueError(f'field.passes must be a whole number >= 1, got {passes!r}')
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
        start_offset=float(v['disturbance.start_offset']))


@dataclass
class _Turn:
    """One turn as the simulator drives it, from its pass end to the next pass."""

    number: int
    pass_end: Pose2D
    pass_end_ns: int
    asked_wall: float
    planned: dict | None = None
    start: tuple | None = None          # the next pass's start (x, y, yaw), world
    start_ns: int | None = None         # stamp of the stream's first setpoint
    started_ns: int | None = None       # the planner's time zero ('started' event)
    next_tick_ns: int | None = None     # the next control period's start (lockstep)
    setpoints: int = 0
    last_setpoint_ns: int | None = None  # when the last one was applied (the sim's clock)
    max_gap_ns: int = 0                  # longest time one setpoint was held
    last_zero: bool = False             # the last setpoint was the straight-ahead one
    completed: bool = False             # the planner said 'completed'
    stream_done: bool = False
    stream_end_odometer: float = 0.0
    missed: int = 0
    crossed: dict | None = None
    off_schedule: bool = False
    stream_end_error: object = None     # ClosingError when the planner's stream ended

    @property
    def origin_ns(self) -> int:
        """Return the planner's time zero of the stream, ns (its clock)."""
        return self.started_ns if self.started_ns is not None else self.start_ns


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


class FieldSim(Node):
    """Drive passes and, between them, the planner's turns with a kinematic tractor."""

    def __init__(self, **kwargs):
        super().__init__('field_sim', **kwargs)
        declare_all(self, PARAMETERS)
        self._cfg = settings_from(self._values())
        self.add_on_set_parameters_callback(self._on_set_parameters)
        cfg = self._cfg
        self._state = SimState(cfg.start.x, cfg.start.y, cfg.start.yaw)
        self._kappa = 0.0                     # of the actual wheel angles, 1/m
        self._command = (0.0, 0.0, 0.0, 0.0)  # wheel angles held, WHEELS order
        self._speed = cfg.speed
        self._t_ns = 0                        # simulated time (node clock in wall time)
        self._odometer = 0.0                  # m driven since the start
        self._pass = 1
        self._pass_end_at = cfg.pass_length   # odometer reading of the next pass end
        self._phase = 'connecting'            # pass, await_turn, turn, ..., done | failed
        self._turn = None
        self._results = []
        self._blocked_since = None            # wall time the lockstep started waiting
        self._clock_sent_wall = 0.0
        self._next_pose_ns = 0
        self._connect_since = time.monotonic()
        self._connect_logged = 0.0
        self._ready_at = None
        self._wall_start = None
        self._t0_ns = 0
        self._pace = None                     # (wall, sim ns) the real-time factor counts from
        self._last_step_ns = None
        self._buffers = {}
        self._consumed = 0

        self._odom_pub = self.create_publisher(Odometry, 'odom', POSES)
        self._pose_pub = self.create_publisher(PoseStamped, 'sim_pose', POSES)
        self._pass_end_pub = self.create_publisher(PoseStamped, 'pass_end', 10)
        self._status_pub = self.create_publisher(String, 'sim_status', LATCHED_EVENTS)
        self._clock_pub = (self.create_publisher(ClockMsg, '/clock', 10)
                           if cfg.publish_clock else None)
        self._wheel_subs = [
            self.create_subscription(Float64, f'steering/{_WHEEL_TOPIC[w]}',
                                     self._buffer(w), SETPOINTS)
            for w in cfg.vehicle.steered_wheels]
        self._ref_sub = self.create_subscription(TwistStamped, 'reference',
                                                 self._buffer('reference'), SETPOINTS)
        self._status_sub = self.create_subscription(String, 'turn_status', self._on_turn_status,
                                                    LATCHED_EVENTS)
        self._reset_buffers()
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        self._watchdog = self.create_timer(0.01, self._on_watchdog, clock=self._steady)
        self._kick = self.create_guard_condition(self._advance)
        self._step_timer = None
        self._settle_timer = None
        mode = 'sim time (publishing /clock)' if cfg.publish_clock else 'wall time'
        self.get_logger().info(
            f'model {cfg.vehicle.model}, {cfg.passes} passes of {cfg.pass_length:g} m at '
            f'{cfg.speed:g} m/s, {mode}, actuator {self._actuator_text()}; waiting for the '
            'planner')

    @property
    def results(self) -> list:
        """Return the per-turn results so far (dicts as published on sim_status)."""
        return list(self._results)

    # -- parameters -------------------------------------------------------

    def _values(self, overrides=()):
        values = {name: p.value for name, p in self._parameters.items()}
        values.update((p.name, p.value) for p in overrides)
        return values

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
        self._pace = None
        self.get_logger().info(f'actuator now {self._actuator_text()}')
        return SetParametersResult(successful=True)

    def _actuator_text(self):
        a = self._cfg.actuator
        parts = ([f'lag {a.time_constant:g} s'] if a.time_constant else []) + (
            [f'rate limit {a.max_rate:g} rad/s'] if a.max_rate is not None else [])
        return ', '.join(parts) or 'ideal'

    # -- the planner's stream and events ------------------------------------

    def _reset_buffers(self):
        self._buffers = {key: [] for key in self._cfg.vehicle.steered_wheels + ('reference',)}
        self._consumed = 0

    def _buffer(self, key):
        def store(msg):
            if self._phase in ('await_turn', 'turn'):
                self._buffers[key].append(msg)
                self._collect()
        return store

    def _collect(self):
        """Apply every setpoint whose wheel angles and reference have all arrived."""
        # One message per topic per setpoint, on topics that are not ordered
        # with each other: the i-th of each belong together.
        complete = min(len(b) for b in self._buffers.values())
        while self._consumed < complete:
            i = self._consumed
            self._consumed += 1
            angles = [0.0, 0.0, 0.0, 0.0]
            for w in self._cfg.vehicle.steered_wheels:
                angles[WHEELS.index(w)] = float(self._buffers[w][i].data)
            ref = self._buffers['reference'][i]
            self._on_setpoint(tuple(angles), float(ref.twist.linear.x),
                              float(ref.twist.angular.z), _stamp_ns(ref.header.stamp))

    def _on_setpoint(self, angles, speed, yaw_rate, stamp_ns):
        turn, cfg = self._turn, self._cfg
        if turn is None or turn.stream_done:
            return
        if turn.start_ns is None:
            if cfg.publish_clock and not (self._t_ns - 10**9 <= stamp_ns <= self._t_ns):
                self._fail(f'the first setpoint is stamped {stamp_ns * 1e-9:.3f} s but the '
                           f'simulated time is {self._t_ns * 1e-9:.3f} s: run the planner '
                           'with use_sim_time:=true')
                return
            turn.start_ns = stamp_ns
        elif cfg.publish_clock and stamp_ns != turn.next_tick_ns and not turn.off_schedule:
            turn.off_schedule = True
            self.get_logger().warning(
                f'setpoint stamped {stamp_ns * 1e-9:.4f} s, expected '
                f'{turn.next_tick_ns * 1e-9:.4f} s: is stream.control_rate the planner\'s?')
        turn.setpoints += 1
        if turn.last_setpoint_ns is not None:
            turn.max_gap_ns = max(turn.max_gap_ns, self._t_ns - turn.last_setpoint_ns)
        turn.last_setpoint_ns = self._t_ns
        turn.last_zero = yaw_rate == 0.0 and not any(angles)
        self._command, self._speed = angles, speed
        # The planner's timer fires at start + n period and skips missed periods (rcl).
        period = cfg.control_period_ns
        turn.next_tick_ns = turn.start_ns + ((stamp_ns - turn.start_ns) // period + 1) * period
        self._blocked_since = None
        self._maybe_begin_turn()
        self._kick.trigger()

    def _on_turn_status(self, msg):
        turn = self._turn
        if self._phase not in ('await_turn', 'turn') or turn is None:
            return
        try:
            event = json.loads(msg.data)
        except ValueError:
            return
        kind = event.get('event')
        if kind == 'rejected' and self._phase == 'await_turn':
            self._fail(f'the planner rejected pass end {turn.number}: {event.get("reason")}')
        elif kind == 'planned' and turn.planned is None:
            turn.planned = event
            ex, ey, eh = event['end_pose']
            x, y, yaw = turn.pass_end.apply(ex, ey, eh)
            turn.start = (float(x), float(y), float(yaw))
            self._maybe_begin_turn()
            self._kick.trigger()
        elif turn.planned is None or event.get('turn_number') != turn.planned['turn_number']:
            return
        elif kind == 'started':
            # The planner's own time zero: on the wall clock its first setpoint's
            # stamp is a few microseconds later.
            stamp = event['start_stamp']
            turn.started_ns = stamp['sec'] * 10**9 + stamp['nanosec']
        elif kind == 'completed':
            turn.completed = True
            if not self._cfg.publish_clock:
                self._end_stream(turn)
            self._kick.trigger()
        elif kind in ('aborted', 'replaced'):
            self._fail(f'the planner {kind} turn {turn.number}: '
                       f'{event.get("reason", "a new pass end")}')

    def _maybe_begin_turn(self):
        turn = self._turn
        if self._phase == 'await_turn' and turn.planned and turn.start_ns is not None:
            self._phase = 'turn'

    def _end_stream(self, turn):
        """Take over from the planner: wheels straight, the pass speed."""
        if not turn.stream_done:
            turn.stream_done = True
            turn.stream_end_odometer = self._odometer
            if turn.start is not None:
                s = self._state
                turn.stream_end_error = closing_error(turn.start, s.x, s.y, s.yaw)
            self._command = (0.0, 0.0, 0.0, 0.0)
            self._speed = self._cfg.speed

    # -- getting going ------------------------------------------------------

    def _on_watchdog(self):
        if self._phase == 'connecting':
            self._try_connect()
        elif self._phase == 'await_turn':
            if time.monotonic() - self._turn.asked_wall > TURN_START_TIMEOUT:
                self._fail(f'the planner did not answer pass end {self._turn.number} within '
                           f'{TURN_START_TIMEOUT:g} s: is it running in this namespace'
                           + (' with use_sim_time:=true?' if self._cfg.publish_clock else '?'))
        elif self._cfg.publish_clock and self._phase in ('pass', 'turn'):
            self._check_blocked()
            if self._cfg.real_time_factor > 0.0:
                self._advance()

    def _try_connect(self):
        missing = []
        if self._pass_end_pub.get_subscription_count() == 0:
            missing.append('a pass_end subscriber')
        for sub in self._wheel_subs + [self._ref_sub, self._status_sub]:
            if sub.get_publisher_count() == 0:
                missing.append(sub.topic_name)
        if self._clock_pub is not None and not self._clock_follower():
            missing.append(f'a /clock subscriber in {self.get_namespace()} (the planner with '
                           'use_sim_time:=true)')
        if self._cfg.wait_for_observer and self._pose_pub.get_subscription_count() == 0:
            missing.append('a sim_pose subscriber (sim.wait_for_observer is true)')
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

    def _clock_follower(self) -> bool:
        # /clock is global: a sim-time node elsewhere does not mean our planner follows it.
        ns = self.get_namespace()
        others = [info for info in self.get_subscriptions_info_by_topic('/clock')
                  if info.node_namespace == ns and info.node_name != self.get_name()]
        return bool(others) and self._clock_pub.get_subscription_count() > 0

    def _start(self):
        cfg = self._cfg
        self._phase = 'pass'
        self._wall_start = time.monotonic()
        self._status('ready', model=cfg.vehicle.model, passes=cfg.passes,
                     pass_length=cfg.pass_length, speed=cfg.speed,
                     clock='sim' if cfg.publish_clock else 'wall',
                     actuator={'time_constant': cfg.actuator.time_constant,
                               'max_rate': cfg.actuator.max_rate},
                     disturbance={'speed_scale': cfg.speed_scale, 'slip': cfg.slip,
                                  'start_offset': cfg.start_offset},
                     control_rate=1e9 / cfg.control_period_ns, rate=1e9 / cfg.step_ns)
        self.get_logger().info('planner found: driving pass 1')
        if cfg.publish_clock:
            self._publish_clock()
            self._publish_pose(force=True)
            self._kick.trigger()
        else:
            self._t_ns = self._last_step_ns = self._t0_ns = self.get_clock().now().nanoseconds
            self._publish_pose(force=True)
            self._step_timer = self.create_timer(cfg.step_ns * 1e-9, self._on_wall_step)

    # -- stepping in lockstep (sim time) ----------------------------------------

    def _blocked(self) -> bool:
        """Tell whether the lockstep must wait for the planner before integrating on."""
        turn = self._turn
        if self._phase == 'await_turn':
            return True
        if self._phase != 'turn' or turn.stream_done or self._t_ns < turn.next_tick_ns:
            return False
        # At a control period's start: wait for its setpoint, unless the planner
        # has finished (its 'completed' and its straight-ahead setpoint, both).
        return not (turn.completed and turn.last_zero)

    def _check_blocked(self):
        if not self._blocked():
            self._blocked_since = None
            return
        now = time.monotonic()
        if self._blocked_since is None:
            self._blocked_since = now
            return
        if now - self._clock_sent_wall > 0.25:
            self._publish_clock()   # /clock is best effort at the planner: say it again
        if now - self._blocked_since > self._cfg.setpoint_timeout:
            turn = self._turn
            turn.missed += 1
            self.get_logger().warning(
                f'no setpoint for {turn.next_tick_ns * 1e-9:.3f} s within '
                f'{self._cfg.setpoint_timeout:g} s: holding the last one')
            turn.next_tick_ns += self._cfg.control_period_ns
            self._blocked_since = None
            self._kick.trigger()

    def _advance(self):
        """Integrate in lockstep until a setpoint is due (sim time only)."""
        cfg = self._cfg
        if not cfg.publish_clock:
            return
        if cfg.real_time_factor > 0.0:
            now = time.monotonic()
            if self._pace is None or self._blocked():
                self._pace = (now, self._t_ns)
            allowed = self._pace[1] + (now - self._pace[0]) * cfg.real_time_factor * 1e9
            while (self._phase in ('pass', 'turn') and not self._blocked()
                   and self._t_ns < allowed):
                self._step_lockstep()
            return
        for _ in range(BATCH):
            if self._phase not in ('pass', 'turn') or self._blocked():
                return
            self._step_lockstep()
        self._kick.trigger()

    def _step_lockstep(self):
        cfg, turn = self._cfg, self._turn
        dt_ns = cfg.step_ns
        if self._phase == 'turn':
            if self._t_ns >= turn.next_tick_ns:
                self._end_stream(turn)   # not blocked here: the planner has finished
            while turn.next_tick_ns <= self._t_ns:
                # Steps keep ending on control periods, whenever the events came.
                turn.next_tick_ns += cfg.control_period_ns
            dt_ns = min(dt_ns, turn.next_tick_ns - self._t_ns)
        dt_ns = min(dt_ns, self._ns_to_pass_end())
        self._integrate(dt_ns)
        if self._phase == 'turn' and self._t_ns == turn.next_tick_ns:
            # Odometry for this instant before the clock that fires the planner.
            self._publish_pose(force=True)
        self._publish_clock()
        self._after_step()

    # -- stepping on the wall clock -----------------------------------------------

    def _on_wall_step(self):
        if self._phase not in ('pass', 'await_turn', 'turn'):
            return
        now = self.get_clock().now().nanoseconds
        dt_ns = max(0, min(now - self._last_step_ns, 10 * self._cfg.step_ns))
        self._last_step_ns = now
        while dt_ns > 0 and self._phase in ('pass', 'await_turn', 'turn'):
            part = min(dt_ns, self._ns_to_pass_end())
            self._integrate(part)
            dt_ns -= part
            self._after_step()
        self._t_ns = now

    # -- both ---------------------------------------------------------------------

    def _ns_to_pass_end(self) -> int:
        """Return the time to the pass end at the present speed, ns (large if not due)."""
        if self._phase != 'pass':
            return 10**15
        remaining = self._pass_end_at - self._odometer
        return max(1, round(remaining / self._actual_speed() * 1e9)) if remaining > 0.0 else 0

    def _actual_speed(self):
        """Return the speed the tractor really drives: the commanded one, disturbed."""
        return self._speed * self._cfg.speed_scale

    def _integrate(self, dt_ns):
        cfg = self._cfg
        before, t0 = self._state, self._t_ns
        dt = dt_ns * 1e-9
        v = self._actual_speed()
        self._state = step(cfg.vehicle, cfg.actuator, before, self._command, v, dt, cfg.slip)
        self._kappa = (1.0 - cfg.slip) * curvature_from_wheels(cfg.vehicle, self._state.angles)
        self._odometer += v * dt
        self._t_ns = t0 + dt_ns
        turn = self._turn
        if turn is not None and turn.start is not None and turn.crossed is None:
            hit = crossing(turn.start, before, self._state)
            if hit is not None:
                f, error = hit
                turn.crossed = {'lateral': error.lateral, 'heading': error.heading,
                                'time_ns': t0 + f * dt_ns,
                                'odometer': self._odometer - (1.0 - f) * v * dt}

    def _after_step(self):
        self._publish_pose()
        turn = self._turn
        if self._phase == 'pass' and self._odometer >= self._pass_end_at - 1e-9:
            self._odometer = max(self._odometer, self._pass_end_at)
            self._on_pass_end()
        elif self._phase != 'turn' or not turn.stream_done:
            return
        elif turn.crossed is not None:
            self._finish_turn()
        elif self._odometer > turn.stream_end_odometer + max(self._cfg.pass_length, 10.0):
            miss = turn.stream_end_error
            self._fail(f'turn {turn.number} never reached the start line of the next pass',
                       miss={'along': miss.along, 'lateral': miss.lateral,
                             'heading': miss.heading} if miss else None,
                       turn_number=turn.number, turn=turn.planned['turn'],
                       side=turn.planned['side'], width=abs(turn.planned['end_pose'][1]),
                       duration=turn.planned['duration'], pass_end=[
                           turn.pass_end.x, turn.pass_end.y, wrap_angle(turn.pass_end.yaw)],
                       next_pass_start=[turn.start[0], turn.start[1],
                                        wrap_angle(turn.start[2])] if turn.start else None)

    # -- pass ends and turns ---------------------------------------------

    def _on_pass_end(self):
        cfg, s = self._cfg, self._state
        self._status('pass_end', pass_number=self._pass, pose=[s.x, s.y, wrap_angle(s.yaw)],
                     time=(self._t_ns - self._t0_ns) * 1e-9)
        self._publish_pose(force=True)
        if self._pass >= cfg.passes:
            self._done()
            return
        self._command = (0.0, 0.0, 0.0, 0.0)
        self._reset_buffers()
        self._turn = _Turn(number=self._pass, pass_end=Pose2D(s.x, s.y, s.yaw),
                           pass_end_ns=self._t_ns, asked_wall=time.monotonic())
        self._phase = 'await_turn'
        msg = _pose_message(cfg.frame_id, self._t_ns, s)
        if cfg.start_offset:
            # The tractor is not quite where the pass end it reports says.
            self._state = SimState(s.x - cfg.start_offset * math.sin(s.yaw),
                                   s.y + cfg.start_offset * math.cos(s.yaw), s.yaw, s.angles)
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
            self._turn.asked_wall = time.monotonic()
            self._pass_end_pub.publish(msg)

        self._settle_timer = self.create_timer(CLOCK_SETTLE, ask, clock=self._steady)

    def _finish_turn(self):
        turn, cfg = self._turn, self._cfg
        planned, crossed = turn.planned, turn.crossed
        result = {
            'turn_number': turn.number,
            'turn': planned['turn'],
            'side': planned['side'],
            'width': abs(planned['end_pose'][1]),
            'length': planned['length'],
            'duration': planned['duration'],
            'lateral_error': crossed['lateral'],
            'heading_error': crossed['heading'],
            'time_error': (crossed['time_ns'] - turn.origin_ns) * 1e-9 - planned['duration'],
            'start_offset': (turn.pass_end_ns - turn.origin_ns) * 1e-9,
            'setpoints': turn.setpoints,
            'missed_setpoints': turn.missed,
            'max_setpoint_gap': turn.max_gap_ns * 1e-9,
            'pass_end': [turn.pass_end.x, turn.pass_end.y, wrap_angle(turn.pass_end.yaw)],
            'next_pass_start': [turn.start[0], turn.start[1], wrap_angle(turn.start[2])],
        }
        self._results.append(result)
        self._status('turn', **result)
        self.get_logger().info(
            f'turn {turn.number}: {planned["turn"]} to the {planned["side"]}, closing error '
            f'{crossed["lateral"] * 1e3:+.3f} mm, {math.degrees(crossed["heading"]):+.5f} deg')
        self._pass += 1
        self._pass_end_at = crossed['odometer'] + cfg.pass_length
        self._turn = None
        self._phase = 'pass'

    def _done(self):
        self._phase = 'done'
        worst_lat = max((abs(r['lateral_error']) for r in self._results), default=0.0)
        worst_head = max((abs(r['heading_error']) for r in self._results), default=0.0)
        self._status('field_done', passes=self._pass, turns=len(self._results),
                     worst_lateral_error=worst_lat, worst_heading_error=worst_head,
                     sim_time=(self._t_ns - self._t0_ns) * 1e-9,
                     wall_time=time.monotonic() - self._wall_start)
        self.get_logger().info(
            f'field done: {len(self._results)} turns, worst closing error {worst_lat:.6f} m, '
            f'{math.degrees(worst_head):.5f} deg')
        if self._step_timer is not None:
            self._step_timer.cancel()

    def _fail(self, reason, **fields):
        if self._phase in ('failed', 'done'):
            return
        self._phase = 'failed'
        self.get_logger().error(reason)
        self._status('failed', reason=reason, **fields)
        if self._step_timer is not None:
            self._step_timer.cancel()

    # -- output -----------------------------------------------------------

    def _status(self, event, **fields):
        self._status_pub.publish(String(data=json.dumps(dict(event=event, **fields),
                                                        sort_keys=True)))

    def _publish_clock(self):
        if self._clock_pub is not None:
            self._clock_pub.publish(_time_msg(self._t_ns))
            self._clock_sent_wall = time.monotonic()

    def _publish_pose(self, force=False):
        if not force and self._t_ns < self._next_pose_ns:
            return
        period = self._cfg.publish_period_ns
        self._next_pose_ns = (self._t_ns // period + 1) * period
        cfg = self._cfg
        pose = _pose_message(cfg.frame_id, self._t_ns, self._state)
        odom = Odometry()
        odom.header = pose.header
        odom.child_frame_id = cfg.base_frame
        odom.pose.pose = pose.pose
        odom.twist.twist.linear.x = self._actual_speed()
        odom.twist.twist.angular.z = self._actual_speed() * self._kappa
        self._odom_pub.publish(odom)
        self._pose_pub.publish(pose)


def main(args=None):
    """Run the simulator until Ctrl-C or shutdown; exit 2 on invalid parameters."""
    run_node(FieldSim, 'field_sim', args)


if __name__ == '__main__':
    main()
