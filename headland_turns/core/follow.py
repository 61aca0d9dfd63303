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
Following a planned turn: a time or an odometry sample in, a steering setpoint out.

A ``Follower`` is one turn being driven, with its state explicit: the progress
s along the turn, the path curvature last commanded, the wheels' curvature,
the grip estimate, when the turn started and whether it is still streaming.
It is a frozen record; every step returns the next follower and the
``Setpoint`` to stream:

- ``start`` begins a turn at a pass end.  Indexed by odometry, it refuses to
  start blind (ValueError with the reason): the machine must be seen, fresh,
  in the pass end's frame and on the path.
- ``Follower.at_time`` streams the plan at the time since the turn's start
  (the node clock's), and completes when the turn's duration has passed.
- ``Follower.at_odometry`` streams the setpoint for where odometry says the
  machine is (``tracking``: projection, preview, feedback, grip), and
  completes when its progress reaches the end of the turn.
- ``Follower.abort`` stops the machine: zero speed, the last steering held.
  The aborted follower holds that stop: ``Follower.step``, the node's one
  call per control tick, returns it at every tick (``Follower.held``) until
  the node drops the turn for a new pass end or a reset.

Whatever is wrong with a sample (missing, old, in another frame, not finite,
tilted, off the path) or with the clock becomes an abort with its reason,
never an exception: the stream must always say something to the machine.
The completed turn's last setpoint steers straight ahead.  Each setpoint holds
every steered wheel's command, lag compensated and clipped to the largest
wheel angle, and the bicycle angle at the front axle the same way.
"""

from dataclasses import dataclass, field
import math

import numpy as np

from headland_turns.core.frames import LEVEL_TOLERANCE, Pose2D, wrap_angle, yaw_from_quaternion
from headland_turns.core.kinematic_model import arc
from headland_turns.core.steering import (
    max_rate_per_curvature_rate, steered_wheel_columns, steered_wheels_at, Vehicle)
from headland_turns.core.tracking import (
    clip, commanded_curvature, FeedbackGains, feedforward, GripEstimate, Identification,
    PathTable, predict_miss, PredictedMiss, predictive_curvature, project, Progress,
    rate_limited, rate_matched, update_grip, wheel_curvature_of_angles)
from headland_turns.core.turn import Turn
from headland_turns.core.validation import require_non_negative, require_positive

#: Progress may advance at most this far between two setpoints, m: far more
#: than a tractor drives in one control period, far less than the distance
#: along the path between the two halves of a tight Omega loop.
SEARCH_WINDOW = 2.0
#: Progress this close to the end completes an odometry-indexed turn, m.
END_TOLERANCE = 1e-3
#: Below this measured speed, m/s, yaw rate / speed says nothing about the grip.
MIN_GRIP_SPEED = 0.1
#: The heading of a fix is smoothed over this fraction of follow.fix_smoothing:
#: the model's heading drifts with any error in the identified grip, so the
#: fix's own (RTK: 0.2 deg) is trusted sooner.  Measured over the bench's
#: noisy cases: 0.5 lowers the worst closing heading from 0.320 to 0.267 deg
#: (rtk s2, 8 m, II), 1 (as the position) and 3 do worse.
HEADING_SMOOTHING = 0.5
#: The fix track's curvature needs fixes at least this far apart, m.
MIN_TRACK_DISTANCE = 0.02
#: How far ahead the rate limit looks at the commands the plan will want, s.
ANTICIPATION = 1.0

#: The identifying follower slows the machine where the plan ahead, at the
#: speed it measures, would ask the lag-inverted commands for more than this
#: share of follow.max_rate (the rest is the feedback's).  A machine faster
#: than commanded, slipping or lagging asks more rate than the plan leaves
#: (x1.3, 10 % slip and a 0.3 s lag: 2.9 times the limit on a 2 m turn's
#: transitions); no command can make its wheels follow, a slower machine can.
GOVERNED_RATE = 0.9
#: The commanded speed stays within this share of the plan's, and changes by
#: at most SPEED_FACTOR_RATE of it a second: a 0.5 cut takes 1 s.
MIN_SPEED_FACTOR, SPEED_FACTOR_RATE = 0.5, 0.5
#: How far ahead the governor looks at the commands the plan will want, s.
#: Long enough that a cut is over before the transition that needs it, and
#: monotone (a speed once cut is held to the end of the turn): measured
#: over the bench, a governor that looked 1 s ahead and sped up again after
#: each transition changed the speed during the feedback's recovery from
#: the first transition (the lag not yet identified) and during the exit
#: transition, and with RTK fixes it did worse than none (lag 0.2 s, 8 m,
#: seed 1, II: 0.35 deg against 0.14; every disturbance: 0.96 against 0.10,
#: as recorded before).
#: The noise the old governor amplified was the fixes' speed noise (alone:
#: 0.41 against 0.13 deg); its demand made noise-free did not help (0.24 to
#: 0.35 deg), a speed held low from the start did (0.17 deg; 0.09 with every
#: disturbance at 16 m).  Monotone and 1 s ahead, every disturbance at 8 m
#: still missed (0.54 deg, 0.31 with ideal fixes); 3 s ahead, none.
GOVERNOR_HORIZON = 3.0

#: What a setpoint says of its turn.
STREAMING, COMPLETED, ABORTED = 'streaming', 'completed', 'aborted'


@dataclass(frozen=True)
class OdometrySample:
    """
    One odometry reading of the reference point, as the machine reports it.

    ``x``, ``y`` (m) and ``orientation`` (quaternion x, y, z, w) are the pose
    in the fixed frame ``frame_id``; ``speed`` (m/s) and ``yaw_rate`` (rad/s)
    the body's.  ``stamp_ns`` is when it was measured (0: unknown, then
    ``received_ns``, when it arrived, stands in), both on the follower's clock.
    Nothing is checked here: the follower turns every fault into a reason.
    """

    x: float
    y: float
    orientation: tuple[float, float, float, float]
    speed: float
    yaw_rate: float
    frame_id: str
    stamp_ns: int = 0
    received_ns: int = 0

    @classmethod
    def level(cls, x, y, yaw, speed, yaw_rate, frame_id, stamp_ns=0, received_ns=0):
        """Return the sample of a level machine at heading ``yaw`` (rad)."""
        orientation = (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))
        return cls(x, y, orientation, speed, yaw_rate, frame_id, stamp_ns, received_ns)

    def age(self, now_ns: int) -> float:
        """Return how long ago it was measured, s (negative: stamped in the future)."""
        return (now_ns - (self.stamp_ns or self.received_ns)) * 1e-9


@dataclass(frozen=True)
class FollowOptions:
    """
    What the follower needs to know of the machine and of how to follow.

    ``speed`` (m/s) is the turn's commanded speed, ``control_rate`` (Hz) how
    often a setpoint comes, ``steering_lag`` (s) the steering actuator's time
    constant the commands invert, ``max_angle`` (rad) the largest wheel angle
    they are clipped to (None: not clipped) and ``kappa_max`` (1/m) the
    machine's largest curvature.  With
    ``odometry`` the setpoints follow odometry: it must be younger than
    ``odom_timeout`` (s), level within ``level_tolerance`` (rad) and within
    ``max_offset`` (m) of the path; ``gains`` shape the feedback, and
    ``estimate_grip`` steers by a grip estimate forgetting over
    ``grip_distance`` (m).  ``identify`` (odometry only) is the follower for a
    machine it is not told about: it identifies the steering lag (prior:
    ``steering_lag``) and the grip online (``tracking.Identification``),
    predicts the pose from a fix's instant to now through them (a GNSS fix is
    old when it arrives), and inverts the identified lag.  ``max_rate``
    (rad/s, None: none) limits the rate of the streamed wheel commands, with
    anticipation over the plan ahead when identifying.  ``miss_lateral`` (m)
    and ``miss_heading`` (rad) are the tolerance the predicted closing error
    is judged against.  ``fix_smoothing`` (s, 0: none) smooths noisy fixes
    against the identified model's prediction, with that time constant.
    ``govern_speed`` (identifying only; on by default) slows the machine where
    the commands ahead would ask more than GOVERNED_RATE of ``max_rate``; the
    setpoints' speed is then the one it drives at.  With it and a rate limit
    an identified turn may take up to 1 / MIN_SPEED_FACTOR times the plan's
    duration.
    """

    vehicle: Vehicle
    speed: float
    control_rate: float
    kappa_max: float
    max_angle: float | None = None
    steering_lag: float = 0.0
    odometry: bool = False
    odom_timeout: float = 0.5
    max_offset: float = 1.0
    level_tolerance: float = LEVEL_TOLERANCE
    gains: FeedbackGains = field(default_factory=FeedbackGains)
    estimate_grip: bool = False
    grip_distance: float = 5.0
    identify: bool = False
    max_rate: float | None = None
    miss_lateral: float = 0.025
    miss_heading: float = math.radians(0.3)
    fix_smoothing: float = 0.0
    govern_speed: bool = True

    def __post_init__(self):
        if not isinstance(self.vehicle, Vehicle):
            raise ValueError(f'follow vehicle must be a Vehicle, got {self.vehicle!r}')
        if not isinstance(self.gains, FeedbackGains):
            raise ValueError(f'follow gains must be FeedbackGains, got {self.gains!r}')
        for name in ('speed', 'control_rate', 'kappa_max', 'odom_timeout', 'max_offset',
                     'grip_distance', 'miss_lateral', 'miss_heading'):
            object.__setattr__(self, name, require_positive(f'follow {name}',
                                                            getattr(self, name)))
        for name in ('max_angle', 'max_rate'):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, require_positive(f'follow {name}',
                                                                getattr(self, name)))
        for name in ('steering_lag', 'level_tolerance', 'fix_smoothing'):
            object.__setattr__(self, name, require_non_negative(f'follow {name}',
                                                                getattr(self, name)))


@dataclass(frozen=True)
class Setpoint:
    """
    What to stream at one control tick.

    ``kappa`` (1/m) and ``dkappa_dt`` (1/(m s)) are the path curvature wanted
    of the body and its rate, ``speed`` (m/s) the speed (0 once aborted) and
    ``grip`` the grip the wheels are steered by (they steer to kappa / grip).
    ``commands`` (rad) are the steered ``wheels``' angle commands and
    ``steer`` (rad) the bicycle angle at the front axle, both lag compensated
    and clipped to the largest wheel angle; ``steer_rate`` (rad/s) is the
    bicycle angle's own rate.  ``status`` is STREAMING, COMPLETED (this is the
    straight-ahead setpoint after the turn) or ABORTED, with its ``reason``.
    ``predicted_miss`` is the closing error the follower expects at the next
    pass and whether it is within tolerance (identifying followers only).
    """

    kappa: float
    dkappa_dt: float
    speed: float
    grip: float
    wheels: tuple
    commands: tuple
    steer: float
    steer_rate: float
    status: str = STREAMING
    reason: str = ''
    predicted_miss: PredictedMiss | None = None


def _evolve(record, **changes):
    """
    Return ``record`` (a Follower or a Setpoint) with ``changes``: dataclasses.replace, cheaper.

    These records have no __post_init__, so a copy of their fields is all
    replace does; its generic path (every field through __init__ and a
    frozen __setattr__) was a third of a time-indexed tick.
    """
    unknown = changes.keys() - record.__dataclass_fields__.keys()
    if unknown:
        raise TypeError(f'{type(record).__name__} has no field {sorted(unknown)}')
    new = object.__new__(type(record))
    new.__dict__.update(record.__dict__)
    new.__dict__.update(changes)
    return new


def setpoint(options: FollowOptions, kappa: float, dkappa_dt: float, speed: float,
             grip: float = 1.0, status: str = STREAMING, reason: str = '',
             lag: float | None = None) -> Setpoint:
    """
    Return the setpoint for path curvature ``kappa``; the wheels steer to kappa / grip.

    ``lag`` (s) is the actuator lag to invert (None: ``options.steering_lag``).
    """
    vehicle = options.vehicle
    kappa_wheels, dkappa_wheels = kappa / grip, dkappa_dt / grip
    # Plain floats: this runs at every control tick, for one curvature.
    angles, rates = steered_wheels_at(vehicle, kappa_wheels, dkappa_wheels)
    # The wheels get what their lagging actuators need to be at the plan
    # (tracking.lag_compensated); the path curvature stays the motion wanted
    # of the body.
    lag = require_non_negative('steering time constant',
                               options.steering_lag if lag is None else lag)
    limit = math.inf if options.max_angle is None else options.max_angle
    commands = tuple(min(limit, max(-limit, d + lag * r)) for d, r in zip(angles, rates))
    # The bicycle-model angle at the front axle's centre.
    a = vehicle.ltf
    steer_rate = a * dkappa_wheels / (1.0 + (a * kappa_wheels) ** 2)
    steer = min(limit, max(-limit, math.atan(a * kappa_wheels) + lag * steer_rate))
    return Setpoint(kappa, dkappa_dt, speed, grip, vehicle.steered_wheels, commands, steer,
                    steer_rate, status, reason)


@dataclass(frozen=True)
class Follower:
    """
    One turn being followed from its pass end, and where the machine is on it.

    ``turn`` is planned in the frame of ``pass_end``, a pose in the fixed frame
    ``frame_id``; it started at ``start_ns`` (the follower's clock).  ``s``
    (m) is the progress odometry measured, ``kappa`` (1/m) the path curvature
    odometry last commanded (an abort holds it), ``kappa_wheels`` (1/m) the
    wheels' curvature then, ``grip`` the estimate.  ``status`` is STREAMING
    until the turn completes or aborts (``reason``); then it takes no sample.
    ``identified`` is what an identifying follower has learnt of the machine,
    ``commands`` the wheel commands and bicycle angle last streamed (rad) at
    ``tick_ns``, ``predicted_miss`` the closing error it last expected and
    ``ended_ns`` when its progress reached the end (it streams on until the
    wheels are straight within the rate limit, for at most ANTICIPATION s);
    ``estimate`` is its smoothed pose (turn frame) at the last fix's instant.
    ``table`` is the turn's ``PathTable`` (odometry-indexed), ``faces`` the
    predictive step's last moves at the rate limit (its next warm start),
    ``fix`` the last fix (turn frame, its stamp last), ``speeds`` the last
    ticks' (t_ns, commanded speed over the plan's) of the speed governor.
    """

    turn: Turn
    pass_end: Pose2D
    frame_id: str
    start_ns: int
    options: FollowOptions
    s: float = 0.0
    kappa: float = 0.0
    kappa_wheels: float = 0.0
    grip: GripEstimate = field(default_factory=GripEstimate)
    status: str = STREAMING
    reason: str = ''
    identified: Identification | None = None
    commands: tuple = ()
    tick_ns: int | None = None
    predicted_miss: PredictedMiss | None = None
    ended_ns: int | None = None
    estimate: tuple | None = None
    table: PathTable | None = field(default=None, repr=False, compare=False)
    faces: tuple | None = None
    fix: tuple | None = None
    speeds: tuple = ()

    @property
    def path(self) -> PathTable:
        """Return the turn's ``PathTable`` (built by ``start``; here if it was not)."""
        return self.table if self.table is not None else PathTable.of(self.turn)

    def at_time(self, now_ns: int) -> tuple:
        """Return (the next follower, the setpoint) at clock time ``now_ns``, ns."""
        self._require(odometry=False)
        if now_ns < self.start_ns:
            return self.abort('the clock jumped back before the turn\'s start')
        t = (now_ns - self.start_ns) * 1e-9
        if t >= self.turn.duration:
            return self._complete()
        kappa, dkappa_ds = self.turn.curvature_at(t * self.turn.speed)
        sp = setpoint(self.options, kappa, dkappa_ds * self.turn.speed, self.options.speed)
        return self._rate_limited(now_ns, sp)

    def at_odometry(self, now_ns: int, sample: OdometrySample | None) -> tuple:
        """
        Return (the next follower, the setpoint) for the machine where ``sample`` puts it.

        ``sample`` is the latest odometry (None: none has come).  A fault in
        it aborts the turn with the reason.
        """
        self._require(odometry=True)
        try:
            return self._follow(now_ns, sample)
        except ValueError as exc:
            return self.abort(str(exc))

    def step(self, now_ns: int, sample: OdometrySample | None = None) -> tuple:
        """
        Return (the next follower, the setpoint) of one control tick, whatever has happened.

        A streaming turn steps by its indexing (``at_time``, or ``at_odometry``
        with ``sample``); an aborted one returns itself and the stop it holds,
        at every tick, until the node drops it (a new pass end, a reset).  A
        completed turn streams no more (ValueError).
        """
        if self.status == ABORTED:
            return self, self.held()
        if self.options.odometry:
            return self.at_odometry(now_ns, sample)
        return self.at_time(now_ns)

    def abort(self, reason: str) -> tuple:
        """Return (the aborted follower, its setpoint): a stop, the last steering held."""
        self._require()
        aborted = _evolve(self, status=ABORTED, reason=reason)
        return aborted, aborted.held()

    def held(self) -> Setpoint:
        """
        Return the stop an aborted turn holds: zero speed, the steering where it was.

        The wheels keep the angles of the path curvature last commanded (at
        the grip then), clipped to the largest wheel angle: where lagging
        wheels had got to, so the held command does not move them (a held
        angle has no rate, so no lag lead).  Always the same setpoint, so a
        controller that missed some of them still gets it at the next tick.
        """
        if self.status != ABORTED:
            raise ValueError(f'only an aborted turn holds a stop; this one is {self.status}')
        sp = setpoint(self.options, self.kappa, 0.0, 0.0, self.grip.value, ABORTED,
                      self.reason)
        if self.identified is not None and self.commands:
            # The identifying follower's commands lead its identified lag and
            # are rate limited: its wheels are heading for the last ones
            # streamed, so those are held (no step the rate limit forbids).
            sp = _evolve(sp, commands=self.commands[:-1], steer=self.commands[-1])
        return sp

    def _complete(self):
        return (_evolve(self, status=COMPLETED),
                setpoint(self.options, 0.0, 0.0, self.options.speed, status=COMPLETED))

    def _require(self, odometry: bool | None = None):
        """Refuse a step after the turn has ended, or one of the other indexing."""
        if self.status != STREAMING:
            raise ValueError(f'the turn has {self.status}; start a new turn to stream again')
        if odometry is not None and odometry != self.options.odometry:
            index, step = ('odometry', 'at_odometry') if self.options.odometry else (
                'time', 'at_time')
            raise ValueError(f'this turn is indexed by {index} (follow.odometry is '
                             f'{str(self.options.odometry).lower()}): call {step}')

    def _rate_limited(self, now_ns: int, sp: Setpoint) -> tuple:
        """Return (the follower, ``sp``) with its commands within follow.max_rate."""
        wanted = sp.commands + (sp.steer,)
        if self.options.max_rate is None:
            return _evolve(self, commands=wanted, tick_ns=now_ns), sp
        limited = self._limited(now_ns, wanted)
        return (_evolve(self, commands=limited, tick_ns=now_ns),
                _evolve(sp, commands=limited[:-1], steer=limited[-1]))

    def _limited(self, now_ns: int, wanted: tuple, future=None) -> tuple:
        """
        Return the commands and bicycle angle ``wanted``, within follow.max_rate of the last.

        ``future`` (the ones wanted the next periods) anticipates the limit
        (``tracking.rate_limited``).
        """
        o = self.options
        if o.max_rate is None:
            return wanted
        previous = self.commands or (0.0,) * len(wanted)
        period = 1.0 / o.control_rate if self.tick_ns is None else max(
            (now_ns - self.tick_ns) * 1e-9, 0.0)
        if future is None:
            # tracking.rate_limited without anticipation, in plain floats (every tick).
            step = o.max_rate * period
            limited = tuple(min(p + step, max(p - step, float(u)))
                            for u, p in zip(wanted, previous))
        else:
            limited = tuple(float(c) for c in rate_limited(wanted, previous, period,
                                                           o.max_rate, future))
        return limited

    def _follow(self, now_ns, sample):
        o = self.options
        if o.identify:
            return self._follow_identifying(now_ns, sample)
        x, y, yaw, v, yaw_rate = read_odometry(sample, now_ns, self.frame_id, o)
        prog = self.progress(x, y, yaw)
        if prog.distance > o.max_offset:
            return self.abort(f'the machine is {prog.distance:.3f} m from the path, '
                              f'over follow.max_offset {o.max_offset:g} m')
        grip = self.grip
        if o.estimate_grip and v > MIN_GRIP_SPEED:
            # What the machine drove since the last tick, against the wheels'
            # curvature then (the lag inverted, the wheels are where commanded).
            grip = update_grip(grip, yaw_rate / v, self.kappa_wheels, prog.s - self.s)
        moved = _evolve(self, s=prog.s, grip=grip)
        if prog.s >= self.turn.length - END_TOLERANCE:
            return moved._complete()
        return moved._steer(prog, max(v, 0.0), max(0.0, sample.age(now_ns)))

    def _steer(self, prog: Progress, v: float, age: float):
        o = self.options
        # Preview the plan by where the machine will be while this setpoint
        # acts: the odometry's age and half a control period (the setpoint is
        # held until the next one).  The actuator's lag is inverted at the wheels.
        lead = age + 0.5 / o.control_rate
        kappa_ff, dkappa_ff = feedforward(self.path, prog.s, v * lead)
        # A machine with grip g drives g times the wheels' curvature: steer
        # the wheels to kappa / g, which their own limit caps at g * kappa_max.
        grip = self.grip.value
        kappa = commanded_curvature(prog, o.gains, o.kappa_max * grip, kappa_ff)
        return (_evolve(self, kappa=kappa, kappa_wheels=kappa / grip),
                setpoint(o, kappa, dkappa_ff * v, o.speed, grip))

    def _follow_identifying(self, now_ns, sample):
        o = self.options
        x, y, yaw, v, yaw_rate = read_odometry(sample, now_ns, self.frame_id, o)
        stamp = sample.stamp_ns or sample.received_ns
        ident = self.identified or Identification(o.steering_lag, max_rate=o.max_rate)
        fix = tuple(float(c) for c in self.pass_end.to_local(x, y, yaw)) + (stamp,)
        if v > MIN_GRIP_SPEED:
            ident = self._observed(ident, fix, v, yaw_rate)
        v = max(v, 0.0)
        # The speed governor changes the commanded speed: the machine's speed
        # is its measured share of the command (at the fix's instant) times
        # the command held at each instant since, not the fix's speed (as old
        # as the fix: a GNSS latency of changing speed).
        factor = self._speed_factor_at(stamp, strict=True)
        scale = v / (o.speed * factor) if v > MIN_GRIP_SPEED else None

        def speed_of(t_ns):
            return v if scale is None else scale * o.speed * self._speed_factor_at(t_ns)
        estimate = self._estimate(ident, fix, v, speed_of)
        # The fix is as old as its latency: drive it on to now through the
        # wheels the identified lag says the machine has had since.
        lx, ly, lh = predicted_pose(ident, o.vehicle, estimate[0], estimate[1], estimate[2], v,
                                    stamp, now_ns, speed_of)
        prog = project(self.path, lx, ly, lh, self.s, SEARCH_WINDOW)
        # Off the path is judged by the fix itself where it was measured:
        # neither by the smoothed estimate, which would take
        # follow.fix_smoothing to believe it, nor by either driven on to now
        # through the identified model, whose error grows with the fix's age
        # (a fix up to follow.odom_timeout old, driven 2 s on through a lag
        # and grip mis-identified from late, restamped fixes, was put 0.6 to
        # 0.9 m off a path the machine was on: the flaky node test's abort).
        # The fix is behind the progress by about what was driven since.
        back = v * max(0.0, (now_ns - stamp) * 1e-9) + 0.5 * SEARCH_WINDOW
        off = project(self.path, fix[0], fix[1], fix[2], max(0.0, self.s - back),
                      back + SEARCH_WINDOW)
        if off.distance > o.max_offset:
            return self.abort(f'the machine is {off.distance:.3f} m from the path, '
                              f'over follow.max_offset {o.max_offset:g} m')
        moved = _evolve(self, s=prog.s, identified=ident, estimate=estimate, fix=fix)
        if prog.s >= self.turn.length - END_TOLERANCE:
            # The straight-ahead setpoint must be within the rate limit of the
            # last: on along the next pass until the wheels are straight.
            ended = now_ns if self.ended_ns is None else self.ended_ns
            step = math.inf if o.max_rate is None else o.max_rate / o.control_rate
            if (max(map(abs, self.commands), default=0.0) <= step
                    or (now_ns - ended) * 1e-9 >= ANTICIPATION):
                return moved._complete()
            moved = _evolve(moved, ended_ns=ended)
        return moved._steer_identified(prog, speed_of(now_ns), now_ns)

    def _observed(self, ident, fix, v, yaw_rate):
        """
        Return ``ident`` after the fix ``fix`` (turn frame, its stamp last) at speed ``v``.

        The measured curvature is the yaw rate over the speed; odometry that
        fills no yaw rate (exactly 0, as an unset twist) gives the fix
        track's instead: the heading change since the last fix over the
        distance between them, at the instant midway.
        """
        if yaw_rate != 0.0:
            return ident.observed(self.options.vehicle, fix[3], yaw_rate / v, self.s)
        last = self.fix
        if last is None or fix[3] <= last[3]:
            return ident
        ds = math.hypot(fix[0] - last[0], fix[1] - last[1])
        if ds < MIN_TRACK_DISTANCE:
            return ident
        kappa = wrap_angle(fix[2] - last[2]) / ds
        return ident.observed(self.options.vehicle, (fix[3] + last[3]) // 2, kappa, self.s)

    def _estimate(self, ident, fix, v, speed_of=None) -> tuple:
        """
        Return the pose (turn frame) at the fix's instant: the fix, smoothed.

        A new fix moves the last estimate, driven on to its instant by the
        identified model, by 1 - exp(-dt / follow.fix_smoothing) of the way
        towards it (its heading over HEADING_SMOOTHING of that time): a noisy
        fix weighs little, and a fix repeated (none new has come) changes
        nothing.
        """
        lx, ly, lh, stamp = fix
        last = self.estimate
        T = self.options.fix_smoothing
        if last is None or T == 0.0:
            return lx, ly, lh, stamp
        if stamp <= last[3]:
            return last
        px, py, ph = predicted_pose(ident, self.options.vehicle, last[0], last[1], last[2], v,
                                    last[3], stamp, speed_of)
        dt = (stamp - last[3]) * 1e-9
        k = 1.0 - math.exp(-dt / T)
        kh = 1.0 - math.exp(-dt / (HEADING_SMOOTHING * T))
        return (px + k * (lx - px), py + k * (ly - py), ph + kh * wrap_angle(lh - ph), stamp)

    def _steer_identified(self, prog: Progress, v: float, now_ns: int):
        o = self.options
        ident = self.identified
        assert ident is not None, 'an identifying follower has its identification'
        grip, lag = ident.grip, ident.lag
        # Preview by the hold; invert the identified lag at the wheels
        # (u = delta + tau d delta/dt).  Previewing by the lag instead asks no
        # extra rate but, on transitions as short as the lag, missed by up to
        # 5 deg where this misses by 2.4 (measured over the bench's matrix).
        lead = 0.5 / o.control_rate
        kappa_ff, dkappa_ff = feedforward(self.path, prog.s, v * lead)
        kappa = commanded_curvature(prog, o.gains, o.kappa_max * grip, kappa_ff)
        sp = setpoint(o, kappa, dkappa_ff * v, o.speed, grip, lag=lag)
        wanted = sp.commands + (sp.steer,)
        angles = ident.wheel_angles_now(now_ns)
        if o.max_rate is not None and angles is not None and self.commands:
            # A rate-limited actuator ramps to each command: its wheels'
            # mean over the period falls short of an unlimited one's, a lag
            # the identification would see as a few ms and the feedback as a
            # heading error (0.03 deg at nominal).  Make the shortfall up.
            matched = rate_matched(angles, wanted, self.commands, 1.0 / o.control_rate, lag,
                                   o.max_rate)
            wanted = tuple(float(c) for c in matched)
        faces, steepest = self.faces, None
        ahead = (prog.s + v * lead, v, kappa - kappa_ff, grip, lag)
        if o.max_rate is None:
            commands = self._limited(now_ns, wanted)
        else:
            # The commands the plan will want, and the governor's look ahead
            # at the speed held: one pass over both horizons.
            inverted, steepest = self._ahead(ahead[0], v, self._held_speed(now_ns, v),
                                             *ahead[2:])
            commands, faces = self._within_rate(now_ns, wanted, inverted, *ahead)
        miss = predict_miss(self.path, prog, o.gains, o.kappa_max * grip,
                            (o.miss_lateral, o.miss_heading))
        factor = self._governed(now_ns, steepest, *ahead)
        # One new follower and one setpoint a tick: each copy of these
        # records costs as much as a numpy call.
        follower = _evolve(self, kappa=kappa, kappa_wheels=kappa / grip, commands=commands,
                           tick_ns=now_ns, faces=faces,
                           identified=ident.commanded(now_ns, commands), predicted_miss=miss,
                           speeds=(self.speeds + ((now_ns, factor),))[-ident.HISTORY:])
        return follower, _evolve(sp, commands=commands[:-1], steer=commands[-1],
                                 predicted_miss=miss, speed=o.speed * factor)

    def _speed_factor_at(self, t_ns: int, strict: bool = False) -> float:
        """
        Return the share of the plan's speed commanded at ``t_ns`` (1: none yet).

        ``strict``: the one held until ``t_ns`` (a fix measured then drove
        at it), not the one commanded at that very tick.
        """
        for t, factor in reversed(self.speeds):
            if t < t_ns or (t == t_ns and not strict):
                return factor
        return 1.0

    def _held_speed(self, now_ns: int, v: float) -> float | None:
        """
        Return the speed the share commanded now drives at, m/s (None: no governor looks).

        ``v`` is the measured speed: the governor looks ahead at it scaled
        from the share commanded when it was measured to the share held.
        """
        o = self.options
        if not o.govern_speed or o.max_rate is None or v <= MIN_GRIP_SPEED or self.fix is None:
            return None
        return self._speed_scale(now_ns, v) * self._held_share * o.speed

    def _speed_scale(self, now_ns: int, v: float) -> float:
        """Return the measured speed ``v`` over the speed commanded when it was measured."""
        return v / (self.options.speed * self._speed_factor_at(now_ns))

    @property
    def _held_share(self) -> float:
        """Return the share of the plan's speed last commanded (1: none yet)."""
        return self.speeds[-1][1] if self.speeds else 1.0

    def _governed(self, now_ns, steepest, s, v, correction, grip, lag) -> float:
        """
        Return the share of the plan's speed to command: GOVERNED_RATE's governor.

        The machine's speed over its command is measured at the last fix
        (against the command then); the share is the largest (at most 1,
        at least MIN_SPEED_FACTOR) at which the lag-inverted commands over
        the next GOVERNOR_HORIZON s ask no more than GOVERNED_RATE of
        follow.max_rate, reached at SPEED_FACTOR_RATE a second, and never
        raised again within the turn (see GOVERNOR_HORIZON).  ``steepest``
        is the largest step of those commands at the speed held
        (``_held_speed``; None: the governor does not look).
        """
        o = self.options
        last = self._held_share
        if steepest is None or o.max_rate is None:
            return last
        period = 1.0 / o.control_rate
        scale = self._speed_scale(now_ns, v)
        allowed = GOVERNED_RATE * o.max_rate * period
        # Monotone: the speed held now asks no more than allowed, so it stays
        # (one speed looked at, not the grid's nine: most ticks).
        if steepest <= allowed:
            return last
        # One vectorised look ahead at every share on a grid, the crossing
        # of the limit interpolated between the two about it.
        factors = np.linspace(MIN_SPEED_FACTOR, 1.0, 9)
        excess = self._steepest_steps(s, scale * factors * o.speed, correction, grip, lag) \
            - allowed
        if excess[-1] <= 0.0:
            wanted = 1.0
        elif excess[0] > 0.0:
            wanted = MIN_SPEED_FACTOR
        else:
            i = int(np.argmax(excess > 0.0))
            wanted = float(factors[i - 1] + (factors[i] - factors[i - 1])
                           * excess[i - 1] / (excess[i - 1] - excess[i]))
        # Monotone: the speed once cut is held to the end of the turn.
        return min(last, max(last - SPEED_FACTOR_RATE * period, wanted))

    def _within_rate(self, now_ns, wanted, inverted, s, v, correction, grip, lag):
        """
        Return (the commands ``wanted`` as the rate limit lets the wheels follow, the faces).

        Where the lag inversion over the next ANTICIPATION seconds asks no
        more than follow.max_rate, it is streamed as it is; otherwise a small
        model-predictive step (``tracking.predictive_commands``) steers the
        lagging wheels as close to the plan as the rate limit lets them; its
        moves at the rate limit (``faces``) are the next tick's warm start.
        ``inverted`` is ``_ahead``'s commands wanted from ``s`` at ``v``.
        """
        o = self.options
        period = 1.0 / o.control_rate
        previous = np.asarray(self.commands or (0.0,) * len(wanted))
        steps = np.abs(np.diff(np.vstack([previous, inverted]), axis=0))
        if np.all(steps <= o.max_rate * period * (1.0 + 1e-9)) or self.identified is None:
            return self._limited(now_ns, wanted, inverted[1:]), self.faces
        # In curvature, the one input both models share: the wheels' now and
        # last commanded, and the rate limit through the steepest wheel.
        plain = self._wanted_curvature(s, v, correction, grip)
        vehicle = o.vehicle
        angles = self.identified.wheel_angles_now(now_ns)
        angles = previous if angles is None else angles
        k_now = float(wheel_curvature_of_angles(vehicle, angles[:-1]))
        k_last = float(wheel_curvature_of_angles(vehicle, previous[:-1]))
        reach = max(np.max(np.abs(plain)), abs(k_now), abs(k_last))
        slope = max_rate_per_curvature_rate(vehicle, min(reach, 0.99 * vehicle.max_curvature()))
        k, faces = predictive_curvature(k_now, k_last, plain, lag, period,
                                        o.max_rate * period / slope, self.faces)
        commands, _ = steered_wheel_columns(vehicle, [k], [0.0])
        wanted = np.append(commands[0], math.atan(vehicle.ltf * k))
        if o.max_angle is not None:
            wanted = clip(wanted, -o.max_angle, o.max_angle)
        limited = tuple(float(c) for c in rate_limited(wanted, previous, period, o.max_rate))
        return limited, faces

    def _steepest_steps(self, s: float, speeds, correction: float, grip: float,
                        lag: float) -> np.ndarray:
        """
        Return, at each of ``speeds`` (m/s), the largest step a period of the commands ahead.

        The commands of ``_inverted_rows`` (the lag inverted) over
        GOVERNOR_HORIZON s from ``s`` on, every speed in one vectorised pass, rad.
        """
        n = self._governor_rows
        speeds = np.asarray(speeds, dtype=float)
        at = s + np.outer(speeds, np.arange(n) / self.options.control_rate)       # (m, n)
        wanted = self._inverted_rows(at.ravel(), np.repeat(speeds, n), correction, grip, lag)
        return self._steepest(wanted.reshape(len(speeds), n, -1))

    @staticmethod
    def _steepest(wanted) -> np.ndarray:
        """Return the largest step between two rows of each of ``wanted``'s (.., rows, wheels)."""
        return np.max(np.abs(np.diff(wanted, axis=-2)), axis=(-2, -1))

    @property
    def _anticipation_rows(self) -> int:
        return max(2, round(ANTICIPATION * self.options.control_rate))

    @property
    def _governor_rows(self) -> int:
        return max(2, round(GOVERNOR_HORIZON * self.options.control_rate))

    def _wanted_curvature(self, s: float, v: float, correction: float, grip: float):
        """Return the wheels' curvature wanted over ANTICIPATION s from ``s`` on, 1/m."""
        o = self.options
        at = s + v / o.control_rate * np.arange(self._anticipation_rows)
        kappa, _ = self.path.curvatures(at)
        return self._wheels_kappa(kappa, correction, grip)

    def _wheels_kappa(self, kappa, correction: float, grip: float) -> np.ndarray:
        """Return the wheels' curvature for the plan's ``kappa`` plus the feedback's, 1/m."""
        limit = self.options.kappa_max * grip
        return clip(kappa + correction, -limit, limit) / grip

    def _ahead(self, s: float, v: float, held: float | None, correction: float, grip: float,
               lag: float) -> tuple:
        """
        Return (the commands wanted ahead, the governor's steepest step at ``held`` m/s or None).

        The commands and bicycle angle wanted over ANTICIPATION s from ``s``
        on: one row a control period, the first at ``s`` itself, ``lag`` (s)
        inverted in them (0: the angles the wheels should have).  Both
        horizons in one vectorised pass (they share every step from the
        plan's curvature to the clipped commands): the anticipation's rows
        first, then those of ``_steepest_steps`` at the one speed ``held``.
        """
        o = self.options
        n = self._anticipation_rows
        at = s + v * (1.0 / o.control_rate) * np.arange(n)
        if held is None:
            return self._inverted_rows(at, v, correction, grip, lag, n), None
        m = self._governor_rows
        at = np.concatenate([at, s + held * (np.arange(m) / o.control_rate)])
        speeds = np.concatenate([np.full(n, v), np.full(m, held)])
        wanted = self._inverted_rows(at, speeds, correction, grip, lag, n)
        return wanted[:n], float(self._steepest(wanted[n:]))

    def _inverted_rows(self, at, speed, correction: float, grip: float, lag: float,
                       anticipation: int = 0) -> np.ndarray:
        """
        Return the lag-inverted commands and bicycle angle at arc lengths ``at``, one row each.

        ``speed`` (m/s, one or one a row) turns the plan's dkappa/ds into a
        rate.  The first ``anticipation`` rows' bicycle angle leads by
        lag * (its rate), the others' by (lag a) dkappa / (1 + (a kappa)^2):
        the same lead, which the anticipation and the governor have always
        rounded each its own way (kept to the last bit).
        """
        o = self.options
        kappa, dkappa_ds = self.path.curvatures(at)
        kw, dkw = self._wheels_kappa(kappa, correction, grip), dkappa_ds * speed / grip
        angles, rates = steered_wheel_columns(o.vehicle, kw, dkw)
        a = o.vehicle.ltf
        ak = a * kw
        spread = 1.0 + ak ** 2
        steer = np.arctan(ak)
        k = anticipation
        steer[:k] += lag * (a * dkw[:k] / spread[:k])
        steer[k:] += lag * a * dkw[k:] / spread[k:]
        wanted = np.concatenate([angles + lag * rates, steer[:, None]], axis=1)
        return wanted if o.max_angle is None else clip(wanted, -o.max_angle, o.max_angle)

    def progress(self, x: float, y: float, yaw: float) -> Progress:
        """Return where a machine at (x, y, yaw) in the fixed frame is on the turn."""
        lx, ly, lh = self.pass_end.to_local(x, y, yaw)
        return project(self.path, float(lx), float(ly), float(lh), self.s, SEARCH_WINDOW)


def predicted_pose(ident: Identification, vehicle: Vehicle, x: float, y: float, yaw: float,
                   speed: float, from_ns: int, to_ns: int, speed_of=None) -> tuple:
    """
    Return the pose (x, y, yaw) driven on from ``from_ns`` to ``to_ns`` at ``speed``.

    The curvature over each control period in between is the one ``ident``
    expects of the wheels then (its lag and grip): exact arcs, one a period;
    ``speed_of`` (t_ns to m/s), if given, is the speed of the period from t_ns.
    """
    if to_ns <= from_ns:
        return x, y, yaw
    cuts = [from_ns] + [t for t, _, _ in ident.history if from_ns < t < to_ns] + [to_ns]
    kappas = ident.mean_curvatures(vehicle, cuts).tolist()
    for t0, t1, kappa in zip(cuts[:-1], cuts[1:], kappas):
        # The wheels' mean over the period (Identification.mean_curvatures).
        v = speed if speed_of is None else speed_of(t0)
        x, y, yaw = arc(x, y, yaw, kappa, v * (t1 - t0) * 1e-9)
    return x, y, yaw


def read_odometry(sample: OdometrySample | None, now_ns: int, frame_id: str,
                  options: FollowOptions) -> tuple:
    """
    Return (x, y, yaw, speed, yaw rate) of fresh odometry, or raise ValueError.

    Odometry must exist, be no older (nor younger) than follow.odom_timeout,
    be in the turn's fixed frame ``frame_id``, be level and be finite.
    """
    if sample is None:
        raise ValueError('no odometry received on odom (follow.odometry is on)')
    age = sample.age(now_ns)
    if abs(age) > options.odom_timeout:
        raise ValueError(f'odometry is {age:.3f} s old, over follow.odom_timeout '
                         f'{options.odom_timeout:g} s')
    if sample.frame_id != frame_id:
        raise ValueError(f'odometry is in frame {sample.frame_id!r}, the turn in '
                         f'{frame_id!r}; they must be the same fixed frame')
    yaw = yaw_from_quaternion(*sample.orientation, options.level_tolerance)
    values = (sample.x, sample.y, sample.speed, sample.yaw_rate)
    if not all(math.isfinite(c) for c in values):
        raise ValueError('odometry position, speed and yaw rate must be finite')
    return sample.x, sample.y, yaw, sample.speed, sample.yaw_rate


def start(turn: Turn, pass_end: Pose2D, frame_id: str, now_ns: int, options: FollowOptions,
          odometry: OdometrySample | None = None) -> Follower:
    """
    Begin following ``turn`` from ``pass_end`` (in ``frame_id``) at ``now_ns``.

    Indexed by odometry, refuse to start blind with ValueError: ``odometry``
    must be fresh, in ``frame_id`` and within follow.max_offset of the turn's
    start.  Indexed by time it is not looked at.
    """
    follower = Follower(turn, pass_end, frame_id, now_ns, options,
                        grip=GripEstimate(options.grip_distance),
                        table=PathTable.of(turn) if options.odometry else None)
    if options.odometry:
        x, y, yaw, _, _ = read_odometry(odometry, now_ns, frame_id, options)
        at = follower.progress(x, y, yaw)
        if at.distance > options.max_offset:
            raise ValueError(f'odometry puts the machine {at.distance:.3f} m from the '
                             f'turn\'s start, over follow.max_offset {options.max_offset:g} m')
    return follower
