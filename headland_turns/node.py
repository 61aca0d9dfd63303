"""
The planner node: pass-end poses in, the turn and its steering setpoints out.

A thin adapter around ``headland_turns.core``: it turns parameters into a
vehicle and a turn request, a ``pass_end`` pose into a planned turn, and the
planned turn into messages.  Every topic name is relative, so a namespace and
remapping work.  See the README for the interface.
"""

from dataclasses import dataclass, field
import math

import rclpy
import rclpy.time
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import SetParametersResult
from std_msgs.msg import Float64, Float64MultiArray, Header, String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from headland_turns import messages
from headland_turns.entry import run_node
from headland_turns.core.frames import Pose2D, yaw_from_quaternion
from headland_turns.core.plan import plan_turn
from headland_turns.core.steering import WHEELS, wheel_angles, wheel_rates
from headland_turns.core.tracking import (
    commanded_curvature, feedforward, GripEstimate, lag_compensated, project, update_grip)
from headland_turns.parameters import declare_all, request, Settings, settings_from

#: Latched: RViz and late subscribers get the latest turn.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
STREAM = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
EVENTS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)


#: Progress may advance at most this far between two setpoints, m: far more
#: than a tractor drives in one control period, far less than the distance
#: along the path between the two halves of a tight Omega loop.
SEARCH_WINDOW = 2.0
#: Progress this close to the end completes an odometry-indexed turn, m.
END_TOLERANCE = 1e-3
#: Below this measured speed, m/s, yaw rate / speed says nothing about the grip.
MIN_GRIP_SPEED = 0.1


@dataclass
class _ActiveTurn:
    """A turn being streamed: what was planned, where, and when it started (node clock)."""

    turn: object
    settings: Settings
    frame_id: str
    start_ns: int
    number: int
    pass_end: Pose2D
    s: float = 0.0
    kappa: float = 0.0          # the path curvature last commanded, 1/m
    grip: GripEstimate = field(default_factory=GripEstimate)
    kappa_wheels: float = 0.0   # the wheels' curvature last commanded, 1/m


class PlannerNode(Node):
    """Plan a headland turn at each pass end and stream its wheel steering setpoints."""

    def __init__(self, **kwargs):
        super().__init__('headland_planner', **kwargs)
        declare_all(self)
        self._settings = settings_from(self._values())
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._active = None
        self._timer = None
        self._turns = 0
        self._last_pass_end_ns = None
        self._last_event = 'idle'
        self._next_side = 'left'

        self._path_pub = self._publisher(Path, 'turn_path', LATCHED)
        self._marker_pub = self._publisher(MarkerArray, 'turn_markers', LATCHED)
        self._traj_pub = self._publisher(JointTrajectory, 'steering/trajectory', LATCHED)
        self._wheel_pubs = {w: self._publisher(Float64, f'steering/{_WHEEL_TOPIC[w]}', STREAM)
                            for w in self._settings.vehicle.steered_wheels}
        self._cmd_pub = self._publisher(Float64MultiArray, 'steering/commands', STREAM)
        self._ref_pub = self._publisher(TwistStamped, 'reference', STREAM)
        self._status_pub = self._publisher(String, 'turn_status', EVENTS)
        self._diag_pub = self._publisher(DiagnosticArray, '/diagnostics', STREAM)
        self._ack_pub = None
        if messages.AckermannDriveStamped is not None:
            self._ack_pub = self._publisher(messages.AckermannDriveStamped, 'ackermann_cmd',
                                            STREAM)
        else:
            self.get_logger().info('ackermann_msgs is not installed: ackermann_cmd is not '
                                   'published (the other topics are)')
        self.create_subscription(PoseStamped, 'pass_end', self._on_pass_end, 10)
        self._odom = None
        self.create_subscription(Odometry, 'odom', self._on_odom, 10)
        self.create_timer(1.0, self._publish_diagnostics)
        self.get_logger().info(
            f'ready: model {self._settings.vehicle.model}, {self._settings.kind} turns of '
            f'{self._settings.width:g} m at {self._settings.speed:g} m/s, '
            f'{self._settings.control_rate:g} Hz')

    def _publisher(self, msg_type, topic, qos):
        # Every publisher here is reliable, and the latched ones transient-local:
        # no subscriber QoS can be incompatible with them, so the default QoS
        # event handlers could never fire.  Without them the executor has far
        # fewer entities to walk at every wake-up (3 % of a core at 100 Hz).
        quiet = PublisherEventCallbacks(use_default_callbacks=False)
        return self.create_publisher(msg_type, topic, qos, event_callbacks=quiet)

    # -- parameters -------------------------------------------------------

    def _values(self, overrides=()):
        values = {name: p.value for name, p in self._parameters.items()}
        values.update((p.name, p.value) for p in overrides)
        return values

    def _on_set_parameters(self, params):
        try:
            settings = settings_from(self._values(params))
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        if set(settings.vehicle.steered_wheels) != set(self._wheel_pubs):
            return SetParametersResult(
                successful=False,
                reason='vehicle.model cannot change at run time (it sets which steering '
                       'topics exist); restart the node with the new model')
        self._settings = settings
        self.get_logger().info('parameters changed; they apply from the next turn')
        return SetParametersResult(successful=True)

    # -- pass ends --------------------------------------------------------

    def _on_pass_end(self, msg: PoseStamped):
        now_ns = self.get_clock().now().nanoseconds
        try:
            turn, pass_end, settings = self._plan(msg, now_ns)
        except ValueError as exc:
            self._reject(str(exc), msg.header.frame_id)
            return
        self._last_pass_end_ns = now_ns
        replaced = self._active
        self._turns += 1
        header = msg.header
        if header.stamp.sec == 0 and header.stamp.nanosec == 0:
            header.stamp = self.get_clock().now().to_msg()
        # The path first (what planners and RViz wait for), then the stream;
        # markers and the whole-turn trajectory can follow the first setpoint.
        spacing = settings.path_spacing
        self._path_pub.publish(messages.path_message(turn, pass_end, header, spacing))
        self._event_planned(turn, header.frame_id)
        if replaced is not None:
            self.get_logger().info(f'turn {replaced.number} replaced by turn {self._turns} '
                                   'after a new pass end')
            self._event('replaced', turn_number=replaced.number, by=self._turns)
        self._start(turn, settings, header.frame_id, now_ns, pass_end)
        self._marker_pub.publish(messages.marker_array(turn, pass_end, header, spacing))
        # Stamped with the stream's start, so a joint_trajectory_controller
        # and the streamed setpoints agree on when the turn began.
        start = Header(stamp=rclpy.time.Time(nanoseconds=now_ns).to_msg())
        self._publish_trajectory(turn, settings, start)

    def _plan(self, msg, now_ns):
        """Validate a pass-end message and plan its turn; ValueError says what was wrong."""
        s = self._settings
        if now_ns == 0:
            raise ValueError('the node clock has not started (use_sim_time is on and no /clock '
                             'has arrived yet); a turn needs a clock to stream against')
        interval = s.min_interval * 1e9
        # A negative gap means the clock jumped back (a simulation reset): accept.
        if (self._last_pass_end_ns is not None
                and 0 <= now_ns - self._last_pass_end_ns < interval):
            gap = (now_ns - self._last_pass_end_ns) * 1e-9
            raise ValueError(f'pass_end came {gap:.3f} s after the last accepted one; at most '
                             f'one per {s.min_interval:g} s (parameter pass_end.min_interval)')
        if not msg.header.frame_id.strip():
            raise ValueError('pass_end has an empty header.frame_id; give the fixed frame '
                             '(map or odom) the pose is in')
        p, q = msg.pose.position, msg.pose.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w, s.level_tolerance)
        pass_end = Pose2D(p.x, p.y, yaw)
        if not math.isfinite(p.z):
            raise ValueError(f'pose z must be finite, got {p.z!r}')
        side = s.side if s.side != 'alternate' else self._next_side
        turn = plan_turn(request(s, side))
        if s.follow:
            # Refuse to start blind: the machine must be seen, and on the path.
            x, y, yaw, _, _ = self._odom_pose(msg.header.frame_id, now_ns, s)
            lx, ly, lh = pass_end.to_local(x, y, yaw)
            start = project(turn, float(lx), float(ly), float(lh), 0.0, SEARCH_WINDOW)
            if start.distance > s.max_offset:
                raise ValueError(f'odometry puts the machine {start.distance:.3f} m from the '
                                 f'turn\'s start, over follow.max_offset {s.max_offset:g} m')
        if s.side == 'alternate':
            self._next_side = 'right' if side == 'left' else 'left'
        return turn, pass_end, s

    def _reject(self, reason, frame_id):
        self.get_logger().warning(f'pass_end rejected: {reason}', throttle_duration_sec=1.0)
        self._event('rejected', reason=reason, frame_id=frame_id)

    # -- publishing -------------------------------------------------------

    def _publish_trajectory(self, turn, s, header):
        smp = turn.sample(1.0 / s.control_rate)
        angles, rates = self._wheel_columns(s, smp.kappa, smp.dkappa_ds * turn.speed)
        traj_header = Header(stamp=header.stamp, frame_id=s.base_frame)
        self._traj_pub.publish(messages.joint_trajectory(s.joint_names, smp.t, angles, rates,
                                                         traj_header))

    def _event_planned(self, turn, frame_id):
        x, y, h = turn.end_pose
        self._event('planned', turn_number=self._turns, turn=turn.kind, frame_id=frame_id,
                    length=turn.length, duration=turn.duration,
                    side='left' if y > 0 else 'right', end_pose=[x, y, h],
                    params=turn.info.as_dict())

    def _wheel_columns(self, s, kappa, dkappa_dt):
        """Angles and rates of the steered wheels, in joint_names order."""
        idx = [WHEELS.index(w) for w in s.vehicle.steered_wheels]
        return (wheel_angles(s.vehicle, kappa)[:, idx],
                wheel_rates(s.vehicle, kappa, dkappa_dt)[:, idx])

    def _start(self, turn, settings, frame_id, now_ns, pass_end):
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._active = _ActiveTurn(turn, settings, frame_id, now_ns, self._turns, pass_end,
                                   grip=GripEstimate(settings.grip_distance))
        self._timer = self.create_timer(1.0 / settings.control_rate, self._tick)
        self._event('started', turn_number=self._turns, start_time=now_ns * 1e-9,
                    start_stamp={'sec': now_ns // 10**9, 'nanosec': now_ns % 10**9})
        self._tick()

    def _tick(self):
        active = self._active
        if active is None:
            return
        now = self.get_clock().now()
        header = Header(stamp=now.to_msg(), frame_id=active.settings.base_frame)
        if active.settings.follow:
            self._tick_odometry(active, now.nanoseconds, header)
            return
        if now.nanoseconds < active.start_ns:
            self._abort(active, header, 'the clock jumped back before the turn\'s start')
            return
        t = (now.nanoseconds - active.start_ns) * 1e-9
        turn, s = active.turn, active.settings
        if t >= turn.duration:
            self._complete(active, header)
            return
        smp = turn.at_t([t])
        self._publish_setpoint(s, header, float(smp.kappa[0]),
                               float(smp.dkappa_ds[0]) * turn.speed)

    def _tick_odometry(self, active, now_ns, header):
        """Stream the setpoint for where odometry says the machine is."""
        turn, s = active.turn, active.settings
        try:
            x, y, yaw, v, yaw_rate = self._odom_pose(active.frame_id, now_ns, s)
        except ValueError as exc:
            self._abort(active, header, str(exc))
            return
        lx, ly, lh = active.pass_end.to_local(x, y, yaw)
        prog = project(turn, float(lx), float(ly), float(lh), active.s, SEARCH_WINDOW)
        if prog.distance > s.max_offset:
            self._abort(active, header, f'the machine is {prog.distance:.3f} m from the path, '
                                        f'over follow.max_offset {s.max_offset:g} m')
            return
        if s.estimate_grip and v > MIN_GRIP_SPEED:
            # What the machine drove since the last tick, against the wheels'
            # curvature then (the lag inverted, the wheels are where commanded).
            active.grip = update_grip(active.grip, yaw_rate / v, active.kappa_wheels,
                                      prog.s - active.s)
        active.s = prog.s
        if prog.s >= turn.length - END_TOLERANCE:
            self._complete(active, header)
            return
        v = max(v, 0.0)
        # Preview the plan by where the machine will be while this setpoint
        # acts: the odometry's age and half a control period (the setpoint is
        # held until the next one).  The actuator's lag is inverted at the wheels.
        lead = self._odom_age(now_ns) + 0.5 / s.control_rate
        kappa_ff, dkappa_ff = feedforward(turn, prog.s, v * lead)
        # A machine with grip g drives g times the wheels' curvature: steer
        # the wheels to kappa / g, which their own limit caps at g * kappa_max.
        grip = active.grip.value
        active.kappa = commanded_curvature(prog, s.gains, s.kappa_max * grip, kappa_ff)
        active.kappa_wheels = active.kappa / grip
        self._publish_setpoint(s, header, active.kappa, dkappa_ff * v, grip=grip)

    def _complete(self, active, header):
        self._publish_setpoint(active.settings, header, 0.0, 0.0)
        self._timer.cancel()
        self._active = None
        grip = {'grip': active.grip.value} if active.settings.estimate_grip else {}
        self._event('completed', turn_number=active.number, duration=active.turn.duration,
                    **grip)

    def _abort(self, active, header, reason):
        """Command a stop, holding the last steering angles, and say why."""
        self._publish_setpoint(active.settings, header, active.kappa, 0.0, speed=0.0,
                               grip=active.grip.value)
        self._timer.cancel()
        self._active = None
        self.get_logger().error(f'turn {active.number} aborted: {reason}')
        self._event('aborted', turn_number=active.number, reason=reason, progress=active.s)

    # -- odometry ---------------------------------------------------------

    def _on_odom(self, msg: Odometry):
        self._odom = (msg, self.get_clock().now().nanoseconds)

    def _odom_age(self, now_ns):
        msg, received_ns = self._odom
        stamp_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        return max(0.0, (now_ns - (stamp_ns or received_ns)) * 1e-9)

    def _odom_pose(self, frame_id, now_ns, s):
        """Return (x, y, yaw, speed, yaw rate) from fresh odometry, or raise ValueError."""
        if self._odom is None:
            raise ValueError('no odometry received on odom (follow.odometry is on)')
        msg, received_ns = self._odom
        stamp_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
        age = (now_ns - (stamp_ns or received_ns)) * 1e-9
        if abs(age) > s.odom_timeout:
            raise ValueError(f'odometry is {age:.3f} s old, over follow.odom_timeout '
                             f'{s.odom_timeout:g} s')
        if msg.header.frame_id != frame_id:
            raise ValueError(f'odometry is in frame {msg.header.frame_id!r}, the turn in '
                             f'{frame_id!r}; they must be the same fixed frame')
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w, s.level_tolerance)
        speed, yaw_rate = msg.twist.twist.linear.x, msg.twist.twist.angular.z
        if not all(math.isfinite(c) for c in (p.x, p.y, speed, yaw_rate)):
            raise ValueError('odometry position, speed and yaw rate must be finite')
        return p.x, p.y, yaw, speed, yaw_rate

    def _publish_setpoint(self, s, header, kappa, dkappa_dt, speed=None, grip=1.0):
        """Publish the setpoint for path curvature ``kappa``; wheels steer to kappa / grip."""
        speed = s.speed if speed is None else speed
        kappa_wheels, dkappa_wheels = kappa / grip, dkappa_dt / grip
        angles, rates = self._wheel_columns(s, [kappa_wheels], [dkappa_wheels])
        # The wheels get what their lagging actuators need to be at the plan;
        # reference stays the motion wanted of the body.
        commands = lag_compensated(angles[0], rates[0], s.steering_lag, s.limits.max_angle)
        for wheel, value in zip(s.vehicle.steered_wheels, commands):
            self._wheel_pubs[wheel].publish(messages.float64(value))
        self._cmd_pub.publish(messages.commands(commands))
        self._ref_pub.publish(messages.reference(header, speed, kappa))
        if self._ack_pub is not None:
            # The bicycle-model angle at the front axle's centre.
            a, k = s.vehicle.ltf, kappa_wheels
            steer_rate = a * dkappa_wheels / (1.0 + (a * k) ** 2)
            steer = float(lag_compensated(math.atan(a * k), steer_rate, s.steering_lag,
                                          s.limits.max_angle))
            self._ack_pub.publish(messages.ackermann(header, steer, steer_rate, speed))

    def _event(self, event, **fields):
        self._last_event = event
        self._status_pub.publish(messages.status(event, **fields))

    def _publish_diagnostics(self):
        st = DiagnosticStatus(name='headland_turns: planner', hardware_id=self.get_name())
        streaming = self._active is not None
        st.level = DiagnosticStatus.WARN if self._last_event == 'rejected' else DiagnosticStatus.OK
        st.message = 'streaming a turn' if streaming else f'idle (last event: {self._last_event})'
        st.values = [KeyValue(key='turns', value=str(self._turns)),
                     KeyValue(key='streaming', value=str(streaming).lower()),
                     KeyValue(key='last_event', value=self._last_event)]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(msg)


_WHEEL_TOPIC = {'fl': 'front_left', 'fr': 'front_right', 'rl': 'rear_left', 'rr': 'rear_right'}


def main(args=None):
    """Run the planner until Ctrl-C or shutdown; exit 2 on invalid parameters."""
    run_node(PlannerNode, 'planner', args)


if __name__ == '__main__':
    main()
