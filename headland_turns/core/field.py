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
A field worked by a kinematic tractor: passes, pass ends and the planner's turns.

The tractor drives straight passes of ``pass_length``.  At each pass end it
asks the planner for a turn, follows the planner's setpoints (wheel angles
and speed) through it, measures where it crosses the start line of the next
pass (the closing error, ``kinematic_model.crossing``) and drives that pass.
After the last pass the field is done; a planner that refuses, abandons or
never streams a turn fails it, and so does a turn that never reaches the
next pass.

``Field`` is that as a state machine over ``Phase``::

    CONNECTING -> PASS -> AWAIT_TURN -> TURN -> PASS -> ... -> DONE
                              |          |
                              +----------+--> FAILED

Inputs are method calls: ``start``, ``setpoint`` (one complete setpoint),
``event`` (a planner event, decoded), ``step`` (lockstep: one integration
step, ending on the next control tick) or ``run_to`` (wall clock: integrate
up to a time), ``miss_setpoint`` and ``planner_silent`` (the caller judges
real time).  Each returns the typed records of what happened, in order:
``Moved``, ``PassEndReached``, ``OffSchedule``, ``TurnResult``,
``FieldDone``, ``Failed``.  No ROS: the ``field_sim`` node adapts it to
topics and the clock.

Two ways to keep time (``FieldSettings.lockstep``): in lockstep the field
owns the time and, at each control period of a turn, waits for the
planner's setpoint for that instant (``blocked``) before integrating on;
the turn's stream ends with the planner's ``completed`` and its
straight-ahead setpoint, whichever comes last.  On the wall clock it
integrates whatever setpoints it holds, and ``completed`` ends the stream.
"""

from dataclasses import dataclass, field, replace
import enum
import math

from headland_turns.core.frames import Pose2D
from headland_turns.core.kinematic_model import (
    Actuator, closing_error, ClosingError, crossing, curvature_from_wheels, SimState, step)
from headland_turns.core.steering import Vehicle
from headland_turns.core.validation import require_finite, require_positive

#: Every wheel straight ahead, WHEELS order.
STRAIGHT = (0.0, 0.0, 0.0, 0.0)
#: The first setpoint of a turn may be stamped at most this long before now (lockstep), ns.
FIRST_SETPOINT_AGE_NS = 10**9
#: After the planner's stream ends, the tractor drives at most this far (or a pass
#: length, if longer) looking for the next pass's start line, m.
MIN_SEARCH = 10.0
#: Odometer slack that still counts as having reached the pass end, m.
PASS_END_SLACK = 1e-9
#: On the wall clock, the longest gap between two steps the tractor drives through, ns.
MAX_WALL_GAP_NS = 10 * 10**9
#: "Not before the end of the field": time to a pass end when none is due, ns.
_NEVER_NS = 10**15


class Phase(enum.Enum):
    """Where the field is: connecting, on a pass, at a pass end, in a turn, or finished."""

    CONNECTING = 'connecting'   # the planner is not there yet
    PASS = 'pass'               # driving a pass
    AWAIT_TURN = 'await_turn'   # at a pass end: the planner's turn is not streaming yet
    TURN = 'turn'               # following the turn, then on to the next pass's start line
    DONE = 'done'
    FAILED = 'failed'


#: The only transitions there are.
TRANSITIONS = {
    Phase.CONNECTING: frozenset({Phase.PASS}),
    Phase.PASS: frozenset({Phase.AWAIT_TURN, Phase.DONE}),
    Phase.AWAIT_TURN: frozenset({Phase.TURN, Phase.FAILED}),
    Phase.TURN: frozenset({Phase.PASS, Phase.FAILED}),
    Phase.DONE: frozenset(),
    Phase.FAILED: frozenset(),
}


@dataclass(frozen=True)
class FieldSettings:
    """
    The field, the machine and how time is kept.

    ``passes`` straight passes of ``pass_length`` m at ``speed`` m/s from
    ``start``; the planner streams one setpoint per ``control_period_ns``;
    the tractor integrates in steps of ``step_ns``.  ``lockstep``: the field
    owns the time and waits for every setpoint; otherwise it follows a wall
    clock.  The disturbances make the tractor disobey the plan:
    ``speed_scale`` times the commanded speed, ``slip`` the fraction of the
    wheels' curvature lost sideways, ``start_offset`` m to the left of the
    pass end it reports.  ``pass_lengths`` (m, one per pass), when given,
    replaces ``pass_length`` pass by pass: a whole field's swaths, each as
    long as the worked area lets it be.
    """

    vehicle: Vehicle
    actuator: Actuator
    passes: int
    pass_length: float
    speed: float
    start: Pose2D
    control_period_ns: int
    step_ns: int
    lockstep: bool = True
    speed_scale: float = 1.0
    slip: float = 0.0
    start_offset: float = 0.0
    pass_lengths: tuple = ()

    def __post_init__(self):
        if not isinstance(self.vehicle, Vehicle) or not isinstance(self.actuator, Actuator):
            raise ValueError(f'a field needs a Vehicle and an Actuator, got {self.vehicle!r} '
                             f'and {self.actuator!r}')
        if not isinstance(self.start, Pose2D):
            raise ValueError(f'the first pass must start at a Pose2D, got {self.start!r}')
        _require_count('passes', self.passes, 1)
        _require_count('control period (ns)', self.control_period_ns, 1)
        _require_count('integration step (ns)', self.step_ns, 1)
        for name in ('pass_length', 'speed', 'speed_scale'):
            object.__setattr__(self, name, require_positive(name, getattr(self, name)))
        slip = require_finite('slip', self.slip)
        if not 0.0 <= slip < 1.0:
            raise ValueError(f'slip must be in [0, 1): the fraction of curvature lost, '
                             f'got {self.slip!r}')
        object.__setattr__(self, 'slip', slip)
        object.__setattr__(self, 'start_offset',
                           require_finite('start offset', self.start_offset))
        lengths = tuple(require_positive(f'length of pass {i}', v)
                        for i, v in enumerate(self.pass_lengths, 1))
        if lengths and len(lengths) != self.passes:
            raise ValueError(f'pass_lengths gives {len(lengths)} lengths for {self.passes} '
                             'passes: one per pass, or none (every pass pass_length long)')
        object.__setattr__(self, 'pass_lengths', lengths)

    def length_of(self, number: int) -> float:
        """Return the length of pass ``number`` (1-based), m."""
        return self.pass_lengths[number - 1] if self.pass_lengths else self.pass_length


def _require_count(name, value, least):
    if isinstance(value, bool) or not isinstance(value, int) or value < least:
        raise ValueError(f'{name} must be a whole number >= {least}, got {value!r}')


# -- inputs ---------------------------------------------------------------------

@dataclass(frozen=True)
class Setpoint:
    """
    One complete setpoint of the planner's stream.

    ``angles``: the four commanded wheel angles, rad, WHEELS order (0 for
    unsteered wheels); ``speed`` m/s and ``yaw_rate`` rad/s of the reference;
    ``stamp_ns`` the planner's time of it.
    """

    angles: tuple
    speed: float
    yaw_rate: float
    stamp_ns: int

    def __post_init__(self):
        angles = tuple(float(a) for a in self.angles)
        if len(angles) != 4:
            raise ValueError(f'a setpoint holds 4 wheel angles (fl, fr, rl, rr), got '
                             f'{self.angles!r}')
        object.__setattr__(self, 'angles', angles)

    @property
    def straight_ahead(self) -> bool:
        """Tell whether this is the planner's last word: wheels straight, no yaw."""
        return self.yaw_rate == 0.0 and not any(self.angles)


@dataclass(frozen=True)
class Planned:
    """The planner planned turn ``turn_number``; ``end_pose`` is the next pass's start."""

    turn_number: int
    kind: str
    side: str
    length: float
    duration: float
    end_pose: tuple     # (x, y, heading) in the pass end's frame, m, m, rad


@dataclass(frozen=True)
class Started:
    """The planner started streaming turn ``turn_number``: its time zero, ns."""

    turn_number: int
    start_ns: int


@dataclass(frozen=True)
class Completed:
    """The planner streamed all of turn ``turn_number``."""

    turn_number: int


@dataclass(frozen=True)
class Rejected:
    """The planner refused the pass end, for ``reason``."""

    reason: str


@dataclass(frozen=True)
class Aborted:
    """The planner gave up on turn ``turn_number`` mid-turn, for ``reason``."""

    turn_number: int
    reason: str


@dataclass(frozen=True)
class Replaced:
    """A newer pass end replaced turn ``turn_number`` at the planner."""

    turn_number: int
    reason: str = 'a new pass end'


PlannerEvent = Planned | Started | Completed | Rejected | Aborted | Replaced


# -- outputs --------------------------------------------------------------------

@dataclass(frozen=True)
class Reading:
    """What the tractor's odometry reads at ``t_ns``: its state, speed (m/s), yaw rate."""

    t_ns: int
    state: SimState
    speed: float
    yaw_rate: float


@dataclass(frozen=True)
class Moved:
    """The tractor drove on to ``reading``; ``control_tick``: a control period starts."""

    reading: Reading
    control_tick: bool = False


@dataclass(frozen=True)
class PassEndReached:
    """
    Pass ``number`` ended at ``reading`` (the pose to report), ``time`` s into the field.

    Unless it was the ``last`` pass, the field now waits for the planner's
    turn from that pose.
    """

    number: int
    reading: Reading
    time: float
    last: bool


@dataclass(frozen=True)
class OffSchedule:
    """A setpoint was stamped ``stamp_ns``, not on the control tick ``expected_ns``."""

    stamp_ns: int
    expected_ns: int


@dataclass(frozen=True)
class TurnResult:
    """
    How turn ``turn_number`` met the next pass.

    ``lateral_error`` (m, to the left of the next pass) and ``heading_error``
    (rad) are the closing error where the tractor crossed the next pass's
    start line, ``time_error`` (s) how much later than the plan's duration
    after the planner's time zero; ``start_offset`` (s) from the pass end to
    that time zero.  ``setpoints`` were applied, ``missed_setpoints`` waited
    out, and one was held at most ``max_setpoint_gap`` s.
    """

    turn_number: int
    kind: str
    side: str
    width: float
    length: float
    duration: float
    lateral_error: float
    heading_error: float
    time_error: float
    start_offset: float
    setpoints: int
    missed_setpoints: int
    max_setpoint_gap: float
    pass_end: Pose2D
    next_pass_start: Pose2D


@dataclass(frozen=True)
class FieldDone:
    """Every pass driven: the worst closing errors (m, rad) and the field's time, s."""

    passes: int
    turns: int
    worst_lateral_error: float
    worst_heading_error: float
    sim_time: float


@dataclass(frozen=True)
class MissedTurn:
    """Turn ``turn_number`` never reached the next pass: ``miss`` where its stream ended."""

    turn_number: int
    kind: str
    side: str
    width: float
    duration: float
    miss: ClosingError
    pass_end: Pose2D
    next_pass_start: Pose2D


@dataclass(frozen=True)
class Failed:
    """The field failed for ``reason``; ``missed`` if a turn never reached the next pass."""

    reason: str
    missed: MissedTurn | None = None


# -- the field --------------------------------------------------------------------

@dataclass(frozen=True)
class _Crossing:
    """Where the tractor crossed the next pass's start line: error, time (ns), odometer (m)."""

    error: ClosingError
    time_ns: float
    odometer: float


@dataclass
class _Turn:
    """The turn in progress, from its pass end to the next pass: the field's own state."""

    number: int
    pass_end: Pose2D
    pass_end_ns: int
    planned: Planned | None = None
    start: tuple | None = None          # the next pass's start (x, y, yaw)
    start_ns: int | None = None         # stamp of the stream's first setpoint
    started_ns: int | None = None       # the planner's time zero (Started)
    next_tick_ns: int | None = None     # the next control period's start (lockstep)
    setpoints: int = 0
    last_setpoint_ns: int | None = None  # when the last one was applied (the field's time)
    max_gap_ns: int = 0                  # longest time one setpoint was held
    last_zero: bool = False             # the last setpoint was the straight-ahead one
    completed: bool = False             # the planner said Completed
    stream_done: bool = False
    stream_end_odometer: float = 0.0
    stream_end_error: ClosingError | None = None
    missed: int = 0
    crossed: _Crossing | None = None
    off_schedule: bool = False

    @property
    def origin_ns(self) -> int:
        """Return the planner's time zero of the stream, ns (its clock)."""
        origin = self.started_ns if self.started_ns is not None else self.start_ns
        # Asked only of a turn that has streamed: its first setpoint set start_ns.
        assert origin is not None, f'turn {self.number} has not started streaming'
        return origin

    @property
    def tick_ns(self) -> int:
        """Return the next control tick, ns: the stream's first setpoint scheduled it."""
        # Only a streaming turn (phase TURN, or an off-schedule stamp) has a tick.
        assert self.next_tick_ns is not None, f'turn {self.number} has no setpoint yet'
        return self.next_tick_ns

    def waits_at(self, t_ns: int) -> bool:
        """Tell whether the lockstep must wait at ``t_ns`` for this turn's next setpoint."""
        if self.stream_done or t_ns < self.tick_ns:
            return False
        # At a control period's start: wait for its setpoint, unless the planner
        # has finished (its Completed and its straight-ahead setpoint, both).
        return not (self.completed and self.last_zero)

    def take(self, sp: Setpoint, t_ns: int, period_ns: int):
        """Count setpoint ``sp``, applied at ``t_ns``, and schedule the next control tick."""
        self.setpoints += 1
        if self.last_setpoint_ns is not None:
            self.max_gap_ns = max(self.max_gap_ns, t_ns - self.last_setpoint_ns)
        self.last_setpoint_ns = t_ns
        self.last_zero = sp.straight_ahead
        # The caller set start_ns from the stream's first setpoint before taking it.
        start_ns = self.start_ns
        assert start_ns is not None, f'turn {self.number} took a setpoint before its first'
        # The planner's timer fires at start + n period and skips missed periods (rcl).
        self.next_tick_ns = start_ns + ((sp.stamp_ns - start_ns) // period_ns + 1) * period_ns

    def cross(self, before: SimState, after: SimState, t0_ns: int, dt_ns: int,
              odometer: float, v: float):
        """Note where the step from ``before`` to ``after`` crossed the next pass's start line."""
        if self.start is None or self.crossed is not None:
            return
        hit = crossing(self.start, before, after)
        if hit is not None:
            f, error = hit
            dt = dt_ns * 1e-9
            self.crossed = _Crossing(error, t0_ns + f * dt_ns, odometer - (1.0 - f) * v * dt)

    def result(self) -> TurnResult:
        """Return the result of this turn, which crossed the next pass's start line."""
        planned, crossed, start, origin = self.planned, self.crossed, self.start, self.origin_ns
        # Only a planned turn has a start line (_plan sets both) to cross.
        assert planned is not None and crossed is not None and start is not None, \
            f'turn {self.number} has not crossed the next pass\'s start line'
        return TurnResult(
            turn_number=self.number, kind=planned.kind, side=planned.side,
            width=abs(planned.end_pose[1]), length=planned.length, duration=planned.duration,
            lateral_error=crossed.error.lateral, heading_error=crossed.error.heading,
            time_error=(crossed.time_ns - origin) * 1e-9 - planned.duration,
            start_offset=(self.pass_end_ns - origin) * 1e-9,
            setpoints=self.setpoints, missed_setpoints=self.missed,
            max_setpoint_gap=self.max_gap_ns * 1e-9,
            pass_end=self.pass_end, next_pass_start=Pose2D(*start))

    def missed_turn(self) -> MissedTurn:
        """Return this turn as one that never reached the next pass."""
        planned, start, miss = self.planned, self.start, self.stream_end_error
        # A turn streams only once planned (phase TURN), and a planned turn has a
        # start line, so the end of its stream measured the miss from it.
        assert planned is not None and start is not None and miss is not None, \
            f'turn {self.number} was not planned or its stream has not ended'
        return MissedTurn(self.number, planned.kind, planned.side, abs(planned.end_pose[1]),
                          planned.duration, miss, self.pass_end, Pose2D(*start))


@dataclass
class _Motion:
    """The tractor: its state, the held command, the commanded speed, time and odometer."""

    state: SimState
    command: tuple = STRAIGHT
    speed: float = 0.0
    kappa: float = 0.0      # of the actual wheel angles (slip included), 1/m
    t_ns: int = 0
    odometer: float = 0.0   # m driven since the start


@dataclass
class _Progress:
    """How far the field is: the pass, the odometer reading of its end, the results."""

    number: int = 1
    pass_end_at: float = 0.0
    t0_ns: int = 0
    results: list = field(default_factory=list)


class Field:
    """A field worked pass by pass, turn by turn; see the module's docstring."""

    def __init__(self, settings: FieldSettings):
        if not isinstance(settings, FieldSettings):
            raise ValueError(f'a Field needs FieldSettings, got {settings!r}')
        s = settings
        self._settings = s
        self._phase = Phase.CONNECTING
        self._motion = _Motion(SimState(s.start.x, s.start.y, s.start.yaw), speed=s.speed)
        self._progress = _Progress(pass_end_at=s.length_of(1))
        # From a pass end to the next pass (AWAIT_TURN, TURN); None on a pass.
        self._turn: _Turn | None = None

    # -- what the caller may ask ---------------------------------------------------

    @property
    def _active_turn(self) -> _Turn:
        """Return the turn in progress: there is one at a pass end and in a turn."""
        turn = self._turn
        assert turn is not None, f'no turn in progress in phase {self._phase.value}'
        return turn

    @property
    def settings(self) -> FieldSettings:
        """Return the settings the field runs with."""
        return self._settings

    @property
    def phase(self) -> Phase:
        """Return the phase the field is in."""
        return self._phase

    @property
    def time_ns(self) -> int:
        """Return the field's time, ns (the node clock's on the wall clock)."""
        return self._motion.t_ns

    @property
    def results(self) -> tuple:
        """Return the TurnResult of every turn so far."""
        return tuple(self._progress.results)

    @property
    def expects_setpoints(self) -> bool:
        """Tell whether the field listens to the planner: at a pass end or in a turn."""
        return self._phase in (Phase.AWAIT_TURN, Phase.TURN)

    @property
    def blocked(self) -> bool:
        """Tell whether the lockstep must wait for the planner before integrating on."""
        if self._phase is Phase.AWAIT_TURN:
            return True
        return self._phase is Phase.TURN and self._active_turn.waits_at(self._motion.t_ns)

    @property
    def can_step(self) -> bool:
        """Tell whether ``step`` may integrate now: on a pass or in a turn, not blocked."""
        return self._phase in (Phase.PASS, Phase.TURN) and not self.blocked

    def reading(self) -> Reading:
        """Return what odometry reads now: the actual speed, and the yaw rate it drives."""
        m = self._motion
        v = self._actual_speed()
        return Reading(m.t_ns, m.state, v, v * m.kappa)

    def set_actuator(self, actuator: Actuator):
        """Change the steering actuator (lag, rate limit) from the next step on."""
        if not isinstance(actuator, Actuator):
            raise ValueError(f'the actuator must be an Actuator, got {actuator!r}')
        self._settings = replace(self._settings, actuator=actuator)

    # -- inputs ------------------------------------------------------------------------

    def start(self, t_ns: int = 0) -> tuple:
        """Drive the first pass from ``t_ns``, the field's time zero: the planner is there."""
        self._go(Phase.PASS)
        m = self._motion
        m.t_ns = self._progress.t0_ns = t_ns
        return ()

    def step(self) -> tuple:
        """
        Integrate one step in lockstep; return what happened.

        The step is ``step_ns`` long at most, and ends on the next control
        tick of a turn and at a pass end.  Raises ValueError unless
        ``can_step``.
        """
        if not self._settings.lockstep:
            raise ValueError('step() keeps the lockstep; on the wall clock call run_to()')
        if not self.can_step:
            raise ValueError(f'cannot step in phase {self._phase.value}'
                             + (': waiting for the planner' if self.blocked else ''))
        if self._phase is Phase.TURN:
            self._roll_tick()
        dt_ns = min(self._settings.step_ns, self._ns_to_tick(), self._ns_to_pass_end())
        self._integrate(dt_ns)
        tick = self._phase is Phase.TURN and self._motion.t_ns == self._active_turn.tick_ns
        return (Moved(self.reading(), tick),) + self._after_step()

    def run_to(self, now_ns: int) -> tuple:
        """
        Integrate on the wall clock up to ``now_ns``; return what happened.

        The whole gap since the field's time is driven, in steps of at most
        ``step_ns`` split at the pass end, with the command held: a tractor
        drives on while its simulator is stalled, and a stall that made it
        drive less would put it behind a stream indexed by time.  A time at
        or before the field's does nothing; a gap over ``MAX_WALL_GAP_NS``
        (a paused process, a clock set forward) fails the field.
        """
        if self._settings.lockstep:
            raise ValueError('run_to() follows a wall clock; in lockstep call step()')
        if self._phase not in (Phase.PASS, Phase.AWAIT_TURN, Phase.TURN):
            return ()
        m = self._motion
        gap_ns = now_ns - m.t_ns
        if gap_ns <= 0:
            return ()
        if gap_ns > MAX_WALL_GAP_NS:
            return (self._fail(f'the wall clock moved {gap_ns * 1e-9:.1f} s between two '
                               f'steps, over {MAX_WALL_GAP_NS * 1e-9:g} s: a paused process '
                               'or a clock set forward; the tractor\'s motion is unknown'),)
        out: tuple = ()
        while m.t_ns < now_ns and self._phase in (Phase.PASS, Phase.AWAIT_TURN, Phase.TURN):
            part = min(now_ns - m.t_ns, self._settings.step_ns, self._ns_to_pass_end())
            self._integrate(part)
            out += (Moved(self.reading()),) + self._after_step()
        m.t_ns = max(m.t_ns, now_ns)
        return out

    def setpoint(self, sp: Setpoint) -> tuple:
        """Hold setpoint ``sp`` from now on; return what that caused."""
        if not self.expects_setpoints:
            return ()
        turn = self._active_turn
        if turn.stream_done:
            return ()
        out: tuple = ()
        if turn.start_ns is None:
            failed = self._check_first_stamp(sp.stamp_ns)
            if failed:
                return failed
            turn.start_ns = sp.stamp_ns
        elif (self._settings.lockstep and sp.stamp_ns != turn.tick_ns
              and not turn.off_schedule):
            turn.off_schedule = True
            out = (OffSchedule(sp.stamp_ns, turn.tick_ns),)
        turn.take(sp, self._motion.t_ns, self._settings.control_period_ns)
        self._motion.command, self._motion.speed = sp.angles, sp.speed
        self._maybe_begin_turn()
        return out

    def event(self, ev: PlannerEvent) -> tuple:
        """Take in the planner's event ``ev``; return what that caused."""
        if not self.expects_setpoints:
            return ()
        turn = self._active_turn
        if isinstance(ev, Rejected):
            if self._phase is Phase.AWAIT_TURN:
                return (self._fail(f'the planner rejected pass end {turn.number}: '
                                   f'{ev.reason}'),)
            return ()
        if isinstance(ev, Planned) and turn.planned is None:
            self._plan(turn, ev)
            return ()
        if turn.planned is None or ev.turn_number != turn.planned.turn_number:
            return ()     # another turn's (a late one's, or the planner's history)
        return self._own_event(turn, ev)

    def miss_setpoint(self) -> int:
        """
        Give up waiting for the setpoint of this control tick; return the tick, ns.

        The last setpoint stays held for one more period (lockstep only).
        """
        if not self.blocked or self._phase is not Phase.TURN:
            raise ValueError('no setpoint is awaited: the lockstep is not blocked in a turn')
        turn = self._active_turn
        tick = turn.tick_ns
        turn.missed += 1
        turn.next_tick_ns = tick + self._settings.control_period_ns
        return tick

    def planner_silent(self, timeout: float) -> tuple:
        """Fail the field: the planner did not answer the pass end within ``timeout`` s."""
        if self._phase is not Phase.AWAIT_TURN:
            return ()
        hint = ' with use_sim_time:=true?' if self._settings.lockstep else '?'
        number = self._active_turn.number
        return (self._fail(f'the planner did not answer pass end {number} within '
                           f'{timeout:g} s: is it running in this namespace' + hint),)

    # -- transitions -------------------------------------------------------------------

    def _go(self, phase: Phase):
        """Enter ``phase``: every change of phase passes here, along TRANSITIONS."""
        if phase not in TRANSITIONS[self._phase]:
            raise ValueError(f'the field cannot go from {self._phase.value} to {phase.value}')
        self._phase = phase

    def _maybe_begin_turn(self):
        if self._phase is not Phase.AWAIT_TURN:
            return
        turn = self._active_turn
        if turn.planned and turn.start_ns is not None:
            self._go(Phase.TURN)

    def _after_step(self) -> tuple:
        """Return what the last step reached: a pass end, the next pass, or nowhere."""
        m = self._motion
        if (self._phase is Phase.PASS
                and m.odometer >= self._progress.pass_end_at - PASS_END_SLACK):
            m.odometer = max(m.odometer, self._progress.pass_end_at)
            return self._pass_end()
        if self._phase is not Phase.TURN:
            return ()
        turn = self._active_turn
        if not turn.stream_done:
            return ()
        if turn.crossed is not None:
            return (self._finish_turn(turn, turn.crossed),)
        if m.odometer > turn.stream_end_odometer + max(self._settings.pass_length, MIN_SEARCH):
            return (self._fail(f'turn {turn.number} never reached the start line of the next '
                               'pass', turn.missed_turn()),)
        return ()

    def _pass_end(self) -> tuple:
        s, m, progress = self._settings, self._motion, self._progress
        reached = PassEndReached(progress.number, self.reading(),
                                 (m.t_ns - progress.t0_ns) * 1e-9, progress.number >= s.passes)
        if reached.last:
            self._go(Phase.DONE)
            return reached, self._field_done()
        state = m.state
        m.command = STRAIGHT
        self._turn = _Turn(progress.number, Pose2D(state.x, state.y, state.yaw), m.t_ns)
        self._go(Phase.AWAIT_TURN)
        if s.start_offset:
            # The tractor is not quite where the pass end it reports says.
            m.state = SimState(state.x - s.start_offset * math.sin(state.yaw),
                               state.y + s.start_offset * math.cos(state.yaw), state.yaw,
                               state.angles)
        return (reached,)

    def _finish_turn(self, turn: _Turn, crossed: _Crossing) -> TurnResult:
        """End ``turn``, which ``crossed`` the next pass's start line: on to that pass."""
        progress = self._progress
        result = turn.result()
        progress.results.append(result)
        progress.number += 1
        progress.pass_end_at = crossed.odometer + self._settings.length_of(progress.number)
        self._turn = None
        self._go(Phase.PASS)
        return result

    def _field_done(self) -> FieldDone:
        results, progress = self._progress.results, self._progress
        return FieldDone(
            passes=progress.number, turns=len(results),
            worst_lateral_error=max((abs(r.lateral_error) for r in results), default=0.0),
            worst_heading_error=max((abs(r.heading_error) for r in results), default=0.0),
            sim_time=(self._motion.t_ns - progress.t0_ns) * 1e-9)

    def _fail(self, reason: str, missed: MissedTurn | None = None) -> Failed:
        self._go(Phase.FAILED)
        return Failed(reason, missed)

    # -- the planner's stream -----------------------------------------------------------

    def _check_first_stamp(self, stamp_ns: int) -> tuple:
        """Fail a lockstep field whose first setpoint is not stamped in its own time."""
        t_ns = self._motion.t_ns
        if not self._settings.lockstep or t_ns - FIRST_SETPOINT_AGE_NS <= stamp_ns <= t_ns:
            return ()
        return (self._fail(f'the first setpoint is stamped {stamp_ns * 1e-9:.3f} s but the '
                           f'simulated time is {t_ns * 1e-9:.3f} s: run the planner '
                           'with use_sim_time:=true'),)

    def _plan(self, turn: _Turn, planned: Planned):
        turn.planned = planned
        x, y, yaw = turn.pass_end.apply(*planned.end_pose)
        turn.start = (float(x), float(y), float(yaw))
        self._maybe_begin_turn()

    def _own_event(self, turn: _Turn, ev: PlannerEvent) -> tuple:
        """Take in an event about the turn in progress."""
        if isinstance(ev, Started):
            # The planner's own time zero: on the wall clock its first setpoint's
            # stamp is a few microseconds later.
            turn.started_ns = ev.start_ns
        elif isinstance(ev, Completed):
            turn.completed = True
            if not self._settings.lockstep:
                self._end_stream(turn)
        elif isinstance(ev, (Aborted, Replaced)):
            kind = 'aborted' if isinstance(ev, Aborted) else 'replaced'
            return (self._fail(f'the planner {kind} turn {turn.number}: {ev.reason}'),)
        return ()

    def _end_stream(self, turn: _Turn):
        """Take over from the planner: wheels straight, the pass speed."""
        if turn.stream_done:
            return
        m = self._motion
        turn.stream_done = True
        turn.stream_end_odometer = m.odometer
        if turn.start is not None:
            turn.stream_end_error = closing_error(turn.start, m.state.x, m.state.y, m.state.yaw)
        m.command, m.speed = STRAIGHT, self._settings.speed

    # -- the tractor ----------------------------------------------------------------------

    def _roll_tick(self):
        """At or past a control tick, and not blocked: the planner has finished its stream."""
        turn, t_ns = self._active_turn, self._motion.t_ns
        if t_ns >= turn.tick_ns:
            self._end_stream(turn)
        while turn.tick_ns <= t_ns:
            # Steps keep ending on control periods, whenever the events came.
            turn.next_tick_ns = turn.tick_ns + self._settings.control_period_ns

    def _ns_to_tick(self) -> int:
        """Return the time to the next control tick of a turn, ns (large if not in one)."""
        if self._phase is not Phase.TURN:
            return _NEVER_NS
        return self._active_turn.tick_ns - self._motion.t_ns

    def _ns_to_pass_end(self) -> int:
        """Return the time to the pass end at the present speed, ns (large if not due)."""
        if self._phase is not Phase.PASS:
            return _NEVER_NS
        remaining = self._progress.pass_end_at - self._motion.odometer
        if remaining <= 0.0:
            return 0
        return max(1, round(remaining / self._actual_speed() * 1e9))

    def _actual_speed(self) -> float:
        """Return the speed the tractor really drives: the commanded one, disturbed."""
        return self._motion.speed * self._settings.speed_scale

    def _integrate(self, dt_ns: int):
        s, m = self._settings, self._motion
        before, t0_ns = m.state, m.t_ns
        dt = dt_ns * 1e-9
        v = self._actual_speed()
        m.state = step(s.vehicle, s.actuator, before, m.command, v, dt, s.slip)
        m.kappa = (1.0 - s.slip) * curvature_from_wheels(s.vehicle, m.state.angles)
        m.odometer += v * dt
        m.t_ns = t0_ns + dt_ns
        if self._turn is not None:
            self._turn.cross(before, m.state, t0_ns, dt_ns, m.odometer, v)
