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
The follower without ROS: time or odometry samples in, steering setpoints out.

Every refusal and abort reason the node reports comes from here, and so does
every streamed number.  The closed loop at the end drives the simulator's own
physics (``core.kinematic_model``, as ``field_sim`` does) in lockstep with the
follower at 50 Hz, and reproduces the figures of test_follow_closed_loop.py
in pure Python.
"""

import dataclasses
from dataclasses import replace
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core.follow import (
    _evolve, ABORTED, COMPLETED, END_TOLERANCE, Follower, OdometrySample, Setpoint, start,
    STREAMING)
from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import (
    Actuator, closing_error, crossing, curvature_from_wheels, SimState, step)
from headland_turns.core.limits import SteeringLimits
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import Vehicle, WHEELS, wheel_angles, wheel_rates
from headland_turns.core.tracking import MIN_GRIP
from tractor_driver import follow_options, wheel_command

RMIN = 3.25
SPEED = 2.0 * math.pi / 3.0
LIMITS = SteeringLimits(0.6, 1.0)
RATE = 50.0
PERIOD_NS = 20_000_000
PASS_END = Pose2D(10.0, -3.0, 0.6)
FRAME = 'map'
T0 = 7 * 10**9   # the turn's start on the node clock, ns


def _options(model='II', **kwargs):
    return follow_options(model, SPEED, RATE, RMIN, LIMITS, **kwargs)


def _odometry_options(**kwargs):
    kwargs = {'odometry': True, 'odom_timeout': 0.5, 'max_offset': 0.5, **kwargs}
    return _options(**kwargs)


def _turn(kind='u', width=16.0, model='II', side='left', margin=0.0):
    return plan_turn(TurnRequest(kind, width, RMIN / (1.0 - margin), SPEED, side,
                                 vehicle=Vehicle(model), limits=LIMITS))


def _odom_at(turn, s, speed=SPEED, offset=0.0, frame_id=FRAME, stamp_ns=T0, yaw_rate=0.0,
             pass_end=PASS_END):
    """Return odometry ``offset`` m left of the turn's point at arc length ``s``."""
    p = turn.at_s(np.array([s]))
    h = float(p.heading[0])
    lx, ly = float(p.x[0]) - offset * math.sin(h), float(p.y[0]) + offset * math.cos(h)
    x, y, yaw = pass_end.apply(lx, ly, h)
    return OdometrySample.level(float(x), float(y), float(yaw), speed, yaw_rate, frame_id,
                                stamp_ns, stamp_ns)


def _started(turn, options, s=0.0):
    return start(turn, PASS_END, FRAME, T0, options, _odom_at(turn, s))


def _replace_sample(sample, **fields):
    values = {name: getattr(sample, name) for name in (
        'x', 'y', 'orientation', 'speed', 'yaw_rate', 'frame_id', 'stamp_ns', 'received_ns')}
    values.update(fields)
    return OdometrySample(**values)


# -- refusing to start -------------------------------------------------------

def _fault(turn, how):
    """Return odometry at the turn's start with one fault, and the reason it gives."""
    good = _odom_at(turn, 0.0)
    nan = float('nan')
    return {
        'none': (None, 'no odometry received on odom (follow.odometry is on)'),
        'stale': (_odom_at(turn, 0.0, stamp_ns=T0 - 2 * 10**9),
                  'odometry is 2.000 s old, over follow.odom_timeout 0.5 s'),
        'future': (_odom_at(turn, 0.0, stamp_ns=T0 + 10**9),
                   'odometry is -1.000 s old, over follow.odom_timeout 0.5 s'),
        'frame': (_odom_at(turn, 0.0, frame_id='odom'),
                  "odometry is in frame 'odom', the turn in 'map'; they must be the same "
                  'fixed frame'),
        'nan x': (_replace_sample(good, x=nan),
                  'odometry position, speed and yaw rate must be finite'),
        'inf speed': (_replace_sample(good, speed=float('inf')),
                      'odometry position, speed and yaw rate must be finite'),
        'nan yaw rate': (_replace_sample(good, yaw_rate=nan),
                         'odometry position, speed and yaw rate must be finite'),
        'nan quaternion': (_replace_sample(good, orientation=(0.0, 0.0, nan, 1.0)),
                           'quaternion z must be finite'),
        'zero quaternion': (_replace_sample(good, orientation=(0.0, 0.0, 0.0, 0.0)),
                            'must be non-zero'),
        'tilted': (_replace_sample(good, orientation=(math.sin(0.2), 0.0, 0.0,
                                                      math.cos(0.2))),
                   'tilted 22.92 deg from level'),
        'far': (_odom_at(turn, 0.0, offset=2.0),
                "odometry puts the machine 2.000 m from the turn's start, over "
                'follow.max_offset 0.5 m'),
    }[how]


FAULTS = ('none', 'stale', 'future', 'frame', 'nan x', 'inf speed', 'nan yaw rate',
          'nan quaternion', 'zero quaternion', 'tilted')


@pytest.mark.parametrize('how', FAULTS + ('far',))
def test_refuses_to_start_without_fresh_level_odometry_on_the_path(how):
    turn = _turn()
    sample, reason = _fault(turn, how)
    with pytest.raises(ValueError) as err:
        start(turn, PASS_END, FRAME, T0, _odometry_options(), sample)
    assert reason in str(err.value)


@settings(max_examples=30, deadline=None)
@given(offset=st.floats(-1.0, 1.0), s=st.floats(0.0, 1.0),
       age=st.floats(-0.45, 0.45))
def test_starts_within_the_offset_and_the_timeout_and_not_beyond(offset, s, age):
    turn = _turn()
    sample = _odom_at(turn, s, offset=offset, stamp_ns=T0 - int(age * 1e9))
    options = _odometry_options()
    if abs(offset) > 0.5 + 1e-6:
        with pytest.raises(ValueError, match='follow.max_offset'):
            start(turn, PASS_END, FRAME, T0, options, sample)
    elif abs(offset) < 0.5 - 1e-6:
        follower = start(turn, PASS_END, FRAME, T0, options, sample)
        assert follower.status == STREAMING and follower.s == 0.0


def test_time_indexed_starts_without_odometry():
    follower = start(_turn(), PASS_END, FRAME, T0, _options())
    assert follower.status == STREAMING and follower.start_ns == T0


# -- aborting mid-turn ---------------------------------------------------------

def _into_the_turn(turn, options, s=2.0):
    """Return a follower streaming at progress ``s``, and its last setpoint."""
    follower = _started(turn, options)
    now = T0 + PERIOD_NS
    follower, sp = follower.at_odometry(now, _odom_at(turn, s, stamp_ns=now))
    assert sp.status == STREAMING and follower.s == pytest.approx(s, abs=1e-9)
    return follower, sp


@pytest.mark.parametrize('how', FAULTS)
def test_odometry_faults_mid_turn_abort_with_a_stop_and_the_steering_held(how):
    turn = _turn()
    follower, last = _into_the_turn(turn, _odometry_options())
    sample, reason = _fault(turn, how)
    if sample is not None and how not in ('stale', 'future'):
        sample = _replace_sample(sample, stamp_ns=T0 + 2 * PERIOD_NS,
                                 received_ns=T0 + 2 * PERIOD_NS)
    now = T0 + 2 * PERIOD_NS if how not in ('stale', 'future') else T0
    aborted, sp = follower.at_odometry(now, sample)
    assert sp.status == ABORTED and reason in sp.reason
    assert aborted.status == ABORTED and aborted.reason == sp.reason
    assert sp.speed == 0.0
    assert sp.kappa == last.kappa and sp.commands == last.commands
    assert abs(sp.commands[0]) > 0.01 and sp.steer != 0.0
    assert aborted.s == follower.s   # the progress it had
    with pytest.raises(ValueError, match='the turn has aborted'):
        aborted.at_odometry(now, _odom_at(turn, 2.1, stamp_ns=now))


def test_odometry_that_stops_coming_ages_into_an_abort():
    turn = _turn()
    follower, _ = _into_the_turn(turn, _odometry_options())
    sample = _odom_at(turn, 2.0, stamp_ns=T0 + PERIOD_NS)
    follower, sp = follower.at_odometry(T0 + PERIOD_NS + 490_000_000, sample)
    assert sp.status == STREAMING   # still within the timeout
    follower, sp = follower.at_odometry(T0 + PERIOD_NS + 510_000_000, sample)
    assert sp.status == ABORTED
    assert sp.reason == 'odometry is 0.510 s old, over follow.odom_timeout 0.5 s'


def test_leaving_the_path_aborts_and_keeps_the_progress_it_had():
    turn = _turn()
    follower, last = _into_the_turn(turn, _odometry_options())
    now = T0 + 2 * PERIOD_NS
    aborted, sp = follower.at_odometry(now, _odom_at(turn, 2.1, offset=-0.6, stamp_ns=now))
    assert sp.status == ABORTED
    assert sp.reason == 'the machine is 0.600 m from the path, over follow.max_offset 0.5 m'
    assert aborted.s == follower.s and sp.commands == last.commands and sp.speed == 0.0


def test_an_aborted_turn_holds_its_stop_at_every_tick_until_it_is_dropped():
    turn = _turn()
    follower, last = _into_the_turn(turn, _odometry_options())
    now = T0 + 2 * PERIOD_NS
    aborted, stop = follower.step(now, _odom_at(turn, 2.1, offset=-0.6, stamp_ns=now))
    assert stop.status == ABORTED and stop.speed == 0.0 and abs(stop.commands[0]) > 0.01
    # Good odometry on the path again resumes nothing: the stop is held, the
    # same setpoint at every tick, whatever the clock or odometry say.
    held = aborted
    for k in range(3, 53):
        tick = T0 + k * PERIOD_NS
        held, sp = held.step(tick, _odom_at(turn, 2.0, stamp_ns=tick))
        assert held is aborted and sp == stop
    assert aborted.step(T0 - 10**9, None) == (aborted, stop)   # nor a clock gone back
    assert aborted.held() == stop and stop.commands == last.commands


def test_the_held_angles_are_those_commanded_at_the_abort_clipped_within_the_limit():
    # A lagging actuator's commands lead the plan by lag x rate; the wheels
    # themselves are at the plan's angles, and a held angle has no rate:
    # the stop holds the plan's angles at the curvature last commanded,
    # clipped to the largest wheel angle.
    turn = _turn()
    vehicle = Vehicle('II')
    for lag, max_angle in ((0.3, 0.6), (0.0, 0.05)):
        options = _odometry_options(steering_lag=lag, max_angle=max_angle)
        follower, last = _into_the_turn(turn, options)
        now = T0 + 2 * PERIOD_NS
        _, stop = follower.step(now, None)
        plan = np.clip(wheel_angles(vehicle, [last.kappa])[0], -max_angle, max_angle)
        assert stop.reason == 'no odometry received on odom (follow.odometry is on)'
        assert np.array(stop.commands) == pytest.approx(plan, abs=1e-12)
        assert max(abs(c) for c in stop.commands) <= max_angle
        assert stop.steer == pytest.approx(
            float(np.clip(math.atan(vehicle.ltf * last.kappa), -max_angle, max_angle)),
            abs=1e-12)
        if lag:   # the streamed commands led the wheels; the stop does not
            assert np.max(np.abs(np.subtract(stop.commands, last.commands))) > 1e-3
    assert max(abs(c) for c in stop.commands) == 0.05   # the second one clips


def test_step_streams_by_the_turns_indexing_and_refuses_a_completed_turn():
    turn = _turn()
    odo = _started(turn, _odometry_options())
    sample = _odom_at(turn, 1.0, stamp_ns=T0 + PERIOD_NS)
    assert odo.step(T0 + PERIOD_NS, sample) == odo.at_odometry(T0 + PERIOD_NS, sample)
    timed = start(turn, PASS_END, FRAME, T0, _options())
    assert timed.step(T0 + PERIOD_NS, sample) == timed.at_time(T0 + PERIOD_NS)
    with pytest.raises(ValueError, match='only an aborted turn holds a stop'):
        timed.held()
    done, sp = timed.step(T0 + int(turn.duration * 1e9) + 1)
    assert sp.status == COMPLETED
    with pytest.raises(ValueError, match='the turn has completed'):
        done.step(T0 + int(turn.duration * 1e9) + PERIOD_NS)


def test_a_clock_jumping_back_aborts_a_time_indexed_turn():
    follower = start(_turn(), PASS_END, FRAME, T0, _options())
    follower, sp = follower.at_time(T0 + 50 * PERIOD_NS)
    assert sp.status == STREAMING and abs(sp.kappa) > 0.0
    follower, sp = follower.at_time(T0 - 1)
    assert sp.status == ABORTED and sp.reason == "the clock jumped back before the turn's start"
    assert sp.speed == 0.0
    # A time-indexed turn has no odometry curvature to hold: straight ahead, as before.
    assert sp.kappa == 0.0 and sp.commands == (0.0,) * 4


def test_a_follower_takes_only_its_own_kind_of_sample():
    turn = _turn()
    with pytest.raises(ValueError, match='indexed by time'):
        start(turn, PASS_END, FRAME, T0, _options()).at_odometry(T0, _odom_at(turn, 0.0))
    with pytest.raises(ValueError, match='indexed by odometry'):
        _started(turn, _odometry_options()).at_time(T0)


@pytest.mark.parametrize('name, value', [('speed', 0.0), ('control_rate', -50.0),
                                         ('kappa_max', float('nan')), ('max_angle', 0.0),
                                         ('steering_lag', -0.1), ('odom_timeout', 0.0),
                                         ('max_offset', float('inf')), ('grip_distance', 0.0),
                                         ('level_tolerance', -1.0), ('vehicle', 'II'),
                                         ('gains', None)])
def test_options_are_validated_with_the_reason(name, value):
    with pytest.raises(ValueError, match=name):
        _options(**{name: value})


# -- what is streamed ------------------------------------------------------------

@settings(max_examples=40, deadline=None)
@given(kw=st.sampled_from([('u', 16.0), ('omega', 2.0), ('auto', 8.0)]),
       model=st.sampled_from(['I', 'II']), frac=st.floats(0.0, 0.999),
       lag=st.sampled_from([0.0, 0.1, 0.2]))
def test_time_indexed_setpoints_are_the_plan_at_the_time_since_the_start(kw, model, frac,
                                                                         lag):
    turn = _turn(*kw, model=model)
    options = _options(model, steering_lag=lag)
    t_ns = int(frac * turn.duration * 1e9)
    _, sp = start(turn, PASS_END, FRAME, T0, options).at_time(T0 + t_ns)
    p = turn.at_t([t_ns * 1e-9])
    kappa, dkappa_dt = float(p.kappa[0]), float(p.dkappa_ds[0]) * SPEED
    assert sp.status == STREAMING and sp.speed == SPEED and sp.grip == 1.0
    assert sp.kappa == kappa and sp.dkappa_dt == dkappa_dt
    idx = [WHEELS.index(w) for w in Vehicle(model).steered_wheels]
    angles = wheel_angles(Vehicle(model), kappa)[0, idx]
    rates = wheel_rates(Vehicle(model), kappa, dkappa_dt)[0, idx]
    assert sp.wheels == Vehicle(model).steered_wheels
    assert sp.commands == pytest.approx(np.clip(angles + lag * rates, -0.6, 0.6), abs=1e-12)


def _steering_at(turn, options, t):
    _, sp = start(turn, PASS_END, FRAME, T0, options).at_time(T0 + round(t * 1e9))
    return sp


@pytest.mark.parametrize('model', ['I', 'II'])
def test_commands_lead_the_plan_by_the_lag_and_the_bicycle_angle_lies_between_the_wheels(
        model):
    turn = _turn('u', 16.0, model)
    plain, lagging = _options(model), _options(model, steering_lag=0.2)
    h = 1e-3
    for t in np.linspace(0.3, turn.duration - 0.3, 17):
        sp = _steering_at(turn, plain, t)
        before, after = _steering_at(turn, plain, t - h), _steering_at(turn, plain, t + h)
        # The rates streamed are the angles' own rates (central differences).
        rates = (np.array(after.commands) - np.array(before.commands)) / (2 * h)
        assert sp.steer_rate == pytest.approx((after.steer - before.steer) / (2 * h),
                                              abs=2e-4)
        # u = delta + tau d delta/dt: what a 0.2 s first-order lag needs.
        lead = _steering_at(turn, lagging, t)
        assert np.array(lead.commands) == pytest.approx(
            np.clip(np.array(sp.commands) + 0.2 * rates, -0.6, 0.6), abs=1e-4)
        assert lead.steer == pytest.approx(sp.steer + 0.2 * sp.steer_rate, abs=1e-12)
        # The bicycle angle at the front axle's centre: between the two front wheels.
        fl, fr = sp.commands[:2]
        assert min(fl, fr) - 1e-12 <= sp.steer <= max(fl, fr) + 1e-12


def test_commands_are_clipped_to_the_largest_wheel_angle():
    turn = _turn()
    smp = turn.sample(0.01)
    t = float(smp.t[np.argmax(smp.kappa)])   # on the arc: the inner front wheel at 0.26 rad
    sp = _steering_at(turn, _options(max_angle=0.2, steering_lag=0.2), t)
    assert max(abs(c) for c in sp.commands) == 0.2
    assert abs(sp.steer) <= 0.2
    free = _steering_at(turn, _options(max_angle=None), t)
    assert max(abs(c) for c in free.commands) > 0.25


def test_a_time_indexed_turn_completes_at_its_duration_with_a_straight_ahead_setpoint():
    turn = _turn()
    follower = start(turn, PASS_END, FRAME, T0, _options(steering_lag=0.2))
    last_ns = T0 + math.ceil(turn.duration * 1e9) - 1
    follower, sp = follower.at_time(last_ns)
    assert sp.status == STREAMING
    done, sp = follower.at_time(last_ns + 1)
    assert sp.status == COMPLETED and done.status == COMPLETED and sp.reason == ''
    assert sp.commands == (0.0,) * 4 and sp.kappa == 0.0 and sp.steer == 0.0
    assert sp.speed == SPEED
    with pytest.raises(ValueError, match='the turn has completed'):
        done.at_time(last_ns + 2)


def test_odometry_indexed_completes_by_progress_not_by_the_clock():
    turn = _turn()
    follower = _started(turn, _odometry_options())
    kappas, n, tick_ns = [], 0, 5 * PERIOD_NS   # 10 Hz is enough to show it
    while follower.status == STREAMING:
        n += 1
        now = T0 + n * tick_ns
        s = min(turn.length, 0.5 * SPEED * n * tick_ns * 1e-9)   # at half the speed
        follower, sp = follower.at_odometry(now, _odom_at(turn, s, 0.5 * SPEED, stamp_ns=now))
        kappas.append(sp.kappa)
        if s < turn.length - END_TOLERANCE:
            assert sp.status == STREAMING, s
    assert sp.status == COMPLETED and follower.s >= turn.length - END_TOLERANCE
    assert n * tick_ns * 1e-9 > 1.9 * turn.duration
    assert sp.commands == (0.0,) * 4 and sp.kappa == 0.0 and sp.speed == SPEED
    assert max(kappas) == pytest.approx(1 / RMIN, rel=0.02)


def test_on_the_path_the_feedforward_is_previewed_by_half_a_period():
    turn = _turn()
    follower = _started(turn, _odometry_options())
    s = 1.5
    _, sp = follower.at_odometry(T0, _odom_at(turn, s))
    p = turn.at_s(np.array([s + SPEED * 0.5 / RATE]))
    assert sp.kappa == pytest.approx(float(p.kappa[0]), abs=1e-9)
    assert sp.dkappa_dt == pytest.approx(float(p.dkappa_ds[0]) * SPEED, abs=1e-9)


def _drive_with_slip(follower, grip, speed=SPEED, ticks=150):
    """Feed odometry whose yaw rate is ``grip`` times the wheels' curvature commanded."""
    turn, sp = follower.turn, None
    for n in range(1, ticks):
        now = T0 + n * PERIOD_NS
        s = follower.s + speed * PERIOD_NS * 1e-9
        sample = _odom_at(turn, s, speed, stamp_ns=now,
                          yaw_rate=speed * grip * follower.kappa_wheels)
        follower, sp = follower.at_odometry(now, sample)
    return follower, sp


def test_the_grip_estimate_steers_the_wheels_to_kappa_over_grip():
    turn = _turn()
    options = _odometry_options(estimate_grip=True)
    follower, sp = _drive_with_slip(_started(turn, options), 0.9)
    assert follower.grip.value == pytest.approx(0.9, abs=1e-3) and sp.grip == follower.grip.value
    idx = [WHEELS.index(w) for w in options.vehicle.steered_wheels]
    assert sp.commands == pytest.approx(wheel_angles(options.vehicle, sp.kappa / sp.grip)[0, idx],
                                        abs=1e-12)
    assert sp.steer == pytest.approx(math.atan(options.vehicle.ltf * sp.kappa / sp.grip))
    # Without the estimate the same slip is not measured.
    plain, sp = _drive_with_slip(_started(turn, _odometry_options()), 0.9)
    assert plain.grip.value == 1.0 and sp.grip == 1.0


def test_the_grip_estimate_ignores_a_machine_that_barely_moves():
    # Onto the first transition on firm ground, then creeping with the wheels
    # sliding: below MIN_GRIP_SPEED yaw rate / speed is not trusted.
    firm, _ = _drive_with_slip(_started(_turn(), _odometry_options(estimate_grip=True)), 1.0,
                               ticks=100)
    assert firm.grip.value == pytest.approx(1.0, abs=1e-12) and firm.grip.square > 0.0
    creeping, _ = _drive_with_slip(firm, MIN_GRIP, speed=0.09, ticks=50)
    assert creeping.grip == firm.grip and creeping.s > firm.s
    moving, _ = _drive_with_slip(firm, MIN_GRIP, speed=0.11, ticks=50)
    assert moving.grip.value < firm.grip.value


# -- the closed loop: the simulator's physics in lockstep --------------------------------

LAG = 0.2
SIM_STEPS = 4                       # field_sim's 200 Hz within each 50 Hz period
FIELD_PASS_END = Pose2D(4.0, 0.0, 0.0)   # the end of the simulator's first 4 m pass
GIVE_UP = 10.0                      # m driven after the stream without meeting the pass
#: field_sim publishes each tick's odometry just before the /clock that fires
#: the tick, on another topic; the planner in sim time waits for it, so each
#: tick reads the odometry of its own instant.
ODOM_STEPS = SIM_STEPS


def _sim_odometry(state, speed, yaw_rate, now_ns):
    return OdometrySample.level(state.x, state.y, state.yaw, speed, yaw_rate, 'odom',
                                now_ns, now_ns)


def _drive_turn(turn, options, scale=1.0, slip=0.0, start_offset=0.0, odom_steps=ODOM_STEPS):
    """
    Drive one turn as field_sim does in lockstep; return (ClosingError, follower).

    The error is where the machine crosses the next pass's start line, or, if
    it never does within GIVE_UP metres after the stream, where the stream ended.
    Each tick reads the odometry of ``odom_steps`` simulator steps into the
    period before it (SIM_STEPS: that of the tick's own instant).
    """
    vehicle, actuator, pe = options.vehicle, Actuator(LAG), FIELD_PASS_END
    state, now = SimState(pe.x, pe.y, pe.yaw), T0
    v = SPEED * scale
    # The pass end's odometry, then the tractor is not quite where it says.
    odom = _sim_odometry(state, v, 0.0, now)
    state = SimState(pe.x - start_offset * math.sin(pe.yaw),
                     pe.y + start_offset * math.cos(pe.yaw), pe.yaw)
    follower = start(turn, pe, 'odom', now, options, odom)
    target = tuple(float(c) for c in pe.apply(*turn.end_pose))
    crossed, stream_end, odometer = None, None, 0.0
    while True:
        if follower.status == STREAMING:
            follower, sp = (follower.at_odometry(now, odom) if options.odometry
                            else follower.at_time(now))
            command, v = wheel_command(sp), sp.speed * scale
        elif stream_end is None:
            # The simulator takes over: wheels straight, the pass speed.
            stream_end = (closing_error(target, state.x, state.y, state.yaw), odometer)
            command, v = (0.0,) * 4, SPEED * scale
        for i in range(1, SIM_STEPS + 1):
            before = state
            state = step(vehicle, actuator, state, command, v, PERIOD_NS * 1e-9 / SIM_STEPS,
                         slip)
            odometer += v * PERIOD_NS * 1e-9 / SIM_STEPS
            if crossed is None:
                crossed = crossing(target, before, state)
            if stream_end is not None and crossed:
                return crossed[1], follower
            if stream_end is not None and odometer > stream_end[1] + GIVE_UP:
                return stream_end[0], follower
            if i == odom_steps:
                kappa = (1.0 - slip) * curvature_from_wheels(vehicle, state.angles)
                odom = _sim_odometry(state, v, v * kappa, now + i * PERIOD_NS // SIM_STEPS)
        now += PERIOD_NS


def _closing(kind, width, model, options, margin=0.0, **disturbance):
    """Return (|lateral| m, |heading| rad, follower) where the turn meets the next pass."""
    turn = _turn(kind, width, model, margin=margin)
    error, follower = _drive_turn(turn, options, **disturbance)
    return abs(error.lateral), abs(error.heading), follower


#: The simulator's turns with both models: the whole matrix, which
#: test_follow_closed_loop.py drives in part through the nodes.
TURNS = [(kind, width, model) for kind, width in (('u', 16.0), ('omega', 2.0), ('auto', 8.0))
         for model in ('I', 'II')]


def _told_the_lag(model, **kwargs):
    return _options(model, steering_lag=LAG, **kwargs)


def _following(model, **kwargs):
    return _told_the_lag(model, odometry=True, max_offset=3.0, **kwargs)


@pytest.mark.parametrize('kind, width, model', TURNS)
@pytest.mark.parametrize('scale', [0.7, 1.3])
def test_closed_loop_odometry_indexed_meets_the_next_pass_where_time_indexed_misses(
        kind, width, model, scale):
    lat_time, head_time, _ = _closing(kind, width, model, _told_the_lag(model), scale=scale)
    lat, head, follower = _closing(kind, width, model, _following(model), scale=scale)
    print(f'{kind} {model} x{scale}: time-indexed {lat_time * 1e3:.1f} mm '
          f'{math.degrees(head_time):.3f} deg; odometry-indexed {lat * 1e3:.4f} mm '
          f'{math.degrees(head):.5f} deg')
    assert follower.status == COMPLETED
    # Measured: at most 0.024 mm and 0.0007 deg, time-indexed 0.23-14.5 m and
    # 2.3-54 deg: the simulator's figures through ROS, mostly to the last digit.
    assert lat < 1e-3 and head < math.radians(0.01)
    assert lat_time > 0.2 or head_time > math.radians(5.0)


@pytest.mark.parametrize('kind, width, model', TURNS)
def test_closed_loop_a_grip_estimate_and_a_curvature_margin_take_wheel_slip_out(
        kind, width, model):
    disturbance = {'slip': 0.1, 'scale': 1.3}
    lat_plain, head_plain, _ = _closing(kind, width, model, _following(model), **disturbance)
    lat, head, follower = _closing(kind, width, model, _following(model, estimate_grip=True),
                                   margin=0.15, **disturbance)
    print(f'{kind} {model} slip 0.1: plain {lat_plain * 1e3:.1f} mm '
          f'{math.degrees(head_plain):.3f} deg; grip estimate + margin {lat * 1e3:.2f} mm '
          f'{math.degrees(head):.4f} deg')
    # Measured: plain 26-195 mm and 1.4-5.4 deg; with both at most 2.6 mm and
    # 0.048 deg (auto), within the bounds that the run through ROS meets too.
    assert lat_plain > 0.02 and head_plain > math.radians(1.0)
    assert lat < 0.01 and head < math.radians(0.1)
    assert follower.status == COMPLETED
    assert follower.grip.value == pytest.approx(0.9, abs=0.01)


def test_closed_loop_odometry_indexed_absorbs_a_start_offset():
    lat, head, follower = _closing('auto', 8.0, 'II', _following('II'), scale=1.3,
                                   start_offset=0.3)
    assert follower.status == COMPLETED
    assert lat < 0.10 and head < math.radians(1.0)


def test_a_follower_and_its_setpoint_evolve_as_dataclasses_replace_would():
    # _evolve copies fields, which is all replace does for records that have
    # no __post_init__; one given such a check would need replace again.
    for record_type in (Follower, Setpoint):
        assert not hasattr(record_type, '__post_init__')
    follower, sp = start(_turn(), PASS_END, FRAME, T0, _options()).step(T0 + 10**8)
    # Nothing but fields in them (a cached value would be copied stale).
    for record in (follower, sp):
        assert record.__dict__.keys() == record.__dataclass_fields__.keys()
    for record, changes in ((follower, {'commands': (0.1, -0.2), 'tick_ns': 7, 's': 1.5}),
                            (sp, {'commands': (0.3,), 'steer': -0.25})):
        evolved = _evolve(record, **changes)
        assert evolved == replace(record, **changes) and type(evolved) is type(record)
        assert record != evolved    # the original is untouched
        with pytest.raises(dataclasses.FrozenInstanceError):
            evolved.commands = ()
    with pytest.raises(TypeError, match='no field'):
        _evolve(sp, steering=0.0)
