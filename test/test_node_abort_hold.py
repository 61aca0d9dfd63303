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
An aborted turn holds its stop, through real topics, tick by tick in sim time.

The test owns /clock and steps it one control period at a time, waiting for
the planner's setpoint of each tick (a lockstep like field_sim's), so every
count below is exact: one setpoint a tick while a stop is held, none after a
reset.  Odometry is stamped on the same simulated clock.
"""

import math
import time

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from diagnostic_msgs.msg import DiagnosticStatus
from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.ros import interface
from headland_turns.ros.interface import (
    TurnAborted, TurnPlanned, TurnRejected, TurnReplaced, TurnStarted)
from ros_harness import odometry, PlannerStarter

pytestmark = pytest.mark.ros

SPEED = 4.0
RATE = 50.0
PERIOD_NS = 20_000_000
T0 = 100 * 10**9          # the simulated clock at the pass end, ns
PASS_END = Pose2D(10.0, -3.0, 0.6)
#: Ticks driven on the path before the abort: 3.2 m in, in the first arc's
#: transition, where the curvature commanded (0.21 1/m) steers well off 0.
ON_PATH = 40
#: Ticks the stop is counted over while held.
HELD = 25


@pytest.fixture
def planner(ros):
    """Start a sim-time, odometry-following planner; return (node, probe, lockstep)."""
    starter = PlannerStarter(ros, 'hold', {
        'use_sim_time': True, 'turn.type': 'u', 'turn.speed': SPEED, 'turn.side': 'left',
        'stream.control_rate': RATE, 'vehicle.max_steering_rate': 5.0,
        'follow.odometry': True, 'follow.odom_timeout': 0.5, 'follow.max_offset': 0.5,
        'follow.identify': False})   # scripted odometry: no machine to identify

    def make():
        node, probe = starter()
        lockstep = Lockstep(node, probe)
        assert probe.wait_for(lambda: probe.odom_pub.get_subscription_count() > 0)
        assert probe.wait_for(lambda: lockstep.clock_pub.get_subscription_count() > 0)
        return node, probe, lockstep

    yield make
    starter.close()


class Lockstep:
    """The test's simulated clock and odometry, and the planner's answer to each tick."""

    def __init__(self, node, probe):
        self.node, self.probe = node, probe
        self.clock_pub = probe.create_publisher(
            Clock, interface.CLOCK, QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.turn = plan_turn(TurnRequest('u', 16.0, 3.25, SPEED, 'left'))
        self.now_ns = None

    def set_clock(self, ns):
        """Publish /clock ``ns`` until the planner's clock reads it (/clock is best effort)."""
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = ns // 10**9, ns % 10**9
        for _ in range(100):
            self.clock_pub.publish(msg)
            if self.probe.wait_for(lambda: self.node.get_clock().now().nanoseconds == ns,
                                   timeout=0.1):
                self.now_ns = ns
                return
        raise AssertionError(f'the planner never read /clock {ns} ns')

    def odom_at(self, s, offset=0.0):
        """Publish the machine's odometry at arc length ``s`` (``offset`` m left), stamped now."""
        p = self.turn.at_s(np.array([s]))
        h = float(p.heading[0])
        lx, ly = float(p.x[0]) - offset * math.sin(h), float(p.y[0]) + offset * math.cos(h)
        x, y, yaw = PASS_END.apply(lx, ly, h)
        msg = odometry(x, y, yaw, SPEED, 'map', Clock().clock)
        msg.header.stamp.sec, msg.header.stamp.nanosec = (self.now_ns // 10**9,
                                                          self.now_ns % 10**9)
        self.probe.odom_pub.publish(msg)

    def tick(self, s=None, offset=0.0):
        """Step the clock one period (odometry at ``s`` first); return that tick's reference."""
        count = len(self.refs())
        ns = self.now_ns + PERIOD_NS
        if s is not None:
            self.now_ns = ns      # odometry of this instant, before its clock
            self.odom_at(s, offset)
        self.set_clock(ns)
        assert self.probe.wait_for(lambda: len(self.refs()) > count, timeout=5.0), \
            f'no setpoint for the tick at {ns} ns'
        return self.refs()[count]

    def refs(self):
        return self.probe.messages(interface.REFERENCE)

    def start_turn(self):
        """Show the machine at the turn's start and send pass ends until one is planned."""
        probe = self.probe
        for _ in range(20):
            self.odom_at(0.0)
            answered = len(probe.events()) + 1
            probe.send_pass_end(PASS_END.x, PASS_END.y, PASS_END.yaw)
            assert probe.wait_for(lambda: len(probe.events()) >= answered), 'no answer'
            last = probe.events()[answered - 1]
            # Refused only while the latest odometry is not read yet.
            if last['event'] == TurnPlanned.EVENT:
                return last
            assert last['event'] == TurnRejected.EVENT and 'odometry' in last['reason'], last
            time.sleep(0.05)
        raise AssertionError(f'refused twenty times: {last}')

    def drive_then_leave_the_path(self):
        """Start a turn at T0, drive ON_PATH ticks along it, then one 1 m off: the abort."""
        self.set_clock(T0)
        self.start_turn()
        for k in range(1, ON_PATH + 1):
            ref = self.tick(SPEED * k / RATE)
            assert ref.twist.linear.x == SPEED
        abort = self.tick(SPEED * (ON_PATH + 1) / RATE, offset=1.0)
        assert abort.twist.linear.x == 0.0
        aborted = self.probe.wait_for_event(TurnAborted)
        assert aborted and 'follow.max_offset' in aborted[0]['reason']
        return len(self.refs()) - 1      # the index of the abort's setpoint

    def reset(self):
        """Call the planner's reset service; return its response."""
        client = self.probe.create_client(Trigger, interface.RESET)
        try:
            assert client.wait_for_service(timeout_sec=10.0)
            future = client.call_async(Trigger.Request())
            assert self.probe.wait_for(future.done, timeout=10.0), 'reset never answered'
            return future.result()
        finally:
            self.probe.destroy_client(client)


def _ns(msg):
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec


def _diagnostics(probe, node):
    return [m.status[0] for m in probe.messages(interface.DIAGNOSTICS)
            if m.status and m.status[0].hardware_id == node.get_name()]


def _last_diagnostic(probe, node, level, text):
    """Wait for this planner's latest diagnostic to be at ``level`` and say ``text``."""
    def latest():
        st = _diagnostics(probe, node)
        return st and st[-1].level == level and text in st[-1].message and st[-1]
    return probe.wait_for(latest, timeout=5.0)


def test_an_abort_streams_the_held_stop_at_every_tick_until_reset(planner):
    node, probe, lockstep = planner()
    first = lockstep.drive_then_leave_the_path()
    stop_ns = _ns(lockstep.refs()[first])
    for k in range(1, HELD + 1):
        ref = lockstep.tick()
        assert ref.twist.linear.x == 0.0 and ref.twist.angular.z == 0.0
        assert _ns(ref) == stop_ns + k * PERIOD_NS     # one a tick, stamped with it
    refs = lockstep.refs()
    assert len(refs) == first + 1 + HELD
    # Every setpoint topic streams the stop, the angles held where they were.
    n = len(refs)
    for topic in (interface.COMMANDS, interface.ACKERMANN, interface.WHEEL_TOPICS['fl']):
        assert probe.wait_for(lambda: len(probe.messages(topic)) == n), topic
    cmds = [tuple(m.data) for m in probe.messages(interface.COMMANDS)]
    assert len(set(cmds[first:])) == 1 and abs(cmds[first][0]) > 0.05
    assert cmds[first] == cmds[first - 1]   # no steering lag: the last streamed angles
    acks = probe.messages(interface.ACKERMANN)[first:]
    assert all(a.drive.speed == 0.0 for a in acks)
    assert len({a.drive.steering_angle for a in acks}) == 1 and acks[0].drive.steering_angle
    fl = [m.data for m in probe.messages(interface.WHEEL_TOPICS['fl'])[first:]]
    assert fl == [cmds[first][0]] * (HELD + 1)

    held = _last_diagnostic(probe, node, DiagnosticStatus.ERROR, 'holding a stop')
    assert held and 'follow.max_offset' in held.message
    values = {kv.key: kv.value for kv in held.values}
    assert values['holding_stop'] == 'true' and 'follow.max_offset' in values['abort_reason']

    answer = lockstep.reset()
    assert answer.success and 'released the stop held since turn 1' in answer.message
    assert _last_diagnostic(probe, node, DiagnosticStatus.OK, 'its stop reset')
    # Idle: the clock goes on, nothing streams (each held tick above was
    # answered within milliseconds; these wait 0.1 s each).
    for _ in range(10):
        lockstep.set_clock(lockstep.now_ns + PERIOD_NS)
        time.sleep(0.1)
    assert len(lockstep.refs()) == n
    again = lockstep.reset()
    assert not again.success and 'nothing to reset' in again.message


def test_a_new_pass_end_ends_the_held_stop_with_a_new_turn(planner):
    node, probe, lockstep = planner()
    first = lockstep.drive_then_leave_the_path()
    for _ in range(5):
        assert lockstep.tick().twist.linear.x == 0.0
    # A pass end refused (the machine is far from that turn's start) leaves
    # the stop held.
    answered = len(probe.events()) + 1
    probe.send_pass_end(PASS_END.x, PASS_END.y, PASS_END.yaw)
    assert probe.wait_for(lambda: len(probe.events()) >= answered), 'no answer'
    rejected = probe.events()[answered - 1]
    assert rejected['event'] == TurnRejected.EVENT and 'turn\'s start' in rejected['reason']
    assert lockstep.tick().twist.linear.x == 0.0
    assert _last_diagnostic(probe, node, DiagnosticStatus.ERROR, 'holding a stop')
    # An accepted one starts turn 2, streaming at speed again; the aborted
    # turn had ended, so nothing is 'replaced'.
    planned = lockstep.start_turn()
    assert planned['turn_number'] == 2
    start = probe.wait_for_event(TurnStarted, count=2)[1]['start_stamp']
    start_ns = start['sec'] * 10**9 + start['nanosec']
    assert start_ns == lockstep.now_ns
    for k in range(1, 6):
        assert lockstep.tick(SPEED * k / RATE).twist.linear.x == SPEED
    # The abort's stop, 6 held, then turn 2's first setpoint (at the same
    # instant as the last stop: the pass end came after that tick) and 5 more.
    refs = lockstep.refs()
    assert len(refs) == first + 7 + 1 + 5
    assert all(r.twist.linear.x == 0.0 for r in refs[first:first + 7])
    assert all(r.twist.linear.x == SPEED for r in refs[first + 7:])
    assert _ns(refs[first + 7]) == start_ns
    assert [e for e in probe.events() if e['event'] == TurnReplaced.EVENT] == []
    assert _last_diagnostic(probe, node, DiagnosticStatus.OK, 'streaming')
    answer = lockstep.reset()
    assert not answer.success and 'turn 2 is streaming' in answer.message
