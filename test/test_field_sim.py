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
The field simulator: its kinematic model and the node through real topics.

The model (``core.kinematic_model``) is checked against the steering equations
and exact solutions; the node against what it publishes and what the planner
receives (the runner, ``make run``: ``test_field_demo``).
"""

import ast
import math
import os
import pathlib
import subprocess
import sys
import threading
import time

from geometry_msgs.msg import PoseStamped
from hypothesis import given, settings, strategies as st
from nav_msgs.msg import Odometry
import numpy as np
import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from headland_turns.ros import interface
from headland_turns.core.kinematic_model import (
    Actuator, arc, closing_error, curvature_from_wheels, crossing, SimState, step,
    wheel_curvatures, wrap_angle)
from headland_turns.core.config import request, settings_from, with_defaults
from headland_turns.core.plan import plan_turn
from headland_turns.core.steering import Vehicle, wheel_angles
from headland_turns.ros.field_sim import FieldSim, PARAMETERS
from headland_turns.ros.interface import (
    SimFailed, SimFieldDone, SimPassEnd, SimReady, SimTurn)
from ros_harness import parameter_names
from test_closed_loop import drive_field, turns_of

ROOT = pathlib.Path(__file__).resolve().parents[1]
V = 2.0 * math.pi / 3.0
FAST = 8.0  # m/s: a 16 m U-turn in about 3 s


# -- the kinematic model ------------------------------------------------------

@pytest.mark.parametrize('model', ['I', 'II'])
def test_every_steered_wheel_names_the_curvature_its_angle_was_computed_from(model):
    vehicle = Vehicle(model)
    for kappa in np.linspace(-1 / 3.25, 1 / 3.25, 41):
        angles = wheel_angles(vehicle, kappa)[0]
        estimates = wheel_curvatures(vehicle, angles)
        assert len(estimates) == len(vehicle.steered_wheels)
        assert estimates == pytest.approx([kappa] * len(estimates), abs=1e-14)
        assert curvature_from_wheels(vehicle, angles) == pytest.approx(kappa, abs=1e-14)


def test_model_i_ignores_the_rear_wheels_and_model_ii_averages_all_four():
    angles = tuple(wheel_angles(Vehicle('I'), 0.2)[0][:2]) + (0.3, 0.3)
    assert curvature_from_wheels(Vehicle('I'), angles) == pytest.approx(0.2, abs=1e-14)
    k2 = wheel_curvatures(Vehicle('II'), angles)
    assert k2[:2] == pytest.approx((0.2, 0.2), abs=1e-14) and k2[2] < 0 and k2[3] < 0
    assert curvature_from_wheels(Vehicle('II'), angles) == pytest.approx(sum(k2) / 4)


@pytest.mark.parametrize('angles, reason', [
    ((math.pi / 2, 0.0, 0.0, 0.0), '90 deg'),
    ((0.0, math.radians(40.0), 0.0, 0.0), 'inside its own track'),
    ((float('nan'), 0.0, 0.0, 0.0), 'finite'),
])
def test_a_wheel_angle_beyond_the_geometry_is_refused(angles, reason):
    with pytest.raises(ValueError, match=reason):
        curvature_from_wheels(Vehicle('I'), angles)


def test_actuator_responses_exact_cases():
    assert Actuator().ideal and Actuator().respond(0.0, 0.4, 1e-3) == 0.4
    lag = Actuator(0.2)
    assert lag.respond(0.0, 1.0, 0.2) == pytest.approx(1.0 - math.exp(-1.0), abs=1e-15)
    rate = Actuator(0.0, 0.5)
    assert rate.respond(0.0, 0.3, 0.2) == pytest.approx(0.1, abs=1e-15)
    assert rate.respond(0.0, 0.3, 1.0) == 0.3
    both = Actuator(0.1, 0.5)   # rate-limited while the error exceeds 0.05 rad
    assert both.respond(0.0, 0.25, 0.4) == pytest.approx(0.2, abs=1e-15)
    expected = 0.25 - 0.05 * math.exp(-1.0)   # 0.4 s at the limit, then one tau of lag
    assert both.respond(0.0, 0.25, 0.5) == pytest.approx(expected, abs=1e-15)


@settings(max_examples=200, deadline=None)
@given(angle=st.floats(-0.6, 0.6), command=st.floats(-0.6, 0.6), t1=st.floats(0.0, 0.5),
       t2=st.floats(0.0, 0.5), tau=st.sampled_from([0.0, 0.05, 0.3]),
       rate=st.sampled_from([None, 0.2, 2.0]))
def test_actuator_response_is_exact_so_steps_compose(angle, command, t1, t2, tau, rate):
    act = Actuator(tau, rate)
    once = act.respond(angle, command, t1 + t2)
    twice = act.respond(act.respond(angle, command, t1), command, t2)
    assert once == pytest.approx(twice, abs=1e-12)
    if rate is not None:
        assert abs(once - angle) <= rate * (t1 + t2) + 1e-12
    # Never past the command.
    assert min(angle, command) - 1e-15 <= once <= max(angle, command) + 1e-15


def test_actuator_matches_a_fine_integration_of_its_equation():
    act = Actuator(0.15, 0.8)
    delta, dt = 0.0, 1e-6
    for i in range(1, 400001):
        delta += dt * max(-0.8, min(0.8, (0.5 - delta) / 0.15))
        if i % 100000 == 0:
            assert act.respond(0.0, 0.5, i * dt) == pytest.approx(delta, abs=2e-6)


@pytest.mark.parametrize('kwargs, reason', [
    (dict(time_constant=-0.1), '>= 0'),
    (dict(time_constant=float('nan')), 'finite'),
    (dict(max_rate=0.0), '> 0'),
    (dict(max_rate=float('inf')), 'finite'),
])
def test_bad_actuator_is_refused(kwargs, reason):
    with pytest.raises(ValueError, match=reason):
        Actuator(**kwargs)


def test_exact_arcs_close_a_circle_and_drive_a_line():
    vehicle = Vehicle('II')
    command = tuple(wheel_angles(vehicle, 1 / 3.25)[0])
    s = SimState(1.0, 2.0, 0.3)
    n = 1000
    for _ in range(n):
        s = step(vehicle, Actuator(), s, command, V, 2 * math.pi * 3.25 / V / n)
    assert (s.x, s.y) == pytest.approx((1.0, 2.0), abs=1e-9)
    assert s.yaw == pytest.approx(0.3 + 2 * math.pi, abs=1e-12)
    assert s.angles == command
    assert arc(0.0, 0.0, 0.5, 0.0, 10.0) == pytest.approx(
        (10 * math.cos(0.5), 10 * math.sin(0.5), 0.5), abs=1e-14)


def test_a_lagging_step_agrees_with_fine_substeps():
    vehicle = Vehicle('II')
    act = Actuator(0.1)
    command = tuple(wheel_angles(vehicle, 0.25)[0])
    coarse = fine = SimState(0.0, 0.0, 0.0)
    for _ in range(20):
        coarse = step(vehicle, act, coarse, command, V, 0.005)
        for _ in range(50):
            fine = step(vehicle, act, fine, command, V, 0.0001)
    assert (coarse.x, coarse.y, coarse.yaw) == pytest.approx((fine.x, fine.y, fine.yaw),
                                                             abs=1e-9)
    assert coarse.angles == pytest.approx(fine.angles, abs=1e-13)
    # A lag turns less than the command in the same time.
    ideal = SimState()
    for _ in range(20):
        ideal = step(vehicle, Actuator(), ideal, command, V, 0.005)
    assert 0.0 < coarse.yaw < ideal.yaw


def test_step_refuses_a_short_command():
    with pytest.raises(ValueError, match='4 wheel angles'):
        step(Vehicle('I'), Actuator(), SimState(), (0.0, 0.0), V, 0.005)


def test_closing_error_in_the_next_pass_frame_and_the_start_line_crossing():
    start = (0.0, 16.0, math.pi)   # a next pass driven along -x
    err = closing_error(start, 0.5, 16.1, math.pi + 0.01)
    assert err.along == pytest.approx(-0.5) and err.lateral == pytest.approx(-0.1)
    assert err.heading == pytest.approx(0.01)
    before = SimState(0.1, 16.2, -math.pi)
    after = SimState(-0.3, 16.0, -math.pi + 0.02)
    f, hit = crossing(start, before, after)
    assert f == pytest.approx(0.25) and hit.along == pytest.approx(0.0, abs=1e-15)
    assert hit.lateral == pytest.approx(-0.15) and hit.heading == pytest.approx(0.005)
    assert crossing(start, after, before) is None
    assert wrap_angle(-math.pi) == math.pi and wrap_angle(3 * math.pi + 0.1) == pytest.approx(
        -math.pi + 0.1)


# -- the node -------------------------------------------------------------------

class Recorder(Node):
    """Record odom, sim_pose, joint_states, /clock and the pass ends the planner receives."""

    def __init__(self, context, namespace):
        super().__init__('recorder', namespace=namespace, context=context)
        self.lock = threading.Lock()
        self.got = {'odom': [], 'sim_pose': [], 'joint_states': [], '/clock': [],
                    'pass_end': []}
        for topic, msg_type in (('odom', Odometry), ('sim_pose', PoseStamped),
                                ('joint_states', JointState), ('/clock', Clock),
                                ('pass_end', PoseStamped)):
            self.create_subscription(msg_type, topic, self._keep(topic),
                                     interface.TRACK_RECORDER)

    def _keep(self, topic):
        def keep(msg):
            with self.lock:
                self.got[topic].append(msg)
        return keep


def _ns(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


def _yaw(q):
    return math.atan2(2 * q.w * q.z, 1 - 2 * q.z ** 2)


def _recorded_field(ros, complete, planner, sim):
    """
    Work a field with a ``Recorder`` alongside; return (events, what it recorded).

    ``complete(got, end_ns)`` tells when the recorder has everything up to the
    field's end at ``end_ns`` (sim time).
    """
    recorders = []

    def recorder(context, ns):
        recorders.append(Recorder(context, ns))
        return recorders[-1]

    def recorded_all(nodes):
        done = [e for e in list(nodes[2].events) if e['event'] == SimFieldDone.EVENT]
        with recorders[0].lock:
            return bool(done) and complete(recorders[0].got,
                                           round(done[0]['sim_time'] * 1e9))

    events, _ = drive_field(ros, planner=planner, sim=sim, extra_nodes=[recorder],
                            until=recorded_all)
    with recorders[0].lock:
        return events, {k: list(v) for k, v in recorders[0].got.items()}


def test_a_field_in_sim_time_publishes_consistent_odometry_pass_ends_and_events(ros):
    def complete(got, end_ns):
        # The last /clock is the field's end: everything before it has come
        # too (one publisher's messages arrive in order; odom, sim_pose and
        # /clock are published together at the end).
        return bool(got['/clock'] and got['odom'] and got['sim_pose']) and (
            _ns(got['/clock'][-1].clock) == end_ns)

    events, got = _recorded_field(ros, complete, planner={'turn.type': 'u', 'turn.width': 16.0},
                                  sim={'sim.wait_for_observer': True})
    turns = turns_of(events)
    assert [e['event'] for e in events] == [k.EVENT for k in (
        SimReady, SimPassEnd, SimTurn, SimPassEnd, SimTurn, SimPassEnd, SimFieldDone)]
    # The planner got one pass end per turn, the poses the simulator reports.
    assert len(got['pass_end']) == 2
    for msg, turn in zip(got['pass_end'], turns):
        assert msg.header.frame_id == 'odom'
        x, y, yaw = turn['pass_end']
        assert (msg.pose.position.x, msg.pose.position.y) == pytest.approx((x, y), abs=1e-12)
        assert wrap_angle(_yaw(msg.pose.orientation) - yaw) == pytest.approx(0.0, abs=1e-12)
    # Each pass is 4 m long, measured from where the tractor met the next pass's line.
    ends = [e['pose'] for e in events if e['event'] == SimPassEnd.EVENT]
    assert ends[0][:2] == pytest.approx([4.0, 0.0], abs=1e-9)
    for turn, end in zip(turns, ends[1:]):
        sx, sy, syaw = turn['next_pass_start']
        err = closing_error((sx, sy, syaw), *end)
        assert err.along == pytest.approx(4.0, abs=1e-6)
        assert err.lateral == pytest.approx(turn['lateral_error'], abs=1e-6)
    # Sim time: 12 m of passes and two turns, each crossed 'time_error' late.
    done = events[-1]
    expected = 12.0 / V + sum(t['duration'] + t['time_error'] for t in turns)
    assert done['sim_time'] == pytest.approx(expected, abs=1e-6)
    # odom and sim_pose: the same poses, stamped with /clock, at 50 Hz of sim time
    # and, in a turn, at every control period too (a planner may follow odom).
    odom, poses, clock = got['odom'], got['sim_pose'], got['/clock']
    expected = done['sim_time'] * 50 + sum(t['setpoints'] for t in turns)
    assert len(odom) == len(poses) == pytest.approx(expected, rel=0.02)
    stamps = [_ns(m.header.stamp) for m in odom]
    assert stamps == sorted(stamps) and stamps == [_ns(m.header.stamp) for m in poses]
    clocks = [_ns(m.clock) for m in clock]
    assert clocks == sorted(clocks) and clocks[0] == 0
    assert clocks[-1] == round(done['sim_time'] * 1e9) and stamps[-1] <= clocks[-1]
    for o, p in zip(odom, poses):
        assert o.header.frame_id == p.header.frame_id == 'odom'
        assert o.child_frame_id == 'base_link'
        assert o.pose.pose == p.pose
        assert o.twist.twist.linear.x == pytest.approx(V)
        assert abs(o.twist.twist.angular.z) <= V / 3.25 * (1 + 1e-9)
    # The U-turn reaches 1/Rmin at a single point (P1), between two samples.
    assert max(abs(o.twist.twist.angular.z) for o in odom) == pytest.approx(V / 3.25, rel=1e-4)


def test_odom_through_a_gnss_like_receiver_and_the_wheel_angles_on_joint_states(ros):
    def complete(got, end_ns):
        return bool(got['sim_pose']) and _ns(got['sim_pose'][-1].header.stamp) == end_ns

    sigma, heading_sigma = 0.02, 0.004
    sensor = {'sensor.position_sigma': sigma, 'sensor.heading_sigma': heading_sigma,
              'sensor.rate': 10.0, 'sensor.latency': 0.1, 'sensor.seed': 7}
    events, got = _recorded_field(ros, complete, planner={'turn.type': 'u', 'turn.width': 16.0},
                                  sim=dict(sensor, **{'sim.wait_for_observer': True,
                                                      'field.passes': 2}))
    assert events[-1]['event'] == SimFieldDone.EVENT
    odom = got['odom']
    # One fix every 0.1 s of sim time on the receiver's own clock, taken at the
    # first simulator step due (steps are 5 ms, and a pass end lands between
    # them), each published once, 0.1 s after it was taken.
    stamps = np.array([_ns(m.header.stamp) for m in odom])
    gaps = np.diff(stamps)
    assert np.all(np.abs(gaps - 100_000_000) < 5_000_000), sorted(set(gaps.tolist()))
    assert np.mean(gaps) == pytest.approx(1e8, rel=1e-3)
    assert stamps[0] <= 5_000_000
    end_ns = round(events[-1]['sim_time'] * 1e9)
    assert end_ns - 205_000_000 < stamps[-1] <= end_ns - 100_000_000
    # Each fix is the truth at its stamp plus noise of the given spread.  The
    # truth (sim_pose, every 20 ms) is interpolated: 0.07 mm off on the tightest arc.
    t_true = np.array([_ns(m.header.stamp) for m in got['sim_pose']], dtype=float)
    x_true = np.array([m.pose.position.x for m in got['sim_pose']])
    y_true = np.array([m.pose.position.y for m in got['sim_pose']])
    yaw_true = np.unwrap([_yaw(m.pose.orientation) for m in got['sim_pose']])
    dx = np.array([m.pose.pose.position.x for m in odom]) - np.interp(stamps, t_true, x_true)
    dy = np.array([m.pose.pose.position.y for m in odom]) - np.interp(stamps, t_true, y_true)
    dyaw = np.array([wrap_angle(_yaw(m.pose.pose.orientation) - yaw)
                     for m, yaw in zip(odom, np.interp(stamps, t_true, yaw_true))])
    assert len(odom) > 100
    for err, spread in ((dx, sigma), (dy, sigma), (dyaw, heading_sigma)):
        assert np.std(err) == pytest.approx(spread, rel=0.25)
        assert abs(np.mean(err)) < 4 * spread / math.sqrt(len(err))
    # The steering angle sensor: the steered wheels' actual angles, with sim_pose.
    joints = got['joint_states']
    pose_stamps = [_ns(m.header.stamp) for m in got['sim_pose']]
    assert [_ns(m.header.stamp) for m in joints] == pose_stamps
    assert all(list(m.name) == ['front_left_steering_joint', 'front_right_steering_joint',
                                'rear_left_steering_joint', 'rear_right_steering_joint']
               for m in joints)
    # The U-turn reaches 1/Rmin at P1 only, between two samples: its inner front wheel.
    peak = max(max(abs(a) for a in m.position) for m in joints)
    assert peak == pytest.approx(float(np.max(np.abs(wheel_angles(Vehicle('II'),
                                                                  1 / 3.25)))), rel=0.01)


def test_the_real_time_factor_paces_sim_time(ros):
    events, _ = drive_field(
        ros, planner={'turn.type': 'u', 'turn.speed': FAST, 'vehicle.max_steering_rate': 5.0},
        sim={'field.passes': 2, 'field.speed': FAST, 'sim.real_time_factor': 2.0})
    (turn,) = turns_of(events)
    done = events[-1]
    assert done['wall_time'] >= 0.95 * done['sim_time'] / 2.0
    assert abs(turn['lateral_error']) < 0.05


class ExecutorStall(Node):
    """
    Block the executor it spins on for ``STALL`` s, ``STALL_AFTER`` s into the first turn.

    Planner and simulator spin on that executor too: for that long neither
    runs, as on a loaded machine, while the middleware keeps receiving.
    """

    def __init__(self, context, namespace):
        super().__init__('stall', namespace=namespace, context=context)
        self.stalled = False
        self._timer = None
        self.create_subscription(String, interface.TURN_STATUS_TOPIC, self._on_status,
                                 interface.EVENTS)

    def _on_status(self, msg):
        event = interface.read_status(msg)
        if isinstance(event, interface.TurnStarted) and self._timer is None:
            self._timer = self.create_timer(STALL_AFTER, self._stall)

    def _stall(self):
        self._timer.cancel()
        self.stalled = True
        time.sleep(STALL)


STALL = 0.3          # s: what a loaded 2-core machine can do to a process
STALL_AFTER = 2.5    # s into the turn: where its curvature falls fastest
WALL_SPEED = 3.0     # m/s: a brisk headland turn, 8 s on the wall clock


def held_heading_change(turn, gap: float) -> float:
    """
    Return the most heading (rad) holding one setpoint ``gap`` s can cost in ``turn``.

    The tractor drives the held curvature while the plan's moves on: the
    worst window of the turn, max over t0 of v * integral |k(t0) - k(t)| dt.
    """
    dt = 0.002
    kappa = turn.at_t(np.arange(0.0, turn.duration, dt)).kappa
    n = max(1, round(gap / dt))
    windows = np.lib.stride_tricks.sliding_window_view(kappa, n)
    return float(np.max(np.sum(np.abs(windows - windows[:, :1]), axis=1)) * dt * turn.speed)


def test_in_wall_time_the_tractor_follows_the_stream_through_a_stall(ros):
    planner = {'use_sim_time': False, 'turn.type': 'u', 'turn.speed': WALL_SPEED}
    events, nodes = drive_field(
        ros, planner=planner,
        sim={'field.passes': 2, 'field.speed': WALL_SPEED, 'sim.publish_clock': False},
        extra_nodes=[ExecutorStall])
    (turn,) = turns_of(events)
    assert nodes[-1].stalled
    assert [e['event'] for e in events] == [k.EVENT for k in (
        SimReady, SimPassEnd, SimTurn, SimPassEnd, SimFieldDone)]
    assert events[0]['clock'] == 'wall'
    assert all(math.isfinite(turn[k])
               for k in ('lateral_error', 'heading_error', 'time_error', 'max_setpoint_gap'))
    # The stall held a setpoint at least that long: the tractor drove on with
    # it (all of the stall: a simulator that drove only its last ten steps
    # put the tractor behind the stream, 2.9 m and 37 deg off at review), and
    # the stream, indexed by time, then went on from where the plan is.  So
    # the closing error is what holding setpoints cost: in heading at most the
    # longest hold's worst case, twice over (a loaded machine adds holds of
    # its own); laterally that heading, turning the rest of the turn about
    # where it was held, times the turn's extent along the pass, and the
    # drift during the hold.  Seen here: 2.2-2.5 deg and 0.23-0.26 m against
    # bounds of 5.3-5.8 deg and 0.69-0.75 m.
    gap = turn['max_setpoint_gap']
    assert gap >= STALL
    planned = plan_turn(request(settings_from(with_defaults(planner)), 'left'))
    heading = 2.0 * held_heading_change(planned, gap) + math.radians(0.5)
    x_min, x_max = planned.x_range()
    assert abs(turn['heading_error']) < heading
    assert abs(turn['lateral_error']) < heading * (x_max - x_min + WALL_SPEED * gap) + 0.05
    # Not lockstep: the planner's own timer paces the stream (a late one skips
    # periods), one setpoint a period at most, and the straight-ahead one.
    nominal = turn['duration'] * 50.0
    assert 0.5 * nominal < turn['setpoints'] <= nominal + 2


def test_a_pass_end_the_planner_rejects_fails_the_field_with_its_reason(ros):
    events, _ = drive_field(ros, planner={'turn.type': 'u', 'pass_end.min_interval': 1000.0})
    assert events[-1]['event'] == SimFailed.EVENT
    assert 'rejected pass end 2' in events[-1]['reason']
    assert 'min_interval' in events[-1]['reason']
    assert len([e for e in events if e['event'] == SimTurn.EVENT]) == 1


def test_parameters_are_validated_at_start_and_at_run_time(ros):
    with pytest.raises(ValueError, match='steering model'):
        FieldSim(context=ros.context, namespace='/bad',
                 parameter_overrides=[Parameter('vehicle.model', value='III')])
    with pytest.raises(ValueError, match='field.frame_id'):
        FieldSim(context=ros.context, namespace='/bad',
                 parameter_overrides=[Parameter('field.frame_id', value=' ')])
    sim = ros.add(FieldSim(context=ros.context, namespace='/params'))
    try:
        assert sim.set_parameters([Parameter('actuator.time_constant', value=0.2)])[0].successful
        result = sim.set_parameters([Parameter('field.passes', value=3)])[0]
        assert not result.successful and 'restart' in result.reason
        result = sim.set_parameters([Parameter('actuator.time_constant', value=-1.0)])[0]
        assert not result.successful
        assert sim.get_parameter('actuator.time_constant').value == 0.2
    finally:
        ros.remove(sim)


@pytest.mark.ros
def test_invalid_parameters_exit_2_with_the_reason():
    res = subprocess.run([sys.executable, '-m', 'headland_turns.ros.field_sim', '--ros-args',
                          '-p', 'vehicle.model:=III', '-r', '__ns:=/bad'],
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2
    assert 'invalid parameters' in res.stdout and 'steering model' in res.stdout


# -- packaging -----------------------------------------------------------------

def test_the_field_sim_parameter_file_names_only_declared_parameters():
    declared = {name for name, *_ in PARAMETERS}
    names = parameter_names(ROOT / 'config' / 'field_sim.yaml')
    assert names and names <= declared
    # What the simulator takes from the planner's file: the vehicle and the rate.
    planner = parameter_names(ROOT / 'config' / 'planner.yaml')
    assert {'vehicle.model', 'vehicle.ltf', 'vehicle.ltr', 'vehicle.btf', 'vehicle.btr',
            'stream.control_rate'} <= planner & declared


def test_the_simulator_starts_without_loading_scipy():
    # Its start-up stays light: scipy's solvers load only where a turn is
    # solved for (core.solvers), and the suite starts the simulator often.
    code = ('import sys, headland_turns.ros.field_sim; '
            'print(sorted(m for m in sys.modules if m.split(".")[0] == "scipy"))')
    res = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)), timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == '[]', res.stdout


def test_setup_installs_the_field_sim_script():
    tree = ast.parse((ROOT / 'setup.py').read_text())
    scripts = [ast.literal_eval(k.value)['console_scripts'] for n in ast.walk(tree)
               if isinstance(n, ast.Call) for k in n.keywords if k.arg == 'entry_points']
    assert 'field_sim = headland_turns.ros.field_sim:main' in scripts[0]


def test_the_launch_file_starts_the_planner_and_the_simulator_on_one_clock():
    path = ROOT / 'launch' / 'field_demo.launch.py'
    source = path.read_text(encoding='utf-8')
    tree = ast.parse(source)
    compile(source, str(path), 'exec')
    assert any(isinstance(n, ast.FunctionDef) and n.name == 'generate_launch_description'
               for n in tree.body)
    nodes = [n for n in ast.walk(tree) if isinstance(n, ast.Call)
             and getattr(n.func, 'id', None) == 'Node']
    kwargs = [{k.arg: k.value for k in n.keywords} for n in nodes]
    assert [ast.literal_eval(k['executable']) for k in kwargs] == ['planner', 'field_sim']
    assert all(ast.literal_eval(k['package']) == 'headland_turns' for k in kwargs)
    planner_params, sim_params = (ast.unparse(k['parameters']) for k in kwargs)
    assert "'use_sim_time': sim_time" in planner_params
    assert "'follow.odometry': ParameterValue(LaunchConfiguration('follow')" in planner_params
    assert "'vehicle.steering_lag'" in planner_params
    assert "'sim.publish_clock': sim_time" in sim_params
    assert sim_params.startswith('[params_file, ')
    assert "os.path.join(config, 'planner.yaml')" in source
    assert "os.path.join(config, 'field_sim.yaml')" in source
