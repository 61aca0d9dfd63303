"""Odometry-indexed setpoints through real topics: follow the machine, not the clock."""

import math
import time

import numpy as np
import pytest

from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import plan_turn, TurnRequest
from ros_harness import odometry, PlannerStarter

pytestmark = pytest.mark.ros

SPEED = 4.0
PASS_END = Pose2D(10.0, -3.0, 0.6)


@pytest.fixture
def planner(ros):
    """Start odometry-following planners; each call returns (node, probe)."""
    starter = PlannerStarter(ros, 'odo', {
        'turn.type': 'u', 'turn.speed': SPEED, 'turn.side': 'left',
        'vehicle.max_steering_rate': 5.0, 'follow.odometry': True,
        'follow.odom_timeout': 0.5, 'follow.max_offset': 0.5})

    def start(**params):
        node, probe = starter(**params)
        probe.wait_for(lambda: probe.odom_pub.get_subscription_count() > 0)
        return node, probe

    yield start
    starter.close()


def _turn():
    return plan_turn(TurnRequest('u', 16.0, 3.25, SPEED, 'left'))


def _send_odom_at(probe, turn, s, speed, offset=0.0, frame_id='map', age=0.0):
    p = turn.at_s(np.array([s]))
    h = float(p.heading[0])
    lx, ly = float(p.x[0]) - offset * math.sin(h), float(p.y[0]) + offset * math.cos(h)
    x, y, yaw = PASS_END.apply(lx, ly, h)
    now = probe.get_clock().now().nanoseconds - int(age * 1e9)
    stamp = probe.get_clock().now().to_msg()
    stamp.sec, stamp.nanosec = now // 10**9, now % 10**9
    probe.odom_pub.publish(odometry(x, y, yaw, speed, frame_id, stamp))


def _pass_end(probe):
    probe.send_pass_end(PASS_END.x, PASS_END.y, PASS_END.yaw)


def _start_following(probe, turn):
    """Show the machine at the turn's start, then send the pass end."""
    _send_odom_at(probe, turn, 0.0, SPEED)
    time.sleep(0.1)
    _pass_end(probe)


@pytest.mark.parametrize('how, reason', [
    ('none', 'no odometry'),
    ('stale', 'old'),
    ('frame', 'frame'),
    ('far', 'follow.max_offset'),
])
def test_refuses_to_start_without_fresh_odometry_on_the_path(planner, how, reason):
    node, probe = planner()
    turn = _turn()
    if how != 'none':
        _send_odom_at(probe, turn, 0.0, SPEED, offset=2.0 if how == 'far' else 0.0,
                      frame_id='odom' if how == 'frame' else 'map',
                      age=2.0 if how == 'stale' else 0.0)
        time.sleep(0.2)
    _pass_end(probe)
    rejected = probe.wait_for_event('rejected')
    assert rejected and reason in rejected[0]['reason']
    time.sleep(0.2)
    assert probe.messages('reference') == []


def test_setpoints_follow_the_measured_progress_and_complete_at_the_end(planner):
    node, probe = planner()
    turn = _turn()
    _start_following(probe, turn)
    assert probe.wait_for_event('started')
    # The machine drives at half the planned speed: the clock would finish
    # the turn at its duration, the odometry-indexed stream must not.
    t0 = time.monotonic()
    s = 0.0
    while s < turn.length:
        s = min(turn.length, 0.5 * SPEED * (time.monotonic() - t0))
        _send_odom_at(probe, turn, s, 0.5 * SPEED)
        time.sleep(0.01)
        if time.monotonic() - t0 > turn.duration * 1.2 and s < turn.length:
            assert not probe.wait_for_event('completed', timeout=0.01), \
                'completed by the clock, not by progress'
    done = probe.wait_for_event('completed', timeout=5)
    elapsed = time.monotonic() - t0
    assert done and elapsed > 1.8 * turn.duration
    refs = probe.messages('reference')
    kappa = np.array([r.twist.angular.z / r.twist.linear.x for r in refs[:-1]])
    assert np.max(np.abs(kappa)) == pytest.approx(1 / 3.25, rel=0.02)
    assert refs[-1].twist.angular.z == 0.0


def test_odometry_lost_mid_turn_aborts_with_a_stop_and_the_angle_held(planner):
    node, probe = planner()
    turn = _turn()
    _start_following(probe, turn)
    t0 = time.monotonic()
    while time.monotonic() - t0 < 1.0:  # into the first transition, then silence
        _send_odom_at(probe, turn, SPEED * (time.monotonic() - t0), SPEED)
        time.sleep(0.01)
    aborted = probe.wait_for_event('aborted', timeout=3)
    assert aborted and 'old' in aborted[0]['reason']
    time.sleep(0.3)
    refs, cmds = probe.messages('reference'), probe.messages('steering/commands')
    assert refs[-1].twist.linear.x == 0.0 and refs[-1].twist.angular.z == 0.0
    assert list(cmds[-1].data) == list(cmds[-2].data) and abs(cmds[-1].data[0]) > 0.01
    acks = probe.messages('ackermann_cmd')
    assert acks[-1].drive.speed == 0.0 and acks[-1].drive.steering_angle != 0.0
    n = len(refs)
    time.sleep(0.3)
    assert len(probe.messages('reference')) == n, 'never stream the rest of the turn blind'


def test_leaving_the_path_aborts(planner):
    node, probe = planner()
    turn = _turn()
    _start_following(probe, turn)
    assert probe.wait_for_event('started')
    for i in range(20):
        _send_odom_at(probe, turn, 0.2 + 0.05 * i, SPEED, offset=0.05 * i)
        time.sleep(0.02)
    aborted = probe.wait_for_event('aborted', timeout=3)
    assert aborted and 'follow.max_offset' in aborted[0]['reason']
