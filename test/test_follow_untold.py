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
Following a machine the planner is told nothing about (issue 12), without ROS.

The sensor model, the online identification of the steering lag and grip,
the rate limit and its predictive step, and the closed loop in lockstep sim
time (``tractor_driver.drive_turn``: the core's kinematic tractor at 200 Hz,
the follower at 50 Hz): an unknown lag of 0.2 s at 70 % and 130 % of the
planned speed and 10 % slip, each with RTK-like GNSS noise and latency, on
the 8 m turn, and the 2 m turn's worst corner (every disturbance at once,
130 %; the speed governed there) meet the next pass
within 25 mm and 0.3 deg, and the streamed commands stay within the
steering-rate limit.  bench/bench_follow_matrix.py prints the
whole matrix.
"""

from dataclasses import replace
import math

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from headland_turns.core import config
from headland_turns.core.follow import ABORTED, COMPLETED, OdometrySample, start, STREAMING
from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import Actuator
from headland_turns.core.limits import angle_curvature_limit, SteeringLimits
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.sensors import Receiver, SensorModel
from headland_turns.core.steering import Vehicle
from headland_turns.core.tracking import (
    _box_least_squares, _predictive_matrix, actuator_response, Identification, period_mean,
    rate_limited, rate_matched, wheel_curvature_of_angles)
from tractor_driver import drive_turn, follow_options, Machine

RMIN, SPEED, RATE = 3.25, 2.0 * math.pi / 3.0, 50.0
LIMITS = SteeringLimits(0.6, 1.0)
GOAL_LATERAL, GOAL_HEADING = 0.025, math.radians(0.3)
DESIGN_RATE_FRACTION = config.DEFAULTS['turn.design_rate_fraction']


# -- the sensor ---------------------------------------------------------------------

def _stream(model, steps=400, dt_ns=5_000_000):
    receiver, seen = Receiver(model), []
    for i in range(steps):
        t = i * dt_ns
        receiver.observe(t, 1.0 * i, 2.0, 0.3, 2.0, 0.1)
        fix = receiver.latest()
        seen.append((t, fix))
    return seen


def test_an_ideal_sensor_reports_the_truth_of_every_instant_at_once():
    model = SensorModel()
    assert model.ideal
    for t, fix in _stream(model, 20):
        assert fix.stamp_ns == t and fix.x == t / 5_000_000 and fix.y == 2.0 and fix.yaw == 0.3


def test_rtk_fixes_come_at_ten_hertz_a_latency_late_and_repeat_with_the_seed():
    model = SensorModel.rtk(seed=3)
    seen = _stream(model)
    stamps = sorted({fix.stamp_ns for _, fix in seen if fix is not None})
    assert np.all(np.diff(stamps) == 100_000_000)
    for t, fix in seen:
        if fix is not None:
            # The newest fix delivered: measured 0.1 to 0.2 s before now.
            assert 100_000_000 <= t - fix.stamp_ns < 200_000_000
    again = _stream(SensorModel.rtk(seed=3))
    assert [f for _, f in again] == [f for _, f in seen]
    other = _stream(SensorModel.rtk(seed=4))
    assert [f for _, f in other] != [f for _, f in seen]


def test_the_noise_has_the_sigmas_asked_for():
    model = SensorModel(position_sigma=0.02, heading_sigma=0.004, seed=1)
    fixes = [f for _, f in _stream(model, 4000)]
    dy = np.array([f.y - 2.0 for f in fixes])
    dyaw = np.array([f.yaw - 0.3 for f in fixes])
    assert np.std(dy) == pytest.approx(0.02, rel=0.05)
    assert np.std(dyaw) == pytest.approx(0.004, rel=0.05)
    assert abs(np.mean(dy)) < 0.002


@pytest.mark.parametrize('name, value', [('position_sigma', -0.1), ('rate', 0.0),
                                         ('latency', float('nan'))])
def test_sensor_models_are_validated_with_the_reason(name, value):
    with pytest.raises(ValueError, match=name.split('_')[0]):
        SensorModel(**{name: value})


# -- identification and the rate limit -------------------------------------------------

@pytest.mark.parametrize('lag', [0.0, 0.07, 0.2, 0.3])
@pytest.mark.parametrize('grip', [1.0, 0.9])
def test_the_lag_and_the_grip_are_identified_from_commanded_against_measured_curvature(
        lag, grip):
    # Model I's two front wheels commanded alike, a ramp up, a hold and a
    # ramp down; the curvature measured at 10 Hz, grip times the wheels'.
    vehicle = Vehicle('I')
    period_ns, ident, angle = 20_000_000, Identification(), 0.0
    for i in range(300):
        t = i * period_ns
        down = 1.0 if i < 150 else max(0.0, (190 - i) / 40.0)
        command = 0.25 * min(1.0, max(0.0, (i - 20) / 40.0)) * down
        ident = ident.commanded(t, (command, command))
        # The machine's wheel: exact first-order lag of the held command.
        angle = command + (angle - command) * (math.exp(-0.02 / lag) if lag else 0.0)
        if i % 5 == 4:
            kappa = grip * float(wheel_curvature_of_angles(vehicle, np.array([angle, angle])))
            ident = ident.observed(vehicle, t + period_ns, kappa, 0.04 * i)
    # Within a quarter of the 10 ms grid of candidate lags, half at none.
    assert ident.lag == pytest.approx(lag, abs=0.005 if lag == 0.0 else 0.003)
    assert ident.grip == pytest.approx(grip, abs=0.003)


@pytest.mark.parametrize('tau', [0.0, 0.005, 0.1])
@pytest.mark.parametrize('max_rate', [None, 1.0])
def test_the_follower_models_the_simulators_actuator_exactly(tau, max_rate):
    # The identification's actuator is the simulator's (kinematic_model.Actuator),
    # and period_mean its exact mean over a period (against a fine midpoint sum).
    actuator = Actuator(tau, max_rate)
    for y0, u0 in ((0.0, 0.016), (0.1, -0.2), (0.05, 0.05)):
        for t in (0.003, 0.01, 0.02):
            assert float(actuator_response(y0, u0, t, tau, max_rate)) == pytest.approx(
                actuator.respond(y0, u0, t), abs=1e-12)
        ts = (np.arange(20000) + 0.5) * 0.02 / 20000
        mean = np.mean([actuator.respond(y0, u0, x) for x in ts])
        assert float(period_mean(y0, u0, 0.02, tau, max_rate)) == pytest.approx(mean, abs=1e-8)


@pytest.mark.parametrize('tau', [0.0, 0.05])
def test_rate_matched_commands_make_rate_limited_wheels_average_unlimited_ones(tau):
    y0, wanted = np.array([0.0, 0.01, -0.2]), np.array([0.006, 0.0, -0.19])
    u = rate_matched(y0, wanted, y0, 0.02, tau, 1.0)
    assert np.allclose(period_mean(y0, u, 0.02, tau, 1.0), period_mean(y0, wanted, 0.02, tau),
                       atol=1e-7)
    assert np.all(np.abs(u - y0) <= 0.02 + 1e-12)
    # Where the rate limit is not met in the period the command is left alone.
    assert rate_matched(y0, y0 + 1e-4, y0, 0.02, 0.1, 1.0) == pytest.approx(y0 + 1e-4)


def test_a_rate_limited_actuator_without_a_lag_is_identified_without_one():
    # Steps of 0.016 rad a period at 1 rad/s take 16 ms of the 20: a
    # first-order lag alone would call that 4 ms; with the rate limit
    # modelled it is none.
    vehicle, actuator = Vehicle('I'), Actuator(0.0, 1.0)
    ident, angle, period_ns = Identification(max_rate=1.0), 0.0, 20_000_000
    for i in range(300):
        t = i * period_ns
        command = 0.016 * min(i, 300 - i, 25)
        ident = ident.commanded(t, (command, command))
        angle = actuator.respond(angle, command, 0.02)
        kappa = float(wheel_curvature_of_angles(vehicle, np.array([angle, angle])))
        ident = ident.observed(vehicle, t + period_ns, kappa, 0.04 * i)
    assert ident.lag == 0.0
    assert ident.grip == pytest.approx(1.0, abs=1e-9)


def test_the_rate_limit_anticipates_a_step_it_cannot_take_at_once():
    future = np.array([[0.0]] * 4 + [[0.1]] * 20)
    # A 0.1 rad step 5 periods ahead, 0.01 rad a period allowed: start now.
    u = rate_limited([0.0], [0.0], 0.02, 0.5, future)
    assert u[0] > 0.0 and u[0] <= 0.01 + 1e-12
    assert rate_limited([0.3], [0.0], 0.02, 0.5)[0] == pytest.approx(0.01)


def test_the_predictive_step_solves_its_bounded_least_squares_exactly():
    A, H = _predictive_matrix(0.25, 0.02, 50)
    rng = np.random.default_rng(7)
    for _ in range(50):
        b = rng.standard_normal(A.shape[0]) * rng.uniform(0.01, 0.3)
        ours, faces = _box_least_squares(H, A.T @ b, 0.01)
        # Warm-started from its own answer it stays there.
        assert _box_least_squares(H, A.T @ b, 0.01, faces)[0] == pytest.approx(ours, abs=1e-12)
        theirs = lsq_linear(A, b, bounds=(-0.01, 0.01), method='bvls', tol=1e-12).x
        assert np.max(np.abs(ours)) <= 0.01
        assert ours == pytest.approx(theirs, abs=1e-7)


# -- the closed loop, told nothing --------------------------------------------------------

def _options(model, kappa_max=None, **extra):
    # follow.govern_speed as by default (on) unless ``extra`` says.
    vehicle = Vehicle(model)
    return follow_options(model, SPEED, RATE, RMIN, LIMITS, odometry=True, max_offset=3.0,
                          identify=True, max_rate=LIMITS.max_rate, fix_smoothing=0.3,
                          kappa_max=kappa_max or angle_curvature_limit(vehicle, 0.6), **extra)


def _turn(model, width=8.0):
    # Planned as the node plans (turn.design_rate_fraction): the rest of the
    # rate limit is the follower's.
    return plan_turn(TurnRequest('auto', width, RMIN, SPEED, 'left', vehicle=Vehicle(model),
                                 limits=LIMITS, design_rate_fraction=DESIGN_RATE_FRACTION))


def _drive(model, machine, sensor, kappa_max=None, width=8.0, **extra):
    turn = _turn(model, width)
    return turn, drive_turn(turn, _options(model, kappa_max, **extra), machine, sensor)


UNTOLD = [('lag 0.2 x0.7', Machine(0.2, 1.0, 0.7)), ('lag 0.2 x1.3', Machine(0.2, 1.0, 1.3)),
          ('slip 0.1', Machine(0.1, 1.0, slip=0.1))]


def _check(name, machine, d, heading_goal=GOAL_HEADING):
    lat, head = abs(d.error.lateral), abs(d.error.heading)
    speeds = [sp.speed for sp in d.setpoints[:-1]]
    print(f'{name}: {lat * 1e3:.2f} mm {math.degrees(head):.3f} deg, peak command rate '
          f'{d.peak_rate:.3f} rad/s, lag {d.follower.identified.lag:.4f} s, grip '
          f'{d.follower.identified.grip:.4f}, speed {min(speeds):.2f} m/s at least')
    assert d.crossed and d.follower.status == COMPLETED
    assert lat <= GOAL_LATERAL and head <= heading_goal
    assert d.peak_rate <= LIMITS.max_rate * (1.0 + 1e-9)
    assert max(abs(c) for sp in d.setpoints for c in sp.commands) <= 0.6
    assert d.follower.identified.lag == pytest.approx(machine.lag, abs=0.02)
    assert d.follower.identified.grip == pytest.approx(1.0 - machine.slip, abs=0.02)
    # A governor slows a machine only as far as it may, never speeds one up,
    # and holds a speed once cut to the end of the turn (follow.GOVERNOR_HORIZON).
    assert all(0.5 * SPEED - 1e-12 <= v <= SPEED for v in speeds)
    assert all(b <= a for a, b in zip(speeds, speeds[1:]))
    return speeds


@pytest.mark.parametrize('model', ['I', 'II'])
@pytest.mark.parametrize('name, machine', UNTOLD)
def test_a_machine_the_planner_is_not_told_about_meets_the_next_pass(model, name, machine):
    _, d = _drive(model, machine, SensorModel.rtk(seed=5))
    _check(f'{name} {model}', machine, d)


@pytest.mark.parametrize('model, name, machine', [('I', 'all', Machine(0.3, 1.0, 1.3, 0.1, 0.3))])
def test_a_governed_follower_takes_the_2_m_turns_corners_within_the_goal(model, name, machine):
    # The 2 m turn's back-to-back transitions at 130 % ask the lag-inverted
    # commands for 1.9 (a 0.2 s lag) and 2.9 times (every disturbance) the
    # rate limit: ungoverned they missed (8.7 mm 0.308 deg, II; 64 mm 0.35
    # deg).  Slowed where they would, the wheels can follow, with RTK fixes.
    # The worst corner only (a governed turn is up to twice as long: CI's
    # CPU); the bench drives the others (lag 0.2 x1.3 II: 0.3 mm 0.004 deg).
    _, d = _drive(model, machine, SensorModel.rtk(seed=5), width=2.0)
    speeds = _check(f'{name} W 2 {model} governed', machine, d)
    assert min(speeds) < 0.8 * SPEED


def test_a_follower_at_100_hz_takes_the_rate_limited_corners_too():
    # The predictive step's horizon (ANTICIPATION) is 100 periods at 100 Hz,
    # more than its move blocks spanned (51): the first tick that needed
    # the step aborted the turn.  The last block now holds to the end.
    machine = Machine(0.2, 1.0, 1.3)
    _, d = _drive('I', machine, SensorModel.rtk(seed=5), control_rate=100.0)
    assert d.follower.faces is not None    # the predictive step ran
    _check('lag 0.2 x1.3 I, 100 Hz', machine, d)


@pytest.mark.parametrize('model', ['I', 'II'])
def test_odometry_indexed_is_not_worse_than_time_indexed_at_nominal(model):
    # No disturbance: the plan's own stream is exact (by the turn's symmetry
    # too: the delays of its hold and of the actuator's ramp cancel between
    # the transitions in and out); the follower, the rate limit modelled, must
    # not add more than a tenth of a millimetre or 0.01 deg (measured: 0.1 mm
    # and 0.006 deg against 0.04 mm and 0.0006 deg, model I; it added 0.03
    # deg while it saw the ramp as a lag and its feedback reacted to it), nor
    # slow the machine.
    turn, machine = _turn(model, 2.0), Machine(0.0, 1.0)
    timed = drive_turn(turn, follow_options(model, SPEED, RATE, RMIN, LIMITS,
                                            max_rate=LIMITS.max_rate), machine)
    _, followed = _drive(model, machine, SensorModel(), width=2.0)
    assert followed.follower.identified.lag == 0.0
    assert abs(followed.error.lateral) <= abs(timed.error.lateral) + 1e-4
    assert abs(followed.error.heading) <= abs(timed.error.heading) + math.radians(0.01)
    assert all(sp.speed == SPEED for sp in followed.setpoints)


def test_a_follower_that_cannot_make_the_next_pass_says_so_before_the_end():
    # The wheels held to 1/Rmin, the plan's own arcs, with 15 % slip: the
    # machine cannot drive the arcs, and the follower must say by how much.
    # Ungoverned: the miss is the arcs', which no speed changes (and a
    # governed turn takes longer: CI's CPU).
    _, d = _drive('II', Machine(0.1, 1.0, slip=0.15), SensorModel(), kappa_max=1.0 / RMIN,
                  govern_speed=False)
    said = [sp.predicted_miss for sp in d.setpoints[:-round(RATE)]]
    first = next(i for i, p in enumerate(said) if not p.within)
    assert first < len(d.setpoints) - 2 * RATE   # seconds before the end
    miss = said[-1]
    print(f'actual {d.error.lateral * 1e3:.1f} mm {math.degrees(d.error.heading):.3f} deg, '
          f'said a second before {miss.lateral * 1e3:.1f} mm '
          f'{math.degrees(miss.heading):.3f} deg')
    assert abs(d.error.lateral) > GOAL_LATERAL
    assert miss.lateral == pytest.approx(d.error.lateral, rel=0.5)


# -- an identifying follower in the node's conditions (follow.identify on) --------------

def _on_path(turn, pass_end, s, offset=0.0):
    p = turn.at_s(np.array([s]))
    h = float(p.heading[0])
    lx, ly = float(p.x[0]) - offset * math.sin(h), float(p.y[0]) + offset * math.cos(h)
    x, y, yaw = pass_end.apply(lx, ly, h)
    return float(x), float(y), float(yaw)


def _identifying_drive(ticks, yaw_rate=None, offset_at=None):
    """Feed odometry on the plan (the node tests' kind) to an identifying follower."""
    turn = plan_turn(TurnRequest('u', 16.0, RMIN, SPEED, 'left', limits=LIMITS))
    pass_end = Pose2D(10.0, -3.0, 0.6)
    options = replace(_options('II', kappa_max=1.0 / RMIN), max_offset=0.5)
    t = 10**9
    f = start(turn, pass_end, 'map', t, options,
              OdometrySample.level(*_on_path(turn, pass_end, 0.0), SPEED, 0.0, 'map', t, t))
    out = []
    for k in range(1, ticks + 1):
        t += round(1e9 / RATE)
        s = SPEED * k / RATE
        kappa = float(turn.at_s(np.array([s])).kappa[0])
        rate = SPEED * kappa if yaw_rate is None else yaw_rate
        off = 1.0 if offset_at is not None and k >= offset_at else 0.0
        sample = OdometrySample.level(*_on_path(turn, pass_end, s, off), SPEED, rate, 'map',
                                      t, t)
        f, sp = f.at_odometry(t, sample)
        out.append(sp)
        if f.status != STREAMING:
            break
    return f, out


def test_odometry_without_a_yaw_rate_is_identified_from_the_fix_track():
    # An unset twist (yaw rate exactly 0) is not a machine driving straight:
    # the heading change between fixes says what it drives.  The feed puts
    # the machine on the plan where the last command (previewed half a
    # period) sends it: no lag and full grip is the right answer.
    f, _ = _identifying_drive(300, yaw_rate=0.0)
    assert f.identified.lag < 0.01
    assert f.identified.grip == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize('seed', [3, 8])
def test_late_and_restamped_fixes_of_a_machine_on_the_path_do_not_abort_it(seed):
    # A loaded node's odometry: the pose is on the path but may be older than
    # its stamp (a publisher restamping the last pose) and arrive late (up to
    # 1.9 s, within the 2 s timeout).  Such fixes mis-identify the lag and
    # grip; driven on to now through them they were put up to 0.94 m off the
    # path (these seeds aborted so), where the fix itself is on it.
    turn = plan_turn(TurnRequest('u', 16.0, RMIN, 4.0, 'left'))
    pass_end = Pose2D(10.0, -3.0, 0.6)
    options = follow_options('II', 4.0, RATE, RMIN, SteeringLimits(0.6, 5.0), odometry=True,
                             identify=True, fix_smoothing=0.3, odom_timeout=2.0,
                             max_offset=0.5, max_rate=5.0)
    rng = np.random.default_rng(seed)

    def at(s, stamp, now):
        return OdometrySample.level(*_on_path(turn, pass_end, s), 2.0, 0.0, 'map', stamp, now)
    t0 = 100 * 10**9
    f = start(turn, pass_end, 'map', t0, options, at(0.0, t0, t0))
    now, s, stalled_until = t0, 0.0, 0
    while f.status == STREAMING:
        now += int(rng.uniform(0.02, 0.08) * 1e9)
        if now >= stalled_until:
            s = min(turn.length, 2.0 * (now - t0) * 1e-9)
            if rng.random() < 0.05:
                stalled_until = now + int(rng.uniform(0.1, 0.6) * 1e9)
        late = rng.uniform(0.0, 1.9) if rng.random() < 0.02 else rng.uniform(0.0, 0.05)
        f, _ = f.at_odometry(now, at(s, now - int(late * 1e9), now))
    assert f.status == COMPLETED, f.reason


def test_an_identifying_follower_aborts_off_the_path_at_once_and_holds_its_last_commands():
    # The fix smoothing (0.3 s) must not delay the abort: the first fix 1 m
    # off the path stops the turn, and the stop holds the commands last
    # streamed (no step the rate limit forbids).
    f, sps = _identifying_drive(60, offset_at=41)
    assert f.status == ABORTED and len(sps) == 41 and 'follow.max_offset' in f.reason
    assert sps[-1].speed == 0.0
    assert sps[-1].commands == sps[-2].commands and abs(sps[-2].commands[0]) > 0.05
    assert f.step(0)[1] == sps[-1]
