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
The field model (``core.field``) without ROS: phases, pass ends, turns, crossings.

Every transition and every way a field fails is driven here by method calls.
A whole field is worked by a pure-Python stand-in for the planner's
time-indexed stream (core turns, core wheel angles, 50 Hz, in lockstep): it
must close on each next pass as the nodes do in sim time (README: 0.04 mm for
the ideal machine, 10-13 mm with a 0.1 s steering lag).
"""

import math

from hypothesis import given, settings, strategies as st
import pytest

from headland_turns.core.config import DEFAULTS
from headland_turns.core.field import (
    Aborted, Completed, Failed, Field, FieldDone, FieldSettings, MAX_WALL_GAP_NS, Moved,
    OffSchedule,
    PassEndReached, Phase, Planned, Rejected, Replaced, Setpoint, Started, TRANSITIONS,
    TurnResult)
from headland_turns.core.follow import COMPLETED, start
from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import Actuator
from headland_turns.core.limits import SteeringLimits
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.core.steering import Vehicle, wheel_angles
from tractor_driver import follow_options, wheel_command

V = 2.0 * math.pi / 3.0     # the paper's speed, m/s
PERIOD_NS = 20_000_000      # the planner's 50 Hz
STEP_NS = 5_000_000         # the simulator's 200 Hz
RMIN = 3.25
LIMITS = SteeringLimits(0.6, 1.0)   # config/planner.yaml
STRAIGHT = Setpoint((0.0, 0.0, 0.0, 0.0), V, 0.0, 0)
#: (turn type, working width) as test_closed_loop drives them through the nodes.
TURNS = (('u', 16.0), ('omega', 2.0), ('auto', 8.0))
DESIGN_RATE_FRACTION = DEFAULTS['turn.design_rate_fraction']
MODELS = ('I', 'II')


def field_settings(model='II', lag=0.0, passes=3, pass_length=4.0, start=Pose2D(), **kw):
    """Return the settings test_closed_loop's fields run with: 3 passes of 4 m."""
    return FieldSettings(Vehicle(model), Actuator(lag), passes, pass_length, V, start,
                         PERIOD_NS, STEP_NS, **kw)


class PlannerStandIn:
    """
    The planner node's time-indexed stream in pure Python, as it answers in lockstep.

    At a pass end it plans the next turn (alternate sides, from the left),
    says planned and started, and streams its first setpoint; at every tick
    after that, what the core follower streams at the time since the start
    (the lag inverted, as ``vehicle.steering_lag`` does), and at the end the
    straight-ahead setpoint and completed.
    """

    def __init__(self, kind, width, vehicle, steering_lag=0.0):
        self.kind, self.width, self.vehicle = kind, width, vehicle
        self.options = follow_options(vehicle.model, V, 1e9 / PERIOD_NS, RMIN, LIMITS,
                                      steering_lag=steering_lag)
        self.turns = 0
        self.side = 'left'
        self.active = None

    def pass_end(self, now_ns):
        """Answer a pass end at ``now_ns``: plan, start, and the first setpoint."""
        # As the node plans: to its design fraction of the steering-rate limit.
        turn = plan_turn(TurnRequest(self.kind, self.width, RMIN, V, self.side,
                                     vehicle=self.vehicle, limits=LIMITS,
                                     design_rate_fraction=DESIGN_RATE_FRACTION))
        self.side = 'right' if self.side == 'left' else 'left'
        self.turns += 1
        self.active = (start(turn, Pose2D(), 'odom', now_ns, self.options), self.turns)
        x, y, heading = turn.end_pose
        planned = Planned(self.turns, turn.kind, 'left' if y > 0 else 'right', turn.length,
                          turn.duration, (x, y, heading))
        return [planned, Started(self.turns, now_ns)] + self.tick(now_ns)

    def tick(self, now_ns):
        """Return what the planner's timer sends at ``now_ns``."""
        follower, number = self.active
        follower, sp = follower.at_time(now_ns)
        self.active = (follower, number)
        out = [Setpoint(wheel_command(sp), sp.speed, sp.speed * sp.kappa, now_ns)]
        if sp.status == COMPLETED:
            self.active = None
            out.append(Completed(number))
        return out


def feed(field, inputs):
    """Give ``field`` the planner's setpoints and events in order; return what it said."""
    out = ()
    for item in inputs:
        out += field.setpoint(item) if isinstance(item, Setpoint) else field.event(item)
    return out


def work(settings, planner):
    """Work a whole field in lockstep with ``planner``; return every record but Moved."""
    field = Field(settings)
    field.start(0)
    records = []
    while field.phase not in (Phase.DONE, Phase.FAILED):
        if field.phase is Phase.AWAIT_TURN:
            out = feed(field, planner.pass_end(field.time_ns))
        elif field.blocked:
            out = feed(field, planner.tick(field.time_ns))
        else:
            out = field.step()
        records.extend(o for o in out if not isinstance(o, Moved))
    return records


def of(kind, records):
    """Return the records of type ``kind``."""
    return [r for r in records if isinstance(r, kind)]


def run(field, phase):
    """Step ``field`` while it is in ``phase``; return every record it gave."""
    out = []
    while field.phase is phase:
        out.extend(field.step())
    return out


def run_while_free(field):
    """Step a field in a turn until the lockstep waits for the planner."""
    while field.can_step:
        field.step()


def drive_to_pass_end(field):
    """Step ``field`` (started) to its next pass end; return that PassEndReached."""
    while True:
        reached = of(PassEndReached, field.step())
        if reached:
            return reached[0]


def at_pass_end(settings=None):
    """Return a started field standing at its first pass end, and that pass end."""
    field = Field(settings or field_settings())
    field.start(0)
    return field, drive_to_pass_end(field)


def in_turn(planned=Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi)), settings=None):
    """Return a field that has its turn ``planned`` and the turn's first setpoint."""
    field, reached = at_pass_end(settings)
    field.event(planned)
    field.setpoint(Setpoint(STRAIGHT.angles, V, 0.0, field.time_ns))
    assert field.phase is Phase.TURN
    return field, reached


# -- the state machine ------------------------------------------------------------

def test_the_phases_lead_from_connecting_to_done_or_failed_and_end_there():
    assert set(TRANSITIONS) == set(Phase)
    assert TRANSITIONS[Phase.DONE] == TRANSITIONS[Phase.FAILED] == frozenset()
    seen, todo = {Phase.CONNECTING}, [Phase.CONNECTING]
    while todo:
        for nxt in TRANSITIONS[todo.pop()] - seen:
            seen.add(nxt)
            todo.append(nxt)
    assert seen == set(Phase)
    # Only the planner fails a field: at a pass end or in a turn, never on a pass.
    assert {p for p, nxt in TRANSITIONS.items() if Phase.FAILED in nxt} == {
        Phase.AWAIT_TURN, Phase.TURN}


@pytest.mark.parametrize('change, reason', [
    (dict(passes=0), 'passes'), (dict(passes=2.0), 'passes'), (dict(passes=True), 'passes'),
    (dict(pass_length=-1.0), 'pass_length'), (dict(speed=0.0), 'speed'),
    (dict(speed_scale=float('nan')), 'speed_scale'), (dict(slip=1.0), 'slip'),
    (dict(slip=-0.1), 'slip'), (dict(control_period_ns=0), 'control period'),
    (dict(step_ns=1.5), 'integration step'), (dict(vehicle='II'), 'Vehicle'),
    (dict(actuator=None), 'Actuator'), (dict(start=(0.0, 0.0, 0.0)), 'Pose2D'),
    (dict(start_offset=float('inf')), 'start offset'),
])
def test_settings_refuse_what_no_field_can_be(change, reason):
    values = dict(vehicle=Vehicle('II'), actuator=Actuator(), passes=3, pass_length=4.0,
                  speed=V, start=Pose2D(), control_period_ns=PERIOD_NS, step_ns=STEP_NS)
    values.update(change)
    with pytest.raises(ValueError, match=reason):
        FieldSettings(**values)
    with pytest.raises(ValueError, match='FieldSettings'):
        Field(values)


def test_before_it_starts_the_field_waits_and_ignores_the_planner():
    field = Field(field_settings())
    assert field.phase is Phase.CONNECTING and not field.expects_setpoints
    assert field.setpoint(STRAIGHT) == () and field.event(Rejected('no')) == ()
    assert field.planner_silent(10.0) == ()
    with pytest.raises(ValueError, match='cannot step in phase connecting'):
        field.step()
    assert field.start(0) == () and field.phase is Phase.PASS and field.can_step
    with pytest.raises(ValueError, match='cannot go from pass to pass'):
        field.start(0)


@settings(max_examples=40, deadline=None)
@given(x=st.floats(-100, 100), y=st.floats(-100, 100), yaw=st.floats(-4.0, 4.0),
       length=st.floats(0.1, 10.0), speed=st.floats(1.0, 5.0),
       step_ns=st.sampled_from([STEP_NS, PERIOD_NS]))
def test_a_pass_ends_after_its_length_and_the_last_pass_ends_the_field(
        x, y, yaw, length, speed, step_ns):
    field = Field(FieldSettings(Vehicle('I'), Actuator(), 1, length, speed, Pose2D(x, y, yaw),
                                PERIOD_NS, step_ns))
    field.start(0)
    out = run(field, Phase.PASS)
    moved, (reached,), (done,) = of(Moved, out), of(PassEndReached, out), of(FieldDone, out)
    assert out[-2:] == [reached, done] and field.phase is Phase.DONE
    stamps = [m.reading.t_ns for m in moved]
    assert all(0 < b - a <= step_ns for a, b in zip([0] + stamps, stamps))
    pose = reached.reading.state
    assert (pose.x, pose.y) == pytest.approx(
        (x + length * math.cos(yaw), y + length * math.sin(yaw)), abs=1e-8)
    assert pose.yaw == yaw and reached.number == 1 and reached.last
    assert reached.reading.speed == speed and reached.reading.yaw_rate == 0.0
    assert reached.time == pytest.approx(length / speed, abs=1e-8)
    assert done == FieldDone(passes=1, turns=0, worst_lateral_error=0.0,
                             worst_heading_error=0.0, sim_time=reached.time)
    with pytest.raises(ValueError, match='cannot step in phase done'):
        field.step()


@pytest.mark.parametrize('planned_first', [True, False])
def test_at_a_pass_end_the_turn_begins_with_the_plan_and_its_first_setpoint(planned_first):
    field, reached = at_pass_end()
    assert not reached.last and reached.number == 1
    assert field.phase is Phase.AWAIT_TURN and field.blocked and not field.can_step
    assert field.expects_setpoints
    with pytest.raises(ValueError, match='waiting for the planner'):
        field.step()
    inputs = [Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi)),
              Setpoint(STRAIGHT.angles, V, 0.0, field.time_ns)]
    if not planned_first:
        inputs.reverse()
    assert feed(field, inputs[:1]) == () and field.phase is Phase.AWAIT_TURN
    feed(field, inputs[1:])
    assert field.phase is Phase.TURN and not field.blocked
    # Lockstep: one control period on, the field waits for the next setpoint.
    steps = 0
    while field.can_step:
        field.step()
        steps += 1
    assert steps == PERIOD_NS // STEP_NS and field.blocked
    assert field.time_ns == reached.reading.t_ns + PERIOD_NS


def test_the_start_offset_puts_the_tractor_to_the_left_of_the_pass_end_it_reports():
    field, reached = at_pass_end(field_settings(start=Pose2D(1.0, 2.0, math.pi / 2),
                                                start_offset=0.3))
    reported = reached.reading.state
    assert (reported.x, reported.y) == pytest.approx((1.0, 6.0), abs=1e-9)
    actual = field.reading().state
    assert (actual.x, actual.y, actual.yaw) == pytest.approx((0.7, 6.0, math.pi / 2), abs=1e-9)


# -- crossing the next pass's start line -------------------------------------------

@settings(max_examples=30, deadline=None)
@given(yaw=st.floats(-math.pi, math.pi), ahead=st.floats(3.0, 6.0),
       left=st.floats(-3.0, 3.0), heading=st.floats(-0.5, 0.5))
def test_the_closing_error_is_measured_where_the_tractor_crosses_the_start_line(
        yaw, ahead, left, heading):
    # A "turn" that drives straight on: its next pass starts ``ahead`` m on,
    # ``left`` m to the left, at ``heading`` to the tractor's.
    planned = Planned(1, 'u', 'left', 1.0, 0.5, (ahead, left, heading))
    field, reached = in_turn(planned, field_settings(pass_length=5.0,
                                                     start=Pose2D(3.0, -2.0, yaw)))
    feed(field, [Completed(1)])
    out = run(field, Phase.TURN)
    (result,) = of(TurnResult, out)
    # On the tractor's line: along = 0 at x = ahead + left tan(heading).
    assert result.lateral_error == pytest.approx(-left / math.cos(heading), abs=1e-9)
    assert result.heading_error == pytest.approx(-heading, abs=1e-12)
    distance = ahead + left * math.tan(heading)
    assert result.time_error == pytest.approx(distance / V - 0.5, abs=1e-9)
    assert (result.setpoints, result.missed_setpoints, result.max_setpoint_gap) == (1, 0, 0.0)
    assert result.start_offset == 0.0 and result.turn_number == 1
    assert (result.kind, result.side, result.width, result.length, result.duration) == (
        'u', 'left', abs(left), 1.0, 0.5)
    s = reached.reading.state
    assert result.pass_end == Pose2D(s.x, s.y, s.yaw)
    start = Pose2D(s.x, s.y, s.yaw).apply(ahead, left, heading)
    assert (result.next_pass_start.x, result.next_pass_start.y,
            result.next_pass_start.yaw) == pytest.approx(start, abs=1e-12)
    assert field.phase is Phase.PASS and field.results == (result,)
    # The next pass is measured from the crossing, on the tractor's line.
    end = drive_to_pass_end(field)
    assert end.number == 2
    assert (end.reading.state.x, end.reading.state.y) == pytest.approx(
        (s.x + (distance + 5.0) * math.cos(yaw), s.y + (distance + 5.0) * math.sin(yaw)),
        abs=1e-6)


@pytest.mark.parametrize('started_ns, offset', [(None, 0.0), (-500_000_000, 0.5)])
def test_the_turn_is_timed_from_the_planners_time_zero(started_ns, offset):
    planned = Planned(1, 'u', 'left', 1.0, 0.5, (2.0, 0.0, 0.0))
    field, reached = at_pass_end()
    field.event(planned)
    if started_ns is not None:
        field.event(Started(1, reached.reading.t_ns + started_ns))
    field.setpoint(Setpoint(STRAIGHT.angles, V, 0.0, field.time_ns))
    field.event(Completed(1))
    out = run(field, Phase.TURN)
    (result,) = of(TurnResult, out)
    assert result.start_offset == pytest.approx(offset, abs=1e-12)
    assert result.time_error == pytest.approx(2.0 / V + offset - 0.5, abs=1e-9)


@pytest.mark.parametrize('completed_first', [True, False])
def test_the_stream_ends_with_completed_and_the_straight_ahead_setpoint_both(completed_first):
    field, reached = in_turn()
    t0 = reached.reading.t_ns
    angles = tuple(float(a) for a in wheel_angles(Vehicle('II'), [0.1])[0])
    run_while_free(field)
    field.setpoint(Setpoint(angles, V, 0.1 * V, t0 + PERIOD_NS))
    run_while_free(field)
    assert field.time_ns == t0 + 2 * PERIOD_NS
    zero = Setpoint(STRAIGHT.angles, V, 0.0, t0 + 2 * PERIOD_NS)
    last = [Completed(1), zero] if completed_first else [zero, Completed(1)]
    feed(field, last[:1])
    run_while_free(field)
    # Half the planner's last word: the lockstep still waits, at this tick or the next.
    assert field.blocked and field.phase is Phase.TURN
    assert field.time_ns == t0 + (2 if completed_first else 3) * PERIOD_NS
    feed(field, last[1:])
    for _ in range(3 * PERIOD_NS // STEP_NS):
        assert field.can_step, 'the field waits for a stream that ended'
        field.step()
    assert field.reading().speed == V and field.reading().yaw_rate == 0.0


def test_setpoints_off_the_control_tick_are_reported_once_and_the_ticks_follow_them():
    field, reached = in_turn()
    t0 = reached.reading.t_ns
    run_while_free(field)
    assert field.time_ns == t0 + PERIOD_NS
    late = t0 + PERIOD_NS + 1_000_000
    assert field.setpoint(Setpoint(STRAIGHT.angles, V, 0.0, late)) == (
        OffSchedule(late, t0 + PERIOD_NS),)
    assert field.setpoint(Setpoint(STRAIGHT.angles, V, 0.0, late + 1)) == ()
    run_while_free(field)
    # The planner's timer fires at start + n periods, whatever it was stamped.
    assert field.time_ns == t0 + 2 * PERIOD_NS


def test_a_setpoint_waited_out_is_counted_and_the_last_one_held_for_another_period():
    field, reached = in_turn(Planned(1, 'u', 'left', 1.0, 0.5, (3.0, 0.5, 0.0)))
    t0 = reached.reading.t_ns
    with pytest.raises(ValueError, match='not blocked'):
        field.miss_setpoint()
    run_while_free(field)
    assert field.miss_setpoint() == t0 + PERIOD_NS and field.can_step
    run_while_free(field)
    assert field.time_ns == t0 + 2 * PERIOD_NS
    feed(field, [Setpoint(STRAIGHT.angles, V, 0.0, field.time_ns), Completed(1)])
    out = run(field, Phase.TURN)
    (result,) = of(TurnResult, out)
    assert (result.setpoints, result.missed_setpoints) == (2, 1)
    assert result.max_setpoint_gap == pytest.approx(2 * PERIOD_NS * 1e-9, abs=1e-15)


# -- failing ----------------------------------------------------------------------------

def _assert_failed(field, out, reason):
    (failed,) = out
    assert isinstance(failed, Failed) and failed.reason == reason and failed.missed is None
    assert field.phase is Phase.FAILED and not field.expects_setpoints
    # A failed field hears nothing more.
    assert field.setpoint(STRAIGHT) == () and field.event(Rejected('again')) == ()
    assert field.planner_silent(1.0) == ()


def test_a_rejected_pass_end_fails_the_field_with_the_planners_reason():
    field, _ = at_pass_end()
    _assert_failed(field, field.event(Rejected('pass_end came too soon')),
                   'the planner rejected pass end 1: pass_end came too soon')


def test_a_rejection_during_a_turn_is_not_about_it():
    field, _ = in_turn()
    assert field.event(Rejected('another pass end')) == () and field.phase is Phase.TURN


@pytest.mark.parametrize('streaming', [False, True])
@pytest.mark.parametrize('event, reason', [
    (Aborted(1, 'odometry is 0.6 s old'), 'the planner aborted turn 1: odometry is 0.6 s old'),
    (Replaced(1), 'the planner replaced turn 1: a new pass end'),
])
def test_a_turn_aborted_or_replaced_fails_the_field(streaming, event, reason):
    planned = Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi))
    if streaming:
        field, _ = in_turn(planned)
    else:
        field, _ = at_pass_end()
        field.event(planned)
    _assert_failed(field, field.event(event), reason)


def test_events_of_another_turn_or_before_the_plan_are_ignored():
    field, _ = at_pass_end()
    for early in (Started(1, 0), Completed(1), Aborted(1, 'x'), Replaced(1)):
        assert field.event(early) == () and field.phase is Phase.AWAIT_TURN
    field, _ = in_turn()
    for other in (Aborted(7, 'x'), Replaced(None), Completed(2),
                  Planned(2, 'omega', 'right', 9.0, 4.0, (0.0, -2.0, math.pi))):
        assert field.event(other) == () and field.phase is Phase.TURN
    run_while_free(field)
    assert field.blocked, 'a completed of another turn ended this stream'


@pytest.mark.parametrize('age_ns, ok', [(0, True), (10**9, True), (-1, False),
                                        (10**9 + 1, False), (-5 * 10**9, False)])
def test_a_first_setpoint_stamped_in_another_time_base_fails_a_lockstep_field(age_ns, ok):
    field, reached = at_pass_end()
    now = reached.reading.t_ns
    field.event(Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi)))
    out = field.setpoint(Setpoint(STRAIGHT.angles, V, 0.0, now - age_ns))
    if ok:
        assert out == () and field.phase is Phase.TURN
        return
    _assert_failed(field, out, f'the first setpoint is stamped {(now - age_ns) * 1e-9:.3f} s '
                               f'but the simulated time is {now * 1e-9:.3f} s: run the planner '
                               'with use_sim_time:=true')


def test_on_the_wall_clock_any_first_stamp_is_taken():
    field = Field(field_settings(lockstep=False))
    field.start(7 * 10**9)
    while field.phase is Phase.PASS:
        field.run_to(field.time_ns + STEP_NS)
    field.event(Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi)))
    assert field.setpoint(Setpoint(STRAIGHT.angles, V, 0.0, 123)) == ()
    assert field.phase is Phase.TURN


@pytest.mark.parametrize('lockstep, hint', [(True, ' with use_sim_time:=true?'),
                                            (False, '?')])
def test_a_planner_that_does_not_answer_a_pass_end_fails_the_field(lockstep, hint):
    field = Field(field_settings(lockstep=lockstep))
    field.start(0)
    assert field.planner_silent(10.0) == ()     # on a pass nothing is asked
    while field.phase is Phase.PASS:
        field.step() if lockstep else field.run_to(field.time_ns + STEP_NS)
    _assert_failed(field, field.planner_silent(10.0), 'the planner did not answer pass end 1 '
                   'within 10 s: is it running in this namespace' + hint)


def test_a_turn_that_never_reaches_the_next_pass_fails_with_its_miss():
    planned = Planned(1, 'u', 'right', 25.0, 11.0, (0.0, -16.0, math.pi))
    field, reached = in_turn(planned)
    feed(field, [Completed(1)])
    out = run(field, Phase.TURN)
    failed = out[-1]
    assert isinstance(failed, Failed) and field.phase is Phase.FAILED
    assert failed.reason == 'turn 1 never reached the start line of the next pass'
    m = failed.missed
    assert (m.turn_number, m.kind, m.side, m.width, m.duration) == (1, 'u', 'right', 16.0, 11.0)
    # Measured where the stream ended: one control period after the pass end.
    s = reached.reading.state
    assert m.pass_end == Pose2D(s.x, s.y, s.yaw)
    assert (m.next_pass_start.x, m.next_pass_start.y) == pytest.approx((s.x, s.y - 16.0))
    assert m.miss.along == pytest.approx(-V * PERIOD_NS * 1e-9, abs=1e-9)
    assert m.miss.lateral == pytest.approx(-16.0) and m.miss.heading == pytest.approx(math.pi)
    # Given up after 10 m (the pass is shorter) past the stream's end.
    driven = [o for o in out if isinstance(o, Moved)][-1].reading.state.x - s.x
    assert 10.0 + V * PERIOD_NS * 1e-9 < driven <= 10.0 + V * (PERIOD_NS + STEP_NS) * 1e-9


# -- the wall clock -----------------------------------------------------------------------

def test_each_clock_has_its_own_way_to_integrate():
    with pytest.raises(ValueError, match='run_to'):
        Field(field_settings(lockstep=False)).step()
    with pytest.raises(ValueError, match='step'):
        Field(field_settings()).run_to(10)


def test_on_the_wall_clock_the_field_drives_all_that_elapsed_and_never_goes_back():
    field = Field(field_settings(lockstep=False, pass_length=30.0))
    t0 = 3 * 10**9
    field.start(t0)
    assert field.run_to(t0) == () and field.time_ns == t0
    out = field.run_to(t0 + 3 * STEP_NS)
    assert [o.reading.t_ns for o in out] == [t0 + k * STEP_NS for k in (1, 2, 3)]
    x = out[-1].reading.state.x
    assert x == pytest.approx(V * 3 * STEP_NS * 1e-9, abs=1e-12)
    # A stalled caller: the tractor drove on for the whole second, step by step.
    out = field.run_to(t0 + 10**9)
    assert len(out) == 200 - 3 and all(isinstance(o, Moved) for o in out)
    driven = out[-1].reading.state.x - x
    assert driven == pytest.approx(V * (10**9 - 3 * STEP_NS) * 1e-9, abs=1e-9)
    assert field.time_ns == t0 + 10**9
    # A clock that jumped back: nothing integrated, and the field's time stays.
    assert field.run_to(t0) == () and field.time_ns == t0 + 10**9


def test_on_the_wall_clock_a_stall_in_a_turn_drives_the_held_command_as_steps_would():
    kappa = 0.2
    angles = tuple(float(a) for a in wheel_angles(Vehicle('II'), [kappa])[0])
    ends = []
    for stride in (1, 60):
        field = Field(field_settings(lockstep=False, lag=0.1))
        field.start(0)
        while field.phase is Phase.PASS:
            field.run_to(field.time_ns + STEP_NS)
        feed(field, [Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi)),
                     Setpoint(angles, V, V * kappa, field.time_ns)])
        t_end = field.time_ns + 60 * STEP_NS
        while field.time_ns < t_end:
            field.run_to(field.time_ns + stride * STEP_NS)
        ends.append(field.reading().state)
    assert ends[1] == ends[0]


def test_on_the_wall_clock_a_gap_over_ten_seconds_fails_the_field():
    field = Field(field_settings(lockstep=False))
    field.start(0)
    assert field.run_to(MAX_WALL_GAP_NS) != ()
    _assert_failed(field, field.run_to(2 * MAX_WALL_GAP_NS + 1),
                   'the wall clock moved 10.0 s between two steps, over 10 s: a paused '
                   'process or a clock set forward; the tractor\'s motion is unknown')


def test_on_the_wall_clock_a_pass_end_splits_the_step_and_the_tractor_drives_on():
    field = Field(field_settings(lockstep=False))
    field.start(0)
    t = 0
    out = ()
    while not of(PassEndReached, out):
        t += 7_000_000
        out = field.run_to(t)
    (reached,) = of(PassEndReached, out)
    at = out.index(reached)
    moved_before, moved_after = out[at - 1], out[-1]
    assert reached.reading.state.x == pytest.approx(4.0, abs=1e-9)
    assert moved_before.reading == reached.reading
    assert moved_after.reading.t_ns == t and moved_after.reading.state.x > 4.0
    # Steps of at most STEP_NS, the one that reached the pass end cut short there.
    times = [o.reading.t_ns for o in out if isinstance(o, Moved)]
    assert all(0 < b - a <= STEP_NS for a, b in zip(times, times[1:]))
    assert field.phase is Phase.AWAIT_TURN


def test_on_the_wall_clock_completed_ends_the_stream_at_once():
    field = Field(field_settings(lockstep=False))
    field.start(0)
    while field.phase is Phase.PASS:
        field.run_to(field.time_ns + STEP_NS)
    kappa = 0.2
    angles = tuple(float(a) for a in wheel_angles(Vehicle('II'), [kappa])[0])
    feed(field, [Planned(1, 'u', 'left', 25.0, 11.0, (0.0, 16.0, math.pi)),
                 Setpoint(angles, 1.0, kappa, field.time_ns)])
    field.run_to(field.time_ns + STEP_NS)
    assert field.reading().speed == 1.0
    assert field.reading().yaw_rate == pytest.approx(kappa, rel=1e-12)
    field.event(Completed(1))
    field.run_to(field.time_ns + STEP_NS)
    assert field.reading().speed == V and field.reading().yaw_rate == 0.0


def test_a_new_actuator_acts_from_the_next_step():
    field, _ = in_turn()
    with pytest.raises(ValueError, match='Actuator'):
        field.set_actuator(0.1)
    field.set_actuator(Actuator(0.5))
    angles = tuple(float(a) for a in wheel_angles(Vehicle('II'), [0.2])[0])
    field.setpoint(Setpoint(angles, V, V * 0.2, field.time_ns + PERIOD_NS))
    field.step()
    # A 0.5 s lag: after 5 ms the wheels have turned about 1 % of the way.
    assert 0.005 * V * 0.2 < field.reading().yaw_rate < 0.015 * V * 0.2
    assert field.settings.actuator == Actuator(0.5)


# -- any sequence of inputs ---------------------------------------------------------------

INPUTS = st.lists(st.one_of(
    st.just('step'), st.just('step'), st.just('step'), st.just('miss'), st.just('silent'),
    st.builds(Planned, st.sampled_from([1, 2]), st.just('u'), st.just('left'),
              st.just(25.0), st.just(1.0), st.sampled_from([(0.5, 0.2, 0.0),
                                                            (0.0, 16.0, math.pi)])),
    st.builds(Started, st.sampled_from([1, 2]), st.integers(0, 10**10)),
    st.builds(Completed, st.sampled_from([1, 2])),
    st.builds(Rejected, st.just('no')),
    st.builds(Aborted, st.sampled_from([1, 2]), st.just('lost')),
    st.builds(Replaced, st.sampled_from([1, 2])),
    st.builds(lambda dt, zero: ('setpoint', dt, zero), st.integers(-2 * 10**9, 10**8),
              st.booleans()),
), max_size=400)


@settings(max_examples=150, deadline=None)
@given(inputs=INPUTS, passes=st.integers(1, 3))
def test_whatever_the_planner_says_the_field_keeps_to_its_transitions(inputs, passes):
    field = Field(field_settings(passes=passes, pass_length=0.5))
    field.start(0)
    angles = tuple(float(a) for a in wheel_angles(Vehicle('II'), [0.1])[0])
    ended = False
    for item in inputs:
        before = field.phase
        if item == 'step':
            out = field.step() if field.can_step else ()
        elif item == 'miss':
            if field.blocked and field.phase is Phase.TURN:
                field.miss_setpoint()
            out = ()
        elif item == 'silent':
            out = field.planner_silent(1.0)
        elif isinstance(item, tuple):
            _, dt, zero = item
            sp = Setpoint(STRAIGHT.angles if zero else angles, V, 0.0 if zero else 0.1 * V,
                          field.time_ns + dt)
            out = field.setpoint(sp)
        else:
            out = field.event(item)
        after = field.phase
        assert after is before or after in TRANSITIONS[before], (before, after)
        if ended:
            assert out == (), 'a finished field said more'
        assert bool(of(Failed, out)) == (after is Phase.FAILED and before is not after)
        assert bool(of(FieldDone, out)) == (after is Phase.DONE and before is not after)
        ended = after in (Phase.DONE, Phase.FAILED)
    assert len(field.results) <= passes - 1


# -- whole fields, worked with the planner's stand-in ---------------------------------------

_FIELDS = {}


def worked(kind, width, model, lag=0.0, compensate=False, **kw):
    """Work a field once per arguments with the stand-in; return its records."""
    key = (kind, width, model, lag, compensate, tuple(sorted(kw.items())))
    if key not in _FIELDS:
        planner = PlannerStandIn(kind, width, Vehicle(model), lag if compensate else 0.0)
        _FIELDS[key] = work(field_settings(model, lag, **kw), planner)
    return _FIELDS[key]


def test_the_demo_field_closes_as_the_readme_shows():
    # make run: six 30 m passes, 16 m apart, auto turns, model II, the ideal machine.
    records = worked('auto', 16.0, 'II', passes=6, pass_length=30.0,
                     start=Pose2D(0.0, 30.0, -math.pi / 2))
    turns = of(TurnResult, records)
    assert [t.side for t in turns] == ['left', 'right'] * 2 + ['left']
    assert {t.kind for t in turns} == {'auto:u-arc'}
    for t in turns:
        assert f'{t.width:.2f} {t.duration:.2f}' == '16.00 9.94'
        assert f'{t.lateral_error * 1e3:+.3f}' == ('-0.035' if t.side == 'left' else '+0.035')
        assert f'{math.degrees(t.heading_error):+.5f}' == (
            '+0.00007' if t.side == 'left' else '-0.00007')
        assert t.missed_setpoints == 0 and t.max_setpoint_gap == pytest.approx(0.02)
    (done,) = of(FieldDone, records)
    assert f'{done.worst_lateral_error:.6f}' == '0.000035' and done.turns == 5
    assert done.passes == 6 and round(done.sim_time) == 136
    assert of(PassEndReached, records)[-1].last


@pytest.mark.parametrize('model', MODELS)
@pytest.mark.parametrize('kind, width', TURNS)
def test_a_steering_lag_of_a_tenth_of_a_second_costs_10_to_13_mm(kind, width, model):
    # One turn per field (the other side is its mirror image: the demo shows it).
    ideal = of(TurnResult, worked(kind, width, model, passes=2))
    lagged = of(TurnResult, worked(kind, width, model, 0.1, passes=2))
    compensated = of(TurnResult, worked(kind, width, model, 0.1, compensate=True, passes=2))
    assert len(ideal) == len(lagged) == len(compensated) == 1
    # The 50 Hz hold's error: 0.035-0.042 mm.
    assert all(0.03e-3 < abs(t.lateral_error) < 0.045e-3 for t in ideal)
    for t in lagged:
        # Always outside the turn; 10-13 mm as the README rounds it (9.8-13.4 mm).
        outside = -1.0 if t.side == 'left' else 1.0
        assert 9.5e-3 <= t.lateral_error * outside <= 13.5e-3
    assert min(t.time_error for t in lagged) > max(t.time_error for t in ideal)
    # Told the lag, the planner streams its inverse: 0.02-0.17 mm (the auto turns'
    # transitions are as short as 0.8 of the rate limit allows, the 50 Hz hold of the
    # lead costs most there).
    assert all(0.02e-3 <= abs(t.lateral_error) <= 0.18e-3 for t in compensated)


@pytest.mark.parametrize('scale, kind', [(0.7, 'u'), (1.3, 'auto')])
def test_a_tractor_off_the_planned_speed_misses_as_it_does_behind_the_nodes(scale, kind):
    # test_follow_closed_loop's time-indexed runs: 0.2 s lag, told to the
    # planner; the nodes measured these (sim time, lockstep).
    width = 16.0 if kind == 'u' else 8.0
    records = worked(kind, width, 'II', 0.2, compensate=True, passes=2, speed_scale=scale)
    if scale < 1.0:
        (failed,) = of(Failed, records)
        assert failed.reason == 'turn 1 never reached the start line of the next pass'
        miss = failed.missed.miss
        assert (miss.along, miss.lateral, miss.heading) == pytest.approx(
            (-6.343468849074133, 3.52572750971757, -0.9424812356892329), abs=1e-9)
    else:
        (turn,) = of(TurnResult, records)
        assert turn.lateral_error == pytest.approx(-0.22906258666846924, abs=1e-9)
