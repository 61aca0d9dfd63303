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
The planner node: pass-end poses in, the turn and its steering setpoints out.

A thin adapter around ``headland_turns.core``: it turns parameters into a
vehicle and a turn request, a ``pass_end`` pose into a planned turn, and the
planned turn into messages.  Every topic name is relative, so a namespace and
remapping work.  See the README for the interface.

An aborted turn holds its stop: the core's follower answers every control
tick with zero speed and the steering held, and the node streams it until
the next accepted pass end or a call of the ``reset`` service (std_srvs/
Trigger), after which it is idle, streaming nothing, as before any turn.
While it holds, ``/diagnostics`` says ERROR with the abort's reason.
"""

from dataclasses import dataclass, field, replace
import math
import os

import numpy as np
from rclpy.clock import ROSClock
from rclpy.node import Node
from rclpy.qos import qos_check_compatible, QoSCompatibility
from rclpy.serialization import serialize_message

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PolygonStamped, PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from nav_msgs.srv import GetPlan
from rcl_interfaces.msg import SetParametersResult
from std_msgs.msg import Float64, Float64MultiArray, Header, String
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from headland_turns.ros import interface, messages
from headland_turns.ros.entry import run_node
from headland_turns.core import solvers
from headland_turns.core.config import (
    follow_options, PLANNER_NODE, request, Settings, settings_from)
from headland_turns.core.follow import (
    ABORTED, COMPLETED, Follower, OdometrySample, Setpoint, start as start_following,
    STREAMING)
from headland_turns.core.frames import Pose2D, yaw_from_quaternion
from headland_turns.core.plan import plan_turn
from headland_turns.core.pose_turn import plan_between
from headland_turns.core.steering import steered_wheel_columns
from headland_turns.ros.parameters import current_values, declare_all


#: Let a woken thread run first (Linux; elsewhere a no-op).
_yield_cpu = getattr(os, 'sched_yield', lambda: None)

#: The timer's period while no turn streams (diagnostics once a second), s.
IDLE_PERIOD = 1.0
#: The frames whose turn markers are serialized before a pass end comes:
#: REP-105's fixed frames, which pass ends are in.
PREPARED_FRAMES = ('map', 'odom')


@dataclass
class _Planned:
    """A turn planned ahead of its pass end, and its path's samples in the turn frame."""

    turn: object
    samples: object
    trajectory: bytes | None = None  # serialized at its first pass end
    markers: dict = field(default_factory=dict)  # {frame_id: messages.PlacedMarkers}


@dataclass
class _ActiveTurn:
    """A turn being streamed, or its stop held: its number, settings, the core's follower."""

    settings: Settings
    number: int
    follower: Follower
    miss_said: bool = False  # turn_status has said the follower expects to miss


class PlannerNode(Node):
    """Plan a headland turn at each pass end and stream its wheel steering setpoints."""

    def __init__(self, **kwargs):
        super().__init__(PLANNER_NODE, **kwargs)
        solvers.load()   # here, not in the first pass end's callback
        declare_all(self)
        self._settings = settings_from(self._values())
        self._ahead = (None, {})  # (settings, {side: _Planned}): turns planned ahead
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self._active = None
        self._last_second_ns = None  # when the once-a-second work last ran, ns
        self._turns = 0
        self._last_pass_end_ns = None
        self._last_event = 'idle'
        self._released = None     # the turn whose held stop reset released last
        self._next_side = 'left'
        self._next_start = None   # (frame_id, Pose2D) of next_pass_start, for one pass end
        self._boundary = None     # (frame_id, shapely Polygon) of the last field_boundary

        self._path_pub = self._publisher(Path, interface.TURN_PATH, interface.LATCHED)
        self._marker_pub = self._publisher(MarkerArray, interface.TURN_MARKERS, interface.LATCHED)
        self._traj_pub = self._publisher(JointTrajectory, interface.TRAJECTORY, interface.LATCHED)
        self._wheel_pubs = {
            w: self._publisher(Float64, interface.WHEEL_TOPICS[w], interface.STREAM)
            for w in self._settings.vehicle.steered_wheels}
        self._cmd_pub = self._publisher(Float64MultiArray, interface.COMMANDS, interface.STREAM)
        self._ref_pub = self._publisher(TwistStamped, interface.REFERENCE, interface.STREAM)
        self._status_pub = self._publisher(String, interface.TURN_STATUS_TOPIC, interface.EVENTS)
        self._diag_pub = self._publisher(DiagnosticArray, interface.DIAGNOSTICS, interface.STREAM)
        self._ack_pub = None
        if messages.AckermannDriveStamped is not None:
            self._ack_pub = self._publisher(messages.AckermannDriveStamped, interface.ACKERMANN,
                                            interface.STREAM)
        else:
            self.get_logger().info('ackermann_msgs is not installed: ackermann_cmd is not '
                                   'published (the other topics are)')
        self._warned = set()      # gids of the publishers said to be incompatible
        self._subscription(PoseStamped, interface.PASS_END, self._on_pass_end,
                           interface.DEFAULT)
        self._odom = None
        self._odom_sub = None
        self._pending_ns = None   # a tick waiting for its instant's odometry, ns
        self._last_step_ns = None  # the instant of the last setpoint, ns
        self._listen_to_odometry()
        self.create_service(Trigger, interface.RESET, self._on_reset)
        self._subscription(PoseStamped, interface.NEXT_PASS_START,
                           self._on_next_pass_start, interface.LATCHED)
        self.create_service(GetPlan, interface.GET_PLAN, self._on_get_plan)
        self._subscription(PolygonStamped, interface.FIELD_BOUNDARY,
                           self._on_field_boundary, interface.LATCHED)
        # One timer does all the periodic work: once a second while idle, at the
        # control rate while streaming (two timers cost the executor one more
        # entity at each of its 200 wake-ups a second).
        self._timer = self.create_timer(IDLE_PERIOD, self._on_timer)
        self._plan_ahead()
        self.get_logger().info(
            f'ready: model {self._settings.vehicle.model}, {self._settings.kind} turns of '
            f'{self._settings.width:g} m at {self._settings.speed:g} m/s, '
            f'{self._settings.control_rate:g} Hz')

    def _publisher(self, msg_type, topic, qos):
        return interface.quiet_publisher(self, msg_type, topic, qos)

    def _subscription(self, msg_type, topic, callback, qos):
        # The warnings rclpy's default event handlers would give come from
        # _check_publishers instead, once a second, from the ROS graph.
        return interface.quiet_subscription(self, msg_type, topic, callback, qos)

    def _on_timer(self):
        """Stream the turn's setpoint if one streams, else prepare; once a second, diagnostics."""
        now_ns = self.get_clock().now().nanoseconds
        if self._active is not None:
            self._tick(now_ns)
        else:
            self._prepare_ahead()
        last = self._last_second_ns
        # A clock that jumped back (a simulation reset) starts the second anew.
        if (self._active is None or last is None
                or not 0 <= now_ns - last < IDLE_PERIOD * 1e9):
            self._last_second_ns = now_ns
            self._publish_diagnostics()
            self._check_publishers()

    def _set_period(self, period: float):
        """Make the timer's next call ``period`` s from now, and every ``period`` after."""
        self._timer.timer_period_ns = round(period * 1e9)
        self._timer.reset()

    def _check_publishers(self):
        """Warn, once per publisher, of those our subscriptions can never hear."""
        for sub in self.subscriptions:
            ours = _type_name(sub.msg_type)
            for info in self.get_publishers_info_by_topic(sub.topic_name):
                gid = bytes(info.endpoint_gid)
                if gid in self._warned:
                    continue
                if info.topic_type != ours:
                    self._warned.add(gid)
                    self.get_logger().warning(
                        f"Incompatible type on topic '{sub.topic_name}': {info.node_name} "
                        f'publishes {info.topic_type}, this node takes {ours}; no messages '
                        'will be received from it')
                    continue
                compatibility, reason = qos_check_compatible(info.qos_profile, sub.qos_profile)
                if compatibility == QoSCompatibility.ERROR:
                    self._warned.add(gid)
                    self.get_logger().warning(
                        f"New publisher discovered on topic '{sub.topic_name}' "
                        f'({info.node_name}), offering incompatible QoS. No messages will be '
                        f'received from it. {reason}')

    # -- parameters -------------------------------------------------------

    def _values(self, overrides=()):
        return current_values(self, overrides=overrides)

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
        self._listen_to_odometry()
        self._plan_ahead()
        self.get_logger().info('parameters changed; they apply from the next turn')
        return SetParametersResult(successful=True)

    # -- pass ends --------------------------------------------------------

    def _on_pass_end(self, msg: PoseStamped):
        now_ns = self.get_clock().now().nanoseconds
        try:
            follower, settings = self._plan(msg, now_ns)
        except ValueError as exc:
            self._reject(str(exc), msg.header.frame_id)
            return
        self._last_pass_end_ns = now_ns
        self._next_start = None   # it applied to this pass end only
        replaced = self._active
        turn, pass_end = follower.turn, follower.pass_end
        self._turns += 1
        header = msg.header
        if header.stamp.sec == 0 and header.stamp.nanosec == 0:
            header.stamp = self.get_clock().now().to_msg()
        # The path first (what planners and RViz wait for), then the stream;
        # markers and the whole-turn trajectory can follow the first setpoint.
        spacing = settings.path_spacing
        # Serialized in one numpy pass: Python Path messages cost milliseconds.
        self._path_pub.publish(messages.path_cdr(turn, pass_end, header, spacing,
                                                 self._samples_ahead(turn, settings)))
        # The publish woke the path's local subscribers.  Without a yield, in
        # one pass end of ten they got no core until the rest of this callback
        # (3-5 ms) was done (most likely queued on this core, the waker's): the
        # planner's p95 to turn_path.  bench_node, quiet machine, the same
        # instrumented build with and without: p95 5.0-5.3 -> 2.5-2.6 ms.
        _yield_cpu()
        self._event_planned(turn, header.frame_id)
        if replaced is not None and replaced.follower.status == ABORTED:
            # That turn ended with its abort: only the stop it held ends now.
            self.get_logger().info(f'turn {self._turns} starts: the stop held since turn '
                                   f'{replaced.number} aborted ends')
        elif replaced is not None:
            self.get_logger().info(f'turn {replaced.number} replaced by turn {self._turns} '
                                   'after a new pass end')
            self._event(interface.TurnReplaced(turn_number=replaced.number, by=self._turns))
        self._start(follower, settings, now_ns)
        if replaced is not None and replaced.follower.status == ABORTED:
            self._publish_diagnostics()   # OK again at once, not at the next second
        self._publish_markers(turn, pass_end, header, settings)
        # Stamped with the stream's start, so a joint_trajectory_controller
        # and the streamed setpoints agree on when the turn began.
        start = messages.header(now_ns, '')
        self._publish_trajectory(turn, settings, start)

    def _read_pose(self, msg, what: str) -> Pose2D:
        """Return a stamped pose's Pose2D, or ValueError naming what is wrong with it."""
        if not msg.header.frame_id.strip():
            raise ValueError(f'{what} has an empty header.frame_id; give the fixed frame '
                             '(map or odom) the pose is in')
        p, q = msg.pose.position, msg.pose.orientation
        yaw = yaw_from_quaternion(q.x, q.y, q.z, q.w, self._settings.level_tolerance)
        if not math.isfinite(p.z):
            raise ValueError(f'{what} pose z must be finite, got {p.z!r}')
        return Pose2D(p.x, p.y, yaw)

    def _on_next_pass_start(self, msg: PoseStamped):
        try:
            self._next_start = (msg.header.frame_id, self._read_pose(msg, 'next_pass_start'))
        except ValueError as exc:
            self._next_start = None
            self._reject(str(exc), msg.header.frame_id)

    def _on_field_boundary(self, msg: PolygonStamped):
        # The outer ring, then obstacles (holes), each closed by repeating its
        # first point (interface.FIELD_BOUNDARY); read in the core.
        from headland_turns.core.boundary import field_polygon_from_points
        points = np.array([(p.x, p.y) for p in msg.polygon.points], dtype=float).reshape(-1, 2)
        try:
            if not msg.header.frame_id.strip():
                raise ValueError('it needs a fixed frame_id')
            polygon = field_polygon_from_points(points)
        except ValueError as exc:
            self._boundary = None
            self.get_logger().error(
                f'field_boundary ignored ({len(points)} points in frame '
                f'{msg.header.frame_id!r}): {exc}; turns are not checked against a boundary '
                'until a good one comes')
            return
        self._boundary = (msg.header.frame_id, polygon)
        self.get_logger().info(
            f'field_boundary: {len(polygon.exterior.coords) - 1} points, '
            f'{len(polygon.interiors)} obstacle(s) in {msg.header.frame_id}')

    def _turn_to(self, s, side, pass_end: Pose2D, frame_id: str, goal) -> object:
        """Plan the turn at a pass end: to ``goal`` ((frame, Pose2D)) if given, else by width."""
        if goal is None and (self._boundary is not None
                             or (s.machine is not None and s.machine.trailed)):
            return self._turn_in_field(s, side, pass_end, frame_id)
        if goal is None:
            return self._turn_ahead(s, side).turn
        goal_frame, goal_pose = goal
        if goal_frame != frame_id:
            raise ValueError(f'the next pass start is in frame {goal_frame!r} and the pass end '
                             f'in {frame_id!r}; give both in one fixed frame')
        req = replace(request(s, side), kind='auto')
        if self._boundary is None and s.machine is None:
            return plan_between(req, pass_end, goal_pose)
        return self._pose_turn_in_field(s, req, pass_end, frame_id, goal_pose)

    def _plan_ahead(self):
        """
        Plan the turns the coming pass ends will take, before they come.

        A turn by width is a function of the settings and the side only
        (the pass end only places it), so it is planned when the settings
        are set, with its path's samples in the turn frame: a pass end then
        costs placing it, not planning it (2-3 ms of the auto planner, on
        the path's latency).  A turn refused here is planned again at the
        pass end, which says why.
        """
        s = self._settings
        if s.machine is not None and s.machine.trailed:
            return    # every turn is fitted to its pass end (_turn_in_field)
        for side in ('left', 'right') if s.side == 'alternate' else (s.side,):
            try:
                self._turn_ahead(s, side)
            except ValueError:
                pass

    def _turn_ahead(self, s, side) -> '_Planned':
        """Return the turn by width for settings ``s`` and ``side``, planned once."""
        settings, planned = self._ahead
        if settings is not s:
            planned = {}
            self._ahead = (s, planned)
        if side not in planned:
            turn = plan_turn(request(s, side))
            planned[side] = _Planned(turn, turn.sample_spacing(s.path_spacing))
        return planned[side]

    def _ahead_of(self, turn, s) -> '_Planned | None':
        """Return what was planned ahead with ``turn`` for settings ``s``, or None."""
        settings, planned = self._ahead
        if settings is s:
            for ahead in planned.values():
                if ahead.turn is turn:
                    return ahead
        return None

    def _samples_ahead(self, turn, s):
        """Return the path samples kept with ``turn`` if it was planned ahead, else None."""
        ahead = self._ahead_of(turn, s)
        return None if ahead is None else ahead.samples

    def _field_boundary(self, s, pass_end: Pose2D, frame_id: str):
        """Return the last field_boundary in the turn frame of ``pass_end``, or None."""
        if self._boundary is None:
            return None
        from headland_turns.core.boundary import boundary_seen_from
        boundary_frame, polygon = self._boundary
        if boundary_frame != frame_id:
            raise ValueError(f'field_boundary is in frame {boundary_frame!r} and the pass '
                             f'end in {frame_id!r}; give both in one fixed frame')
        return boundary_seen_from(pass_end, polygon, s.boundary_margin)

    def _pose_turn_in_field(self, s, req, pass_end: Pose2D, frame_id: str, goal: Pose2D):
        """
        Plan the shortest turn to the next pass's start that keeps inside the field boundary.

        With the machine's implement (a trailed one gets the run-in that puts
        it on the next pass) and the last field_boundary, if any.
        """
        from headland_turns.core.footprint import machine_for
        from headland_turns.core.headland import fit_pose_turn
        x, y, yaw = pass_end.to_local(goal.x, goal.y, goal.yaw)
        machine = s.machine if s.machine is not None else machine_for(s.vehicle)
        return fit_pose_turn(req, (float(x), float(y), float(yaw)), machine,
                             self._field_boundary(s, pass_end, frame_id), report=False).turn

    def _turn_in_field(self, s, side, pass_end: Pose2D, frame_id: str):
        """
        Plan the shortest turn whose swept areas keep inside the last field_boundary.

        Without a boundary (a trailed implement only): the turn with the
        straight run-in that puts the implement on the next pass.
        """
        # Only here: footprints and boundaries need shapely, a process start's 0.4 s.
        from headland_turns.core.footprint import machine_for
        from headland_turns.core.headland import fit_turn
        machine = s.machine if s.machine is not None else machine_for(s.vehicle)
        return fit_turn(request(s, side), machine,
                        self._field_boundary(s, pass_end, frame_id), report=False).turn

    def _on_get_plan(self, req, response):
        """Answer GetPlan: the turn from req.start to req.goal as a Path; empty if refused."""
        try:
            start = self._read_pose(req.start, 'start')
            goal = self._read_pose(req.goal, 'goal')
            s = self._settings
            turn = self._turn_to(s, 'left', start, req.start.header.frame_id,
                                 (req.goal.header.frame_id, goal))
        except ValueError as exc:
            self.get_logger().warning(f'plan_turn refused: {exc}')
            self._event(interface.TurnRejected(reason=str(exc),
                                               frame_id=req.start.header.frame_id))
            response.plan = Path(header=req.start.header)
            return response
        response.plan = messages.path_message(turn, start, req.start.header,
                                              self._settings.path_spacing)
        return response

    def _plan(self, msg, now_ns):
        """Validate a pass end, plan its turn and start following it; ValueError says why not."""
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
        pass_end = self._read_pose(msg, 'pass_end')
        side = s.side if s.side != 'alternate' else self._next_side
        turn = self._turn_to(s, side, pass_end, msg.header.frame_id, self._next_start)
        # Indexed by odometry, the follower refuses to start blind.
        follower = start_following(turn, pass_end, msg.header.frame_id, now_ns,
                                   follow_options(s), self._odom)
        if s.side == 'alternate':
            self._next_side = 'right' if side == 'left' else 'left'
        return follower, s

    def _reject(self, reason, frame_id):
        self.get_logger().warning(f'pass_end rejected: {reason}', throttle_duration_sec=1.0)
        self._event(interface.TurnRejected(reason=reason, frame_id=frame_id))

    # -- publishing -------------------------------------------------------

    def _publish_markers(self, turn, pass_end: Pose2D, header, s):
        ahead = self._ahead_of(turn, s)
        if ahead is None:
            self._marker_pub.publish(messages.marker_array(turn, pass_end, header,
                                                           s.path_spacing))
            return
        # Planned ahead: serialized once per frame, placed by rewriting bytes.
        placed = self._placed_markers(ahead, header.frame_id, s)
        self._marker_pub.publish(placed.cdr(pass_end, header.stamp))

    def _placed_markers(self, ahead: '_Planned', frame_id: str, s) -> messages.PlacedMarkers:
        """Return the markers of a turn planned ahead in ``frame_id``, serialized once."""
        placed = ahead.markers.get(frame_id)
        if placed is None:
            placed = ahead.markers[frame_id] = messages.PlacedMarkers(
                ahead.turn, frame_id, s.path_spacing, ahead.samples)
        return placed

    def _publish_trajectory(self, turn, s, header):
        ahead = self._ahead_of(turn, s)
        if ahead is not None:
            self._traj_pub.publish(messages.restamped(self._trajectory_cdr(ahead, s),
                                                      header.stamp))
            return
        self._traj_pub.publish(self._trajectory(turn, s, Header(stamp=header.stamp,
                                                                frame_id=s.base_frame)))

    def _trajectory_cdr(self, ahead: '_Planned', s) -> bytes:
        """Return the trajectory of a turn planned ahead, serialized once."""
        # In the base frame, the same at every pass end: only its stamp changes.
        if ahead.trajectory is None:
            ahead.trajectory = serialize_message(
                self._trajectory(ahead.turn, s, Header(frame_id=s.base_frame)))
        return ahead.trajectory

    def _prepare_ahead(self):
        """
        Serialize one more message a pass end would: called when no turn streams.

        Markers and trajectory of a turn planned ahead take 10-30 ms each to
        serialize the first time.  At a pass end they came after the first
        setpoint and held back the second (34-63 ms after the first at
        100 Hz, not 10).  So, one a tick while idle, they are made ahead:
        the trajectory, and the markers in the REP-105 fixed frames a pass
        end is likely to be in (another frame's come at its first pass end).
        """
        s, planned = self._ahead
        for ahead in planned.values():
            if ahead.trajectory is None:
                self._trajectory_cdr(ahead, s)
                return
            for frame_id in PREPARED_FRAMES:
                if frame_id not in ahead.markers:
                    self._placed_markers(ahead, frame_id, s)
                    return

    def _trajectory(self, turn, s, header):
        """Build the whole turn's wheel angles and rates at the control rate."""
        smp = turn.sample(1.0 / s.control_rate)
        angles, rates = self._wheel_columns(s, smp.kappa, smp.dkappa_ds * turn.speed)
        return messages.joint_trajectory(s.joint_names, smp.t, angles, rates, header)

    def _event_planned(self, turn, frame_id):
        x, y, h = turn.end_pose
        self._event(interface.TurnPlanned(
            turn_number=self._turns, turn=turn.kind, frame_id=frame_id, length=turn.length,
            duration=turn.duration, side='left' if y > 0 else 'right', end_pose=(x, y, h),
            params=turn.info.as_dict()))

    def _wheel_columns(self, s, kappa, dkappa_dt):
        """Angles and rates of the steered wheels, in joint_names order."""
        return steered_wheel_columns(s.vehicle, kappa, dkappa_dt)

    def _start(self, follower, settings, now_ns):
        self._active = _ActiveTurn(settings, self._turns, follower)
        self._pending_ns = None   # a tick of the turn replaced waits no more
        # The first tick, at the pass end's instant, waits too: a lockstep
        # simulator published that instant's odometry before the pass end.
        self._last_step_ns = 0
        self._set_period(1.0 / settings.control_rate)
        self._event(interface.TurnStarted(
            turn_number=self._turns, start_time=now_ns * 1e-9,
            start_stamp=interface.Stamp(sec=now_ns // 10**9, nanosec=now_ns % 10**9)))
        self._tick()

    def _tick(self, now_ns=None):
        """Stream the follower's setpoint for now, or wait for this instant's odometry."""
        active = self._active
        if active is None:
            return
        if now_ns is None:
            now_ns = self.get_clock().now().nanoseconds
        if self._waits_for_odometry(active, now_ns):
            self._pending_ns = now_ns
            return
        self._step(active, now_ns)

    def _waits_for_odometry(self, active, now_ns) -> bool:
        """Tell whether this tick should wait for odometry of its own instant."""
        # In sim time a lockstep simulator publishes the odometry of each
        # control instant before the /clock that fires this tick, but the two
        # topics are not ordered with each other: read first, the clock had the
        # tick follow the odometry of an earlier instant (seen 20-109 ms old on
        # a loaded machine: 3 mm at the next pass instead of 0.02 mm).  So the
        # tick waits for it, once: the next tick goes on with what there is,
        # and on the wall clock (a real machine) no tick ever waits.
        # Only a source that keeps up is waited for: one whose latest odometry
        # is from since the last tick (a lockstep simulator publishes at every
        # tick, and at its own 50 Hz grid between them).  One at a lower rate
        # (stamped before the last tick) never is; one at its own higher rate
        # costs at most the wait for its next message, and the setpoint is then
        # stamped when it is sent.
        # A held stop uses no odometry: it never waits.
        pending, self._pending_ns = self._pending_ns, None
        if (pending is not None or not active.follower.options.odometry
                or active.follower.status != STREAMING
                or not _sim_time_is_active(self.get_clock())):
            return False
        odom, last = self._odom, self._last_step_ns
        return odom is not None and last is not None and last <= odom.stamp_ns < now_ns

    def _step(self, active, now_ns):
        """Stream the follower's setpoint for ``now_ns``; say when the turn ends."""
        self._last_step_ns = now_ns
        header = messages.header(now_ns, active.settings.base_frame)
        was = active.follower.status
        active.follower, setpoint = active.follower.step(now_ns, self._odom)
        self._publish_setpoint(header, setpoint)
        miss = setpoint.predicted_miss
        if miss is not None and not miss.within and not active.miss_said:
            self._miss_predicted(active, miss)
        if setpoint.status == COMPLETED:
            self._complete(active)
        elif setpoint.status == ABORTED and was == STREAMING:
            self._aborted(active, setpoint)

    def _miss_predicted(self, active, miss):
        """Say, once a turn and before its end, that the next pass will be missed."""
        active.miss_said = True
        self.get_logger().warning(
            f'turn {active.number}: the follower expects to miss the next pass by '
            f'{miss.lateral * 1e3:+.0f} mm, {math.degrees(miss.heading):+.2f} deg (tolerance '
            f'{active.follower.options.miss_lateral * 1e3:g} mm, '
            f'{math.degrees(active.follower.options.miss_heading):g} deg)')
        self._event(interface.TurnMissPredicted(
            turn_number=active.number, lateral=miss.lateral, heading=miss.heading,
            progress=active.follower.s))

    def _complete(self, active):
        """Stop streaming a completed turn, and say so."""
        self._stop_streaming()
        follower = active.follower
        grip = follower.grip.value if follower.options.estimate_grip else None
        # The time it streamed, not the plan's: a governed turn, or one
        # indexed by a machine that lags, takes longer (up to twice).
        self._event(interface.TurnCompleted(
            turn_number=active.number, duration=(self._last_step_ns - follower.start_ns) * 1e-9,
            grip=grip))

    def _aborted(self, active, setpoint):
        """Say a turn aborted; its stop goes on streaming at every tick (the follower's)."""
        self.get_logger().error(f'turn {active.number} aborted: {setpoint.reason}; holding a '
                                'stop (zero speed, steering held) until the next pass end or '
                                'reset')
        self._event(interface.TurnAborted(
            turn_number=active.number, reason=setpoint.reason, progress=active.follower.s))
        self._publish_diagnostics()   # ERROR at once, not at the next second

    def _stop_streaming(self):
        self._set_period(IDLE_PERIOD)
        self._active = None

    # -- reset ------------------------------------------------------------

    def _on_reset(self, request, response):
        """Release a held stop: the node goes idle and streams nothing until a pass end."""
        active = self._active
        if active is None or active.follower.status != ABORTED:
            response.success = False
            response.message = (
                f'nothing to reset: turn {active.number} is streaming, no stop is held'
                if active is not None else
                f'nothing to reset: no stop is held (idle, last event: {self._last_event})')
            return response
        self._stop_streaming()
        self._released = active.number
        response.success = True
        response.message = (f'released the stop held since turn {active.number} aborted '
                            f'({active.follower.reason}); idle, streaming nothing until the '
                            'next pass end')
        self.get_logger().info(response.message)
        self._publish_diagnostics()
        return response

    # -- odometry ---------------------------------------------------------

    def _listen_to_odometry(self):
        """Subscribe to odom once follow.odometry is on; a stream indexed by time needs none."""
        # Taking a machine's odometry (50-100 Hz on a real one) costs the
        # executor a wake-up and a message per sample: a few % of a core that
        # a time-indexed planner would spend on messages it never reads.  Once
        # subscribed it stays so: the turn streaming when follow.odometry is
        # turned off is still indexed by odometry.
        if self._odom_sub is None and self._settings.follow:
            self._odom_sub = self._subscription(Odometry, interface.ODOM, self._on_odom,
                                                interface.DEFAULT)

    def _on_odom(self, msg: Odometry):
        # Only copied here: the follower checks it when it uses it.
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        twist = msg.twist.twist
        self._odom = OdometrySample(
            p.x, p.y, (q.x, q.y, q.z, q.w), twist.linear.x, twist.angular.z,
            msg.header.frame_id, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
            self.get_clock().now().nanoseconds)
        pending, active = self._pending_ns, self._active
        if pending is not None and active is not None and self._odom.stamp_ns >= pending:
            self._pending_ns = None
            # The same instant in lockstep, where the clock waits for us.
            self._step(active, max(pending, self.get_clock().now().nanoseconds))

    def _publish_setpoint(self, header, setpoint: Setpoint):
        """Publish one setpoint: every wheel's command, reference and ackermann_cmd."""
        for wheel, value in zip(setpoint.wheels, setpoint.commands):
            self._wheel_pubs[wheel].publish(messages.float64(value))
        self._cmd_pub.publish(messages.commands(setpoint.commands))
        # reference stays the motion wanted of the body, not the wheels' commands.
        self._ref_pub.publish(messages.reference(header, setpoint.speed, setpoint.kappa))
        if self._ack_pub is not None:
            self._ack_pub.publish(messages.ackermann(header, setpoint.steer,
                                                     setpoint.steer_rate, setpoint.speed))

    def _event(self, event: interface.Event):
        self._last_event = event.EVENT
        self._status_pub.publish(interface.status_message(event))

    def _publish_diagnostics(self):
        st = DiagnosticStatus(name='headland_turns: planner', hardware_id=self.get_name())
        active = self._active
        held = active is not None and active.follower.status == ABORTED
        streaming = active is not None and not held
        st.level, st.message = self._summary(active, held, streaming)
        st.values = [KeyValue(key='turns', value=str(self._turns)),
                     KeyValue(key='streaming', value=str(streaming).lower()),
                     KeyValue(key='holding_stop', value=str(held).lower()),
                     KeyValue(key='last_event', value=self._last_event)]
        if held:
            st.values.append(KeyValue(key='abort_reason', value=active.follower.reason))
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = self.get_clock().now().to_msg()
        self._diag_pub.publish(msg)

    def _summary(self, active, held, streaming):
        """Return the diagnostic's (level, message): ERROR while a stop is held."""
        if held:
            return DiagnosticStatus.ERROR, (
                f'turn {active.number} aborted: {active.follower.reason}; holding a stop '
                'until the next pass end or reset')
        rejected = self._last_event == interface.TurnRejected.EVENT
        level = DiagnosticStatus.WARN if rejected else DiagnosticStatus.OK
        if streaming:
            return level, 'streaming a turn'
        if self._released is not None and self._last_event == interface.TurnAborted.EVENT:
            return level, f'idle (turn {self._released} aborted, its stop reset)'
        return level, f'idle (last event: {self._last_event})'


def _type_name(msg_type) -> str:
    """Return a message class's ROS type name, as the graph gives it (pkg/msg/Name)."""
    return f"{msg_type.__module__.split('.')[0]}/msg/{msg_type.__name__}"


def _sim_time_is_active(clock) -> bool:
    """Say whether ``clock`` runs on /clock (use_sim_time and a clock message seen)."""
    return isinstance(clock, ROSClock) and clock.ros_time_is_active


def main(args=None):
    """Run the planner until Ctrl-C or shutdown; exit 2 on invalid parameters."""
    run_node(PlannerNode, 'planner', args, executor_class=None)  # entry.executor_for


if __name__ == '__main__':
    main()
