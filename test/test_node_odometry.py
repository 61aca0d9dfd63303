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

"""Odometry-indexed setpoints through real topics: follow the machine, not the clock."""

import math
import time

import numpy as np
import pytest

from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.ros.interface import (
    TurnAborted, TurnCompleted, TurnPlanned, TurnRejected, TurnStarted)
from ros_harness import odometry, PlannerStarter

pytestmark = pytest.mark.ros

SPEED = 4.0
#: Odometry older than this stops a turn, s: far longer than a loaded machine
#: delays the probe's 50 Hz odometry, far shorter than the 10 s a stale pose is old.
ODOM_TIMEOUT = 2.0
PASS_END = Pose2D(10.0, -3.0, 0.6)


@pytest.fixture
def planner(ros):
    """Start odometry-following planners; each call returns (node, probe)."""
    starter = PlannerStarter(ros, 'odo', {
        'turn.type': 'u', 'turn.speed': SPEED, 'turn.side': 'left',
        'vehicle.max_steering_rate': 5.0, 'follow.odometry': True,
        'follow.odom_timeout': ODOM_TIMEOUT, 'follow.max_offset': 0.5,
        # The probe's odometry replays the plan whatever is commanded: there is
        # no machine to identify (the simulator drives the identifying follower:
        # test_follow_closed_loop, test_follow_untold).
        'follow.identify': False})

    def start(**params):
        node, probe = starter(**params)
        probe.wait_for(lambda: probe.odom_pub.get_subscription_count() > 0)
        return node, probe

    yield start
    starter.close()


def _ns(stamp):
    return stamp.sec * 10**9 + stamp.nanosec


def _turn():
    return plan_turn(TurnRequest('u', 16.0, 3.25, SPEED, 'left'))


def _send_odom_at(probe, turn, s, speed, offset=0.0, frame_id='map', age=0.0):
    """Publish the machine's odometry at ``s`` now, and every 20 ms until the next."""
    p = turn.at_s(np.array([s]))
    h = float(p.heading[0])
    lx, ly = float(p.x[0]) - offset * math.sin(h), float(p.y[0]) + offset * math.cos(h)
    x, y, yaw = PASS_END.apply(lx, ly, h)
    stamp = probe.get_clock().now().to_msg()   # restamped at every publication
    probe.keep_publishing_odom(odometry(x, y, yaw, speed, frame_id, stamp), age)


def _pass_end(probe):
    probe.send_pass_end(PASS_END.x, PASS_END.y, PASS_END.yaw)


def _show_then_pass_end(probe, turn, retry=('no odometry',), **kwargs):
    """Show the machine at the turn's start; send pass ends until one is not refused so."""
    # Odometry and pass_end are two topics, not ordered with each other: on a
    # loaded machine the pass end can be read before the latest odometry,
    # however long before it was sent.  Repeated (as real odometry is), the
    # pose is there for the next try; it goes on until the test sends the next.
    _send_odom_at(probe, turn, 0.0, SPEED, **kwargs)
    for _ in range(20):
        answered = len(probe.events()) + 1
        _pass_end(probe)
        assert probe.wait_for(lambda: len(probe.events()) >= answered), 'no answer'
        last = probe.events()[answered - 1]
        if not (last['event'] == TurnRejected.EVENT and any(r in last['reason'] for r in retry)):
            return last
        time.sleep(0.05)
    raise AssertionError(f'refused twenty times: {last}')


def _start_following(probe, turn):
    """Show the machine at the turn's start, send the pass end, wait for the start."""
    # Refused only for odometry not read yet (none, or the last test's pose).
    assert _show_then_pass_end(probe, turn, retry=('odometry',))['event'] == TurnPlanned.EVENT
    assert probe.wait_for_event(TurnStarted)


@pytest.mark.parametrize('how, reason', [
    ('none', 'no odometry'),
    ('stale', 'old'),
    ('frame', 'frame'),
    ('far', 'follow.max_offset'),
])
def test_refuses_to_start_without_fresh_odometry_on_the_path(planner, how, reason):
    node, probe = planner()
    turn = _turn()
    if how == 'none':
        _pass_end(probe)
        answer = probe.wait_for_event(TurnRejected)[0]
    else:
        answer = _show_then_pass_end(probe, turn, offset=2.0 if how == 'far' else 0.0,
                                     frame_id='odom' if how == 'frame' else 'map',
                                     age=5.0 * ODOM_TIMEOUT if how == 'stale' else 0.0)
    assert answer['event'] == TurnRejected.EVENT and reason in answer['reason']
    # Nothing streams for it: a good start's first setpoint is the first
    # message on reference (one publisher's messages arrive in order).
    _start_following(probe, turn)
    start = probe.wait_for_event(TurnStarted)[0]['start_stamp']
    refs = probe.wait_for(lambda: probe.messages('reference'))
    assert refs[0].header.stamp.sec * 10**9 + refs[0].header.stamp.nanosec >= (
        start['sec'] * 10**9 + start['nanosec'])


def test_setpoints_follow_the_measured_progress_and_complete_at_the_end(planner):
    node, probe = planner()
    turn = _turn()
    _start_following(probe, turn)
    # The machine drives at half the planned speed: the clock would finish
    # the turn at its duration, the odometry-indexed stream must not.
    t0 = time.monotonic()
    s = 0.0
    while s < turn.length:
        s = min(turn.length, 0.5 * SPEED * (time.monotonic() - t0))
        _send_odom_at(probe, turn, s, 0.5 * SPEED)
        time.sleep(0.01)
        if time.monotonic() - t0 > turn.duration * 1.2 and s < turn.length:
            assert not probe.wait_for_event(TurnCompleted, timeout=0.01), \
                'completed by the clock, not by progress'
    done = probe.wait_for_event(TurnCompleted, timeout=5)
    elapsed = time.monotonic() - t0
    assert done, probe.events()
    assert elapsed > 1.8 * turn.duration
    refs = probe.messages('reference')
    kappa = np.array([r.twist.angular.z / r.twist.linear.x for r in refs[:-1]])
    assert np.max(np.abs(kappa)) == pytest.approx(1 / 3.25, rel=0.02)
    assert refs[-1].twist.angular.z == 0.0


def test_odometry_lost_mid_turn_aborts_with_a_stop_and_the_angle_held(planner):
    # The follower previews the plan by the odometry's age at its speed: a
    # short timeout keeps the held angle in the first arc, where it is far
    # from 0 (2 s of silence would preview it onto the straight between arcs).
    node, probe = planner(**{'follow.odom_timeout': 0.5})
    turn = _turn()
    _start_following(probe, turn)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:  # into the first transition, then silence
        _send_odom_at(probe, turn, SPEED * (time.monotonic() - t0), SPEED)
        time.sleep(0.01)
    probe.keep_publishing_odom(None)
    aborted = probe.wait_for_event(TurnAborted, timeout=10.0)
    assert aborted and 'old' in aborted[0]['reason']
    time.sleep(0.5)   # the stop is held meanwhile, at the control rate
    # A next turn's first setpoint marks the end of this one's stream: every
    # setpoint before it (one publisher's messages arrive in order) is this
    # turn's: what it streamed, then its stop held.  Never the rest blind.
    _start_following(probe, turn)
    second = probe.wait_for_event(TurnStarted, count=2)[1]['start_stamp']
    second_ns = second['sec'] * 10**9 + second['nanosec']

    def before_second(topic):
        got = probe.wait_for(lambda: [m for m in probe.messages(topic)
                                      if _ns(m.header.stamp) >= second_ns])
        assert got, f'no {topic} of the second turn'
        return [m for m in probe.messages(topic) if _ns(m.header.stamp) < second_ns]

    refs, acks = before_second('reference'), before_second('ackermann_cmd')
    first = next(i for i, r in enumerate(refs) if r.twist.linear.x == 0.0)
    assert first > 0 and all(r.twist.linear.x > 0.0 for r in refs[:first])
    assert all(r.twist.linear.x == 0.0 and r.twist.angular.z == 0.0 for r in refs[first:])
    # Held from the abort to the next turn: one stop a period.  On the wall
    # clock of a shared machine a late timer skips periods, so the count is
    # only bounded (test_node_abort_hold counts it exactly, in sim time);
    # the abort alone, one stop, is below the bound.  Every stop is stamped
    # when its tick ran, the ticks keep the timer's phase: an abort up to a
    # period late leaves room for one tick more than its stamp says (a loaded
    # CI run: 32 stops where nominal was 31.0).
    nominal = (second_ns - _ns(refs[first].header.stamp)) * 1e-9 * 50.0
    assert nominal > 25.0 and 0.1 * nominal < len(refs) - first <= nominal + 2
    assert len(acks) == len(refs)
    assert all(a.drive.speed == 0.0 for a in acks[first:])
    assert len({a.drive.steering_angle for a in acks[first:]}) == 1
    assert acks[first].drive.steering_angle != 0.0
    # steering/commands is a topic of its own: wait for its second turn too.
    assert probe.wait_for(lambda: len(probe.messages('steering/commands')) > len(refs))
    cmds = [list(m.data) for m in probe.messages('steering/commands')[:len(refs)]]
    assert all(c == cmds[first - 1] for c in cmds[first:]) and abs(cmds[first][0]) > 0.01


def test_leaving_the_path_aborts(planner):
    node, probe = planner()
    turn = _turn()
    _start_following(probe, turn)
    for i in range(20):
        _send_odom_at(probe, turn, 0.2 + 0.05 * i, SPEED, offset=0.05 * i)
        time.sleep(0.02)
    aborted = probe.wait_for_event(TurnAborted, timeout=3)
    assert aborted and 'follow.max_offset' in aborted[0]['reason']


def test_odom_is_taken_only_once_follow_odometry_is_on(ros, planner):
    # A stream indexed by time reads no odometry: the node takes none (a real
    # machine's 50-100 Hz would cost its executor for nothing), and subscribes
    # when follow.odometry is turned on, for the next turn.
    from rclpy.parameter import Parameter
    _, probe = planner()
    assert probe.odom_pub.get_subscription_count() == 1
    starter = PlannerStarter(ros, 'odt', {'follow.odometry': False})
    try:
        timed, timed_probe = starter()
        # By now the graph shows the node's other subscriptions (pass_end).
        assert timed.count_publishers(timed_probe.odom_pub.topic_name) == 1
        time.sleep(0.3)
        assert timed_probe.odom_pub.get_subscription_count() == 0
        assert timed.set_parameters([Parameter('follow.odometry', value=True)])[0].successful
        assert timed_probe.wait_for(lambda: timed_probe.odom_pub.get_subscription_count() == 1)
        # Once subscribed it stays so: a turn streaming then is still odometry-indexed.
        assert timed.set_parameters([Parameter('follow.odometry', value=False)])[0].successful
        time.sleep(0.3)
        assert timed_probe.odom_pub.get_subscription_count() == 1
    finally:
        starter.close()
