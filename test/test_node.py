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

"""The planner node through real topics, in-process (rclpy + rmw_fastrtps)."""

import math
import pathlib
import time

from geometry_msgs.msg import Point32, PolygonStamped, PoseStamped
from nav_msgs.srv import GetPlan
import numpy as np
import pytest
from rclpy.parameter import Parameter
import shapely

from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import Vehicle, wheel_angles
from headland_turns.ros.interface import (
    FIELD_BOUNDARY, GET_PLAN, LATCHED, NEXT_PASS_START, TurnCompleted, TurnPlanned,
    TurnRejected, TurnReplaced, TurnStarted)
from headland_turns.ros.parameters import PARAMETERS
from ros_harness import parameter_names, PlannerStarter

pytestmark = pytest.mark.ros

ROOT = pathlib.Path(__file__).resolve().parents[1]

FAST = 8.0  # m/s: a 16 m U-turn takes about 3 s


@pytest.fixture
def planner(ros):
    """Start planners in fresh namespaces with the test defaults and overrides."""
    starter = PlannerStarter(ros, 't', {
        'turn.type': 'u', 'turn.speed': FAST, 'turn.side': 'left', 'stream.control_rate': 50.0,
        'vehicle.max_steering_rate': 5.0, 'pass_end.min_interval': 0.2})
    yield starter
    starter.close()


def _stamp_ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _start_ns(started):
    stamp = started['start_stamp']
    return stamp['sec'] * 10**9 + stamp['nanosec']


def _pose_xy(pose):
    return pose.pose.position.x, pose.pose.position.y


def test_path_in_map_frame_at_arbitrary_yaw_ends_on_the_next_pass(planner):
    node, probe = planner(**{'turn.width': 16.0})
    pass_end = Pose2D(12.3, -4.5, 2.2)
    probe.send_pass_end(pass_end.x, pass_end.y, pass_end.yaw)
    paths = probe.wait_for(lambda: probe.messages('turn_path'))
    path = paths[-1]
    assert path.header.frame_id == 'map'
    # The next pass starts 16 m to the left of the pass end, driven the other way.
    ex, ey, eh = pass_end.apply(0.0, 16.0, math.pi)
    assert _pose_xy(path.poses[-1]) == pytest.approx((float(ex), float(ey)), abs=1e-9)
    q = path.poses[-1].pose.orientation
    assert math.atan2(2 * q.w * q.z, 1 - 2 * q.z ** 2) == pytest.approx(
        math.remainder(float(eh), 2 * math.pi), abs=1e-9)
    assert _pose_xy(path.poses[0]) == pytest.approx((12.3, -4.5), abs=1e-12)
    gaps = np.hypot(*np.diff([_pose_xy(p) for p in path.poses], axis=0).T)
    assert gaps.max() <= 0.1 + 1e-9


def test_streamed_angles_match_the_core_at_their_timestamps(planner):
    node, probe = planner(**{'turn.type': 'omega', 'turn.width': 2.0})
    probe.send_pass_end(1.0, 2.0, 0.3)
    done = probe.wait_for_event(TurnCompleted, timeout=15)
    assert done
    # Indexed by time, the turn streams at least its plan's duration.
    assert done[0]['duration'] >= probe.wait_for_event(TurnPlanned)[0]['duration']
    start = probe.wait_for_event(TurnStarted)[0]['start_stamp']
    start_ns = start['sec'] * 10**9 + start['nanosec']
    turn = plan_turn(TurnRequest('omega', 2.0, 3.25, FAST, 'left'))
    refs = probe.messages('reference')
    fl = [m.data for m in probe.messages('steering/front_left')]
    rr = [m.data for m in probe.messages('steering/rear_right')]
    cmds = [list(m.data) for m in probe.messages('steering/commands')]
    assert len(refs) == len(fl) == len(rr) == len(cmds) > 100
    # Integer nanoseconds: float seconds since 1970 would cost 1e-7 s.
    t = np.array([(r.header.stamp.sec * 10**9 + r.header.stamp.nanosec - start_ns) * 1e-9
                  for r in refs])
    streaming = t < turn.duration
    expected = wheel_angles(Vehicle('II'), turn.at_t(np.clip(t, 0, None)).kappa)
    kappa = np.array([r.twist.angular.z for r in refs]) / FAST
    assert kappa[streaming] == pytest.approx(turn.at_t(t[streaming]).kappa, abs=1e-12)
    assert np.array(fl)[streaming] == pytest.approx(expected[streaming, 0], abs=1e-12)
    assert np.array(rr)[streaming] == pytest.approx(expected[streaming, 3], abs=1e-12)
    assert np.array(cmds)[streaming] == pytest.approx(expected[streaming], abs=1e-12)
    # Then one straight-ahead setpoint.
    assert not streaming[-1] and streaming[:-1].all()
    assert fl[-1] == 0.0 and cmds[-1] == [0.0] * 4 and refs[-1].twist.angular.z == 0.0
    assert all(math.isfinite(v) for row in cmds for v in row)


def test_stream_runs_at_the_control_rate_for_the_duration_then_stops(planner):
    node, probe = planner(**{'stream.control_rate': 100.0})
    probe.send_pass_end()
    assert probe.wait_for_event(TurnCompleted, timeout=15)
    duration = probe.wait_for_event(TurnPlanned)[0]['duration']
    start_ns = _start_ns(probe.wait_for_event(TurnStarted)[0])
    # The stream must fall silent after its final setpoint: a second turn's
    # first setpoint marks the end, and messages of one publisher arrive in
    # order, so nothing of the first turn can come later than it unseen.
    probe.send_pass_end()
    second = _start_ns(probe.wait_for_event(TurnStarted, count=2)[1])
    assert probe.wait_for(lambda: any(_stamp_ns(m) >= second
                                      for m in probe.messages('reference')))
    arrivals = [(t, m) for t, m in probe.arrivals('reference') if _stamp_ns(m) < second]
    assert arrivals[-1][1].twist.angular.z == 0.0, 'the final setpoint must come last'
    t = np.array([(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec - start_ns) * 1e-9
                  for _, m in arrivals])
    # Streamed from the start for the whole duration; the first tick at or
    # after the end is the final straight-ahead setpoint.  How late that tick
    # comes is the machine's load, not the node's logic (seen: 90 ms).
    # (The first setpoint is sent as the turn starts; a loaded machine delays
    # it by a scheduling slice, seen 0.1 s, not by a stream period's logic.)
    assert 0.0 <= t[0] < 0.5 and (t[:-1] < duration).all()
    assert t[-1] >= duration and arrivals[-1][1].twist.angular.z == 0.0
    assert t[-2] > duration - 0.5
    # Nominal count: one per period plus the final straight-ahead setpoint.  On
    # the wall clock of a shared machine a late timer skips periods (seen: 6 %
    # short, and 57 % with five processes busy on two cores), so here the count
    # is only bounded: never more than one a period.  test_closed_loop checks
    # it exactly, in sim time, with every setpoint applied for one period.
    nominal = duration * 100.0 + 1
    assert 0.1 * nominal < len(arrivals) <= nominal + 1


def test_trajectory_and_markers_are_published_once_per_turn(planner):
    node, probe = planner()
    probe.send_pass_end()
    traj = probe.wait_for(lambda: probe.messages('steering/trajectory'))[-1]
    assert traj.joint_names == ['front_left_steering_joint', 'front_right_steering_joint',
                                'rear_left_steering_joint', 'rear_right_steering_joint']
    last = traj.points[-1]
    turn = plan_turn(TurnRequest('u', 16.0, 3.25, FAST, 'left'))
    assert last.time_from_start.sec + last.time_from_start.nanosec * 1e-9 == pytest.approx(
        turn.duration, abs=1e-6)
    # The planned event publishes what was solved, as the turn's info says.
    assert probe.wait_for_event(TurnPlanned)[0]['params'] == turn.info.as_dict()
    assert max(abs(p.velocities[0]) for p in traj.points) > 0.0
    started = probe.wait_for_event(TurnStarted)[0]['start_stamp']
    assert (traj.header.stamp.sec, traj.header.stamp.nanosec) == (started['sec'],
                                                                  started['nanosec'])
    markers = probe.wait_for(lambda: probe.messages('turn_markers'))[-1].markers
    assert markers[0].action == markers[0].DELETEALL
    labels = {m.text for m in markers if m.text}
    assert {'P0', 'P1', 'P2', 'H', 'E'} <= labels
    (line,) = [m for m in markers if m.type == m.LINE_STRIP]
    assert len(line.colors) == len(line.points) > 100
    assert probe.wait_for_event(TurnCompleted, timeout=15)
    assert len(probe.messages('steering/trajectory')) == 1
    assert len(probe.messages('turn_markers')) == 1


def test_an_idle_planner_prepares_the_turns_messages_before_the_pass_end(planner):
    """Trajectory and markers (map, odom) are serialized while idle, not at the pass end."""
    node, probe = planner()
    ahead = probe.wait_for(lambda: node._ahead[1].get('left'))

    def prepared():
        return ahead.trajectory is not None and set(ahead.markers) == {'map', 'odom'}
    assert probe.wait_for(prepared, timeout=10)
    trajectory, placed = ahead.trajectory, dict(ahead.markers)
    probe.send_pass_end(frame_id='odom')
    markers = probe.wait_for(lambda: probe.messages('turn_markers'))[-1].markers
    assert {m.header.frame_id for m in markers} == {'odom'}
    assert probe.wait_for(lambda: probe.messages('steering/trajectory'))
    # The pass end used what was prepared; nothing was serialized again.
    assert ahead.trajectory is trajectory and ahead.markers == placed


def test_model_i_publishes_no_rear_topics(planner):
    node, probe = planner(**{'vehicle.model': 'I'})
    ns = node.get_namespace()
    assert node.count_publishers(f'{ns}/steering/front_left') == 1
    assert node.count_publishers(f'{ns}/steering/rear_left') == 0
    assert node.count_publishers(f'{ns}/steering/rear_right') == 0
    probe.send_pass_end()
    assert probe.wait_for_event(TurnCompleted, timeout=15)
    assert probe.messages('steering/rear_left') == []
    assert all(len(m.data) == 2 for m in probe.messages('steering/commands'))


def test_a_new_pass_end_replaces_the_running_turn(planner):
    node, probe = planner()
    probe.send_pass_end()
    assert probe.wait_for_event(TurnStarted)
    # Well into the turn (and past pass_end.min_interval): 0.3 s of its stream.
    assert probe.wait_for(lambda: len(probe.messages('reference')) >= 15)
    probe.send_pass_end(5.0, 5.0, 1.0)
    replaced = probe.wait_for_event(TurnReplaced)
    assert replaced and replaced[0]['turn_number'] == 1 and replaced[0]['by'] == 2
    done = probe.wait_for_event(TurnCompleted, timeout=15)
    assert [e['turn_number'] for e in done] == [2]


def test_alternate_side_flips_every_turn(planner):
    node, probe = planner(**{'turn.side': 'alternate'})
    sides = []
    for i in range(3):
        probe.send_pass_end(0.0, 0.0, 0.0)
        planned = probe.wait_for_event(TurnPlanned, count=i + 1)
        sides.append(planned[-1]['side'])
        time.sleep(0.3)
    assert sides == ['left', 'right', 'left']
    paths = probe.wait_for(lambda: len(probe.messages('turn_path')) >= 1)
    assert paths


@pytest.mark.parametrize('kwargs, reason', [
    (dict(x=float('nan')), 'finite'),
    (dict(y=float('inf')), 'finite'),
    (dict(z=float('nan')), 'finite'),
    (dict(quaternion=(0.0, 0.0, 0.0, 0.0)), 'norm'),
    (dict(quaternion=(0.0, 0.0, float('nan'), 1.0)), 'finite'),
    (dict(quaternion=(0.0, math.sin(0.3), 0.0, math.cos(0.3))), 'tilted'),
    (dict(frame_id=''), 'frame_id'),
    (dict(frame_id='  '), 'frame_id'),
])
def test_bad_pass_end_is_rejected_and_nothing_streams(planner, kwargs, reason):
    node, probe = planner()
    probe.send_pass_end(**kwargs)
    rejected = probe.wait_for_event(TurnRejected)
    assert rejected and reason in rejected[0]['reason']
    # The node keeps working; and the good pass end's path and first setpoint
    # are the first on their topics (one publisher's messages arrive in order),
    # so nothing was published for the bad one, however late.
    probe.send_pass_end(1.0, 2.0, 0.0)
    paths = probe.wait_for(lambda: probe.messages('turn_path'))
    assert len(paths) == 1 and _pose_xy(paths[0].poses[0]) == pytest.approx((1.0, 2.0))
    assert len(probe.wait_for_event(TurnPlanned)) == 1
    start_ns = _start_ns(probe.wait_for_event(TurnStarted)[0])
    refs = probe.wait_for(lambda: probe.messages('reference'))
    assert refs and _stamp_ns(refs[0]) >= start_ns


def test_non_unit_quaternion_is_normalised(planner):
    node, probe = planner()
    yaw = 0.8
    probe.send_pass_end(quaternion=(0.0, 0.0, 3 * math.sin(yaw / 2), 3 * math.cos(yaw / 2)))
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    ex, ey, _ = Pose2D(0.0, 0.0, yaw).apply(0.0, 16.0, math.pi)
    assert _pose_xy(path.poses[-1]) == pytest.approx((float(ex), float(ey)), abs=1e-9)


@pytest.mark.parametrize('name, value, reason', [
    # Refused by the descriptors' ranges and types (rclpy) ...
    ('turn.width', -1.0, 'out of range'),
    ('vehicle.rmin', 0.0, 'out of range'),
    ('turn.speed', float('nan'), 'out of range'),
    ('stream.control_rate', 0.0, 'out of range'),
    ('turn.curvature_margin', 0.7, 'out of range'),
    ('follow.grip_distance', 0.0, 'out of range'),
    ('turn.width', 'wide', 'Wrong parameter type'),
    # ... and by the node's own validation.
    ('turn.width', 8.0, '11.9338'),
    ('turn.type', 'zigzag', 'turn.type'),
    ('turn.side', 'up', 'turn.side'),
    ('vehicle.model', 'I', 'restart'),
    ('vehicle.joint_names', ['a', 'a', 'b', 'c'], 'distinct'),
    ('vehicle.joint_names', ['a', 'b', 'c'], 'distinct names'),
    ('base_frame', ' ', 'base_frame'),
    ('turn.skip', 1000, '50 Rmin'),
])
def test_bad_parameter_is_refused_with_a_reason(planner, name, value, reason):
    node, probe = planner()
    before = node.get_parameter(name).value
    result = node.set_parameters([Parameter(name, value=value)])[0]
    assert not result.successful
    assert reason in result.reason
    assert node.get_parameter(name).value == before


def test_good_parameter_change_applies_from_the_next_turn(planner):
    node, probe = planner()
    assert node.set_parameters([Parameter('turn.width', value=20.0)])[0].successful
    probe.send_pass_end()
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    assert _pose_xy(path.poses[-1]) == pytest.approx((0.0, 20.0), abs=1e-9)


def test_a_limit_the_turn_would_break_is_refused_with_the_binding_limit(planner):
    node, probe = planner()
    result = node.set_parameters([Parameter('vehicle.max_steering_rate', value=0.2)])[0]
    assert not result.successful and 'steering rate' in result.reason
    # 'auto' plans within the same limit instead.
    result = node.set_parameters_atomically([
        Parameter('turn.type', value='auto'), Parameter('vehicle.max_steering_rate', value=0.2)])
    assert result.successful
    probe.send_pass_end()
    traj = probe.wait_for(lambda: probe.messages('steering/trajectory'))[-1]
    assert max(abs(v) for p in traj.points for v in p.velocities) <= 0.2


def test_auto_turns_bridge_the_gap_between_the_paper_turns(planner):
    node, probe = planner(**{'turn.type': 'auto', 'turn.width': 8.0,
                             'vehicle.max_steering_rate': 1.0, 'turn.speed': 2.0})
    probe.send_pass_end(2.0, 1.0, -0.4)
    planned = probe.wait_for_event(TurnPlanned)
    assert planned and planned[0]['turn'].startswith('auto:')
    params = planned[0]['params']
    assert planned[0]['turn'] == 'auto:' + params['family']
    assert params['sigma_source'] == 'max steering rate' and params['family'] in params[
        'candidates']
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    ex, ey, _ = Pose2D(2.0, 1.0, -0.4).apply(0.0, 8.0, math.pi)
    assert _pose_xy(path.poses[-1]) == pytest.approx((float(ex), float(ey)), abs=1e-9)
    traj = probe.wait_for(lambda: probe.messages('steering/trajectory'))[-1]
    assert max(abs(v) for p in traj.points for v in p.velocities) <= 1.0


def test_flood_of_pass_ends_is_survived_without_nan(planner):
    node, probe = planner(**{'stream.control_rate': 100.0})
    t0 = time.monotonic()
    sent = 0
    while sent < 5000:
        # 1,000 a second, every other one malformed; a late loop catches up in
        # a bigger burst, so that a loaded machine floods as hard.  The count,
        # not the clock, ends the flood: a late sleep must not shorten it.
        while sent < min(5000, 1000.0 * (time.monotonic() - t0)):
            probe.send_pass_end(float('nan') if sent % 2 else 1.0, 0.0, 0.0)
            sent += 1
        time.sleep(0.005)
    time.sleep(1.0)
    events = probe.events()
    assert any(e['event'] == TurnRejected.EVENT and 'min_interval' in e['reason'] for e in events)
    values = [v for m in probe.messages('steering/commands') for v in m.data]
    assert values and all(math.isfinite(v) for v in values)
    poses = [c for m in probe.messages('turn_path') for p in m.poses
             for c in (p.pose.position.x, p.pose.position.y)]
    assert poses and all(math.isfinite(c) for c in poses)
    # Still alive and answering: a path that starts at this pass end, not a
    # late one of the flood.

    def answered():
        # A backlog of the flood may still hold pass_end.min_interval: ask again.
        probe.send_pass_end(3.0, 3.0, 0.0)
        return probe.wait_for(lambda: any(_pose_xy(p.poses[0]) == pytest.approx((3.0, 3.0))
                                          for p in probe.messages('turn_path')), timeout=1.0)

    assert probe.wait_for(answered, timeout=20.0)


def test_no_turn_before_the_simulated_clock_starts(planner):
    node, probe = planner(use_sim_time=True)
    probe.send_pass_end()
    rejected = probe.wait_for_event(TurnRejected)
    assert rejected and 'clock has not started' in rejected[0]['reason']
    assert probe.messages('reference') == []


def test_diagnostics_are_published(planner):
    node, probe = planner()
    diag = probe.wait_for(lambda: [m for m in probe.messages('/diagnostics')
                                   if m.status and m.status[0].hardware_id == node.get_name()],
                          timeout=5)
    assert diag and diag[-1].status[0].name == 'headland_turns: planner'


def test_ackermann_cmd_carries_the_bicycle_angle_and_speed(planner):
    node, probe = planner()
    probe.send_pass_end()
    assert probe.wait_for_event(TurnCompleted, timeout=15)
    # The two topics are not ordered with turn_status: the last of each may
    # still be on its way when the completion arrives.
    probe.wait_for(lambda: len(probe.messages('ackermann_cmd'))
                   == len(probe.messages('reference')) > 10)
    cmds = probe.messages('ackermann_cmd')
    refs = probe.messages('reference')
    assert len(cmds) == len(refs) > 10
    for c, r in zip(cmds, refs):
        assert c.drive.speed == pytest.approx(FAST, rel=1e-6)
        assert c.drive.steering_angle == pytest.approx(
            math.atan(0.65 * r.twist.angular.z / FAST), abs=1e-6)
    assert max(abs(c.drive.steering_angle) for c in cmds) > 0.1
    assert cmds[-1].drive.steering_angle == 0.0


@pytest.mark.parametrize('name', ['planner.yaml', 'planner_front_steer.yaml'])
def test_the_parameter_files_name_only_the_planners_parameters(name):
    # A misspelt key would be ignored by rclpy without a word.
    names = parameter_names(ROOT / 'config' / name)
    assert {'vehicle.model', 'turn.type', 'stream.control_rate'} <= names
    assert names <= {p[0] for p in PARAMETERS}


def _stamped(x, y, yaw, frame='map'):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y = x, y
    msg.pose.orientation.z, msg.pose.orientation.w = math.sin(0.5 * yaw), math.cos(0.5 * yaw)
    return msg


def _yaw_of(pose):
    q = pose.pose.orientation
    return math.atan2(2 * q.w * q.z, 1 - 2 * q.z ** 2)


def test_a_next_pass_start_turns_the_next_pass_end_to_it_once(planner):
    node, probe = planner(**{'turn.type': 'auto', 'turn.width': 16.0})
    pass_end = Pose2D(5.0, 2.0, 0.4)
    # A staggered, oblique next pass: 2 m ahead, 14 m to the left, 10 deg off.
    gx, gy, gyaw = (float(v) for v in pass_end.apply(2.0, 14.0, math.pi - 0.17))
    pub = probe.create_publisher(PoseStamped, NEXT_PASS_START, LATCHED)
    pub.publish(_stamped(gx, gy, gyaw))
    time.sleep(0.3)
    probe.send_pass_end(pass_end.x, pass_end.y, pass_end.yaw)
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    assert _pose_xy(path.poses[-1]) == pytest.approx((gx, gy), abs=1e-9)
    assert math.remainder(_yaw_of(path.poses[-1]) - gyaw, 2 * math.pi) == pytest.approx(
        0.0, abs=1e-9)
    # Once: the pass end after it turns by the width again (16 m to the left).
    probe.clear()
    time.sleep(0.25)
    probe.send_pass_end(0.0, 0.0, 0.0)
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    assert _pose_xy(path.poses[-1]) == pytest.approx((0.0, 16.0), abs=1e-9)


def test_get_plan_answers_the_turn_between_two_poses_and_refuses_with_the_reason(planner):
    node, probe = planner(**{'turn.type': 'auto'})
    client = probe.create_client(GetPlan, GET_PLAN)
    assert client.wait_for_service(timeout_sec=10.0)

    def ask(start, goal):
        req = GetPlan.Request(start=start, goal=goal)
        future = client.call_async(req)
        assert probe.wait_for(future.done, timeout=20.0)
        return future.result().plan

    plan = ask(_stamped(1.0, 1.0, 0.0), _stamped(1.5, 10.0, math.pi + 0.2))
    assert plan.header.frame_id == 'map' and len(plan.poses) > 100
    assert _pose_xy(plan.poses[0]) == pytest.approx((1.0, 1.0), abs=1e-12)
    assert _pose_xy(plan.poses[-1]) == pytest.approx((1.5, 10.0), abs=1e-9)
    # Nothing streams for a path-only answer.
    assert not probe.messages('reference')
    # A goal heading away from the crop cannot be reached forward: refused, with why.
    plan = ask(_stamped(0.0, 0.0, 0.0), _stamped(0.0, 10.0, 0.0))
    assert len(plan.poses) == 0
    rejected = probe.wait_for(lambda: [e for e in probe.events() if e['event'] == 'rejected'])
    assert 'pi +- 45 deg' in rejected[-1]['reason']
    plan = ask(_stamped(0.0, 0.0, 0.0), _stamped(0.0, 10.0, math.pi, frame='odom'))
    assert len(plan.poses) == 0


def _fence(node_or_probe, corners, frame='map', pub=None):
    msg = PolygonStamped()
    msg.header.frame_id = frame
    for x, y in corners:
        p = Point32()
        p.x, p.y = float(x), float(y)
        msg.polygon.points.append(p)
    pub = pub or node_or_probe.create_publisher(PolygonStamped, FIELD_BOUNDARY, LATCHED)
    pub.publish(msg)
    return pub


def test_turns_fit_the_field_boundary_with_the_implement_or_are_refused_with_where(planner):
    node, probe = planner(**{'turn.type': 'auto', 'turn.width': 16.0,
                             'implement.type': 'mounted', 'implement.width': 6.0,
                             'implement.offset': 2.0})
    # The field: the crop below y = 0 (the pass runs +y, ends at the headland),
    # a fence 14 m past the pass end; the turn and its 6 m implement fit.
    pub = _fence(probe, [(-20.0, -50.0), (40.0, -50.0), (40.0, 14.0), (-20.0, 14.0)])
    assert probe.wait_for(lambda: node._boundary is not None), 'no boundary'
    probe.send_pass_end(0.0, 0.0, math.pi / 2)
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    ys = [p.pose.position.y for p in path.poses]
    assert max(ys) < 14.0 - 0.3
    assert _pose_xy(path.poses[-1]) == pytest.approx((-16.0, 0.0), abs=1e-9)
    # The fence 3 m past the pass end: no turn fits; refused with how far out and where.
    probe.clear()
    _fence(probe, [(-20.0, -50.0), (40.0, -50.0), (40.0, 3.0), (-20.0, 3.0)], pub=pub)
    # The planner holds the last boundary it received: wait until it has this one.
    assert probe.wait_for(lambda: node._boundary is not None
                          and node._boundary[1].exterior.coords[2][1] == 3.0)
    time.sleep(0.25)  # past pass_end.min_interval (0.2 s) since the first pass end
    probe.send_pass_end(0.0, 0.0, math.pi / 2)
    rejected = probe.wait_for(lambda: [e for e in probe.events() if e['event'] == 'rejected'])
    assert 'outside' in rejected[-1]['reason'] or 'margin' in rejected[-1]['reason']
    assert not probe.messages('turn_path')


def test_a_next_pass_start_is_fitted_to_the_field_boundary_with_a_trailed_run_in(planner):
    node, probe = planner(**{'turn.type': 'auto', 'turn.width': 16.0,
                             'implement.type': 'trailed', 'implement.width': 6.0,
                             'implement.drawbar': 4.0})
    # The pass runs +y and ends at the origin; the next pass starts 4 m back
    # into the crop and 12 m to the left, 20 deg off parallel.
    gx, gy, gyaw = (float(v) for v in Pose2D(0.0, 0.0, math.pi / 2).apply(-4.0, 12.0, 2.8))
    goal = probe.create_publisher(PoseStamped, NEXT_PASS_START, LATCHED)
    goal.publish(_stamped(gx, gy, gyaw))
    _fence(probe, [(-40.0, -50.0), (40.0, -50.0), (40.0, 30.0), (-40.0, 30.0)])
    assert probe.wait_for(lambda: node._boundary is not None and node._next_start is not None)
    probe.send_pass_end(0.0, 0.0, math.pi / 2)
    path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
    xy = np.array([_pose_xy(p) for p in path.poses])
    assert xy[-1] == pytest.approx((gx, gy), abs=1e-9)
    # The run-out: the tractor first drives on along the pass (x = 0) for the
    # run-in the trailed implement needs (several metres), and the run-in
    # arrives along the next pass.
    ahead = xy[xy[:, 1] <= 3.0]
    assert np.all(np.abs(ahead[:np.argmax(ahead[:, 1]) + 1, 0]) < 1e-9)
    run_in = xy[-1] - xy[-5]
    assert math.remainder(math.atan2(run_in[1], run_in[0]) - gyaw, 2 * math.pi) == pytest.approx(
        0.0, abs=1e-6)
    assert xy[:, 1].max() < 30.0 - 0.3


def test_an_obstacle_in_the_field_boundary_makes_the_planner_turn_round_it(planner):
    # field_boundary's obstacles: the outer ring, closed by repeating its
    # first point, then a pole's ring, closed the same way (interface.FIELD_BOUNDARY).
    from headland_turns.core import footprint as fp
    from headland_turns.core.boundary import Boundary
    from headland_turns.core.config import request
    from headland_turns.core.headland import candidate_turns, fit_turn
    node, probe = planner(**{'turn.type': 'u', 'turn.width': 16.0,
                             'implement.type': 'mounted', 'implement.width': 16.0,
                             'implement.offset': 2.0})
    s = node._settings
    req, machine = request(s, 'left'), s.machine
    pass_end = Pose2D(0.0, 0.0, math.pi / 2)
    edge = [(-40.0, -50.0), (40.0, -50.0), (40.0, 40.0), (-40.0, 40.0)]
    # The same field in the turn frame (x along the pass, y to the left).
    field = shapely.Polygon([(-50.0, 40.0), (-50.0, -40.0), (40.0, -40.0), (40.0, 40.0)])
    first = fit_turn(req, machine, Boundary(field, s.boundary_margin)).turn
    # Without the pole the shortest candidate that fits is driven.
    pub = _fence(probe, edge + edge[:1])
    assert probe.wait_for(lambda: node._boundary is not None), 'no boundary'
    probe.send_pass_end(pass_end.x, pass_end.y, pass_end.yaw)
    planned = probe.wait_for(lambda: [e for e in probe.events() if e['event'] == 'planned'])
    assert planned[-1]['turn'] == first.kind
    # A pole where that turn's implement sweeps and a later candidate's does not.
    turns = [t for t, _, _ in candidate_turns(req, machine, Boundary(field))]
    later = turns[[t.kind for t in turns].index(first.kind) + 1]
    only_first = shapely.union_all(fp.sweep(first, machine).pieces('implement')).difference(
        shapely.union_all(fp.sweep(later, machine).pieces()).buffer(1.0)).intersection(
        shapely.box(-50.0, -40.0, -3.0, 40.0))
    assert not only_first.is_empty
    spot = only_first.representative_point()
    pole_here = shapely.Point(spot.x, spot.y).buffer(0.3, quad_segs=4)
    expected = fit_turn(req, machine, Boundary(
        shapely.Polygon(field.exterior.coords, [pole_here.exterior.coords]),
        s.boundary_margin)).turn
    assert expected.kind != first.kind
    wx, wy, _ = (float(v) for v in pass_end.apply(spot.x, spot.y, 0.0))
    pole = list(shapely.Point(wx, wy).buffer(0.3, quad_segs=4).exterior.coords)
    probe.clear()
    time.sleep(0.25)  # past pass_end.min_interval (0.2 s) since the first pass end
    _fence(probe, edge + edge[:1] + pole, pub=pub)
    assert probe.wait_for(lambda: node._boundary is not None
                          and len(node._boundary[1].interiors) == 1), 'no obstacle heard'
    probe.send_pass_end(pass_end.x, pass_end.y, pass_end.yaw)
    planned = probe.wait_for(lambda: [e for e in probe.events() if e['event'] == 'planned'])
    assert planned[-1]['turn'] == expected.kind
    # A pole ring left open is refused, saying why, and the planner forgets the
    # boundary rather than keep a stale one.
    _fence(probe, edge + edge[:1] + pole[:-1], pub=pub)
    assert probe.wait_for(lambda: node._boundary is None), 'a bad boundary was kept'
