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
The planner's and the field simulator's events: a typed record each, and its line of JSON.

The planner says what became of each pass end on ``turn_status`` (the ``Turn*``
records), the simulator what its tractor did on ``sim_status`` (the ``Sim*``
records).  On the wire an event is one JSON object with its kind under
``"event"`` and its keys sorted; every field of a record is a key of that
object, named alike.  ``encode`` writes a record as that line and ``decode``
reads a line back into its record, or raises ValueError saying what is wrong
with it.  Plain Python, so the nodes, the demo, the tests and the core share
one schema; the topics and QoS around it are ``headland_turns.ros.interface``.

Two keys are conditional on the wire, and explicit here: ``completed`` carries
``grip`` only when the planner estimates it (``TurnCompleted.grip`` is then
not None), and a ``failed`` field names the turn beside the reason only when
that turn never reached the next pass (``SimFailed.missed``).
"""

from dataclasses import dataclass, field, fields, is_dataclass
import json
import types
import typing
from typing import ClassVar

#: (x, y, heading): m, m, rad.
Pose = tuple[float, float, float]

# Field metadata: how a field of a record differs from a plain key on the wire.
_OMIT_NONE = 'omit_none'   # no key at all when the value is None
_FLATTEN = 'flatten'       # the nested record's keys sit beside the others


@dataclass(frozen=True)
class Stamp:
    """A ROS time as the planner writes it: whole seconds and nanoseconds."""

    sec: int
    nanosec: int


# -- turn_status: the planner ---------------------------------------------------

@dataclass(frozen=True)
class TurnPlanned:
    """A pass end was accepted and its turn planned; ``end_pose`` is in the pass end's frame."""

    EVENT: ClassVar[str] = 'planned'
    turn_number: int
    turn: str            # the turn's kind, e.g. 'u' or 'auto:u-arc'
    frame_id: str
    length: float
    duration: float
    side: str
    end_pose: Pose
    params: dict         # what was solved for the turn (TurnInfo.as_dict())


@dataclass(frozen=True)
class TurnReplaced:
    """A new pass end ended turn ``turn_number`` before it completed; turn ``by`` follows."""

    EVENT: ClassVar[str] = 'replaced'
    turn_number: int
    by: int


@dataclass(frozen=True)
class TurnRejected:
    """A pass end was refused; ``reason`` says why and how to fix it."""

    EVENT: ClassVar[str] = 'rejected'
    reason: str
    frame_id: str


@dataclass(frozen=True)
class TurnStarted:
    """The stream of a turn began at ``start_stamp`` (``start_time`` in s)."""

    EVENT: ClassVar[str] = 'started'
    turn_number: int
    start_time: float
    start_stamp: Stamp


@dataclass(frozen=True)
class TurnAborted:
    """The follower gave up on a turn after ``progress`` m of it, for ``reason``."""

    EVENT: ClassVar[str] = 'aborted'
    turn_number: int
    reason: str
    progress: float


@dataclass(frozen=True)
class TurnMissPredicted:
    """
    The follower expects to miss the next pass beyond its tolerance, ``progress`` m in.

    ``lateral`` (m, to the left of the next pass) and ``heading`` (rad) are the
    closing error it expects, said once a turn, before its end.
    """

    EVENT: ClassVar[str] = 'miss_predicted'
    turn_number: int
    lateral: float
    heading: float
    progress: float


@dataclass(frozen=True)
class TurnCompleted:
    """
    A turn's stream ended.

    ``duration`` is how long it streamed, s, from its start to the tick that
    completed it (``planned`` gives the plan's); ``grip`` is the final
    estimate when the planner estimates one.
    """

    EVENT: ClassVar[str] = 'completed'
    turn_number: int
    duration: float
    grip: float | None = field(default=None, metadata={_OMIT_NONE: True})


# -- sim_status: the field simulator --------------------------------------------

@dataclass(frozen=True)
class SimActuator:
    """The simulated steering actuator: lag, s, and rate limit, rad/s (None: none)."""

    time_constant: float
    max_rate: float | None


@dataclass(frozen=True)
class SimDisturbance:
    """How the simulated tractor disobeys the plan: speed factor, slip, start offset (m)."""

    speed_scale: float
    slip: float
    start_offset: float


@dataclass(frozen=True)
class SimReady:
    """The simulator found the planner and drives the first pass."""

    EVENT: ClassVar[str] = 'ready'
    model: str
    passes: int
    pass_length: float
    speed: float
    clock: str           # 'sim' (it publishes /clock) or 'wall'
    actuator: SimActuator
    disturbance: SimDisturbance
    control_rate: float
    rate: float


@dataclass(frozen=True)
class SimPassEnd:
    """The tractor reached the end of pass ``pass_number`` at ``time`` s."""

    EVENT: ClassVar[str] = 'pass_end'
    pass_number: int
    pose: Pose
    time: float


@dataclass(frozen=True)
class SimTurn:
    """A turn met the next pass's start line: its closing error there."""

    EVENT: ClassVar[str] = 'turn'
    turn_number: int
    turn: str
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
    pass_end: Pose
    next_pass_start: Pose


@dataclass(frozen=True)
class SimFieldDone:
    """Every pass was driven: the worst closing errors and the times taken, s."""

    EVENT: ClassVar[str] = 'field_done'
    passes: int
    turns: int
    worst_lateral_error: float
    worst_heading_error: float
    sim_time: float
    wall_time: float


@dataclass(frozen=True)
class Miss:
    """Where a turn's stream ended, relative to the next pass's start: m, m, rad."""

    along: float
    lateral: float
    heading: float


@dataclass(frozen=True)
class MissedPass:
    """A turn that never reached the next pass's start line; ``miss`` None if unmeasured."""

    turn_number: int
    turn: str
    side: str
    width: float
    duration: float
    miss: Miss | None
    pass_end: Pose
    next_pass_start: Pose


@dataclass(frozen=True)
class SimFailed:
    """The field stopped for ``reason``; ``missed`` is the turn that missed the next pass."""

    EVENT: ClassVar[str] = 'failed'
    reason: str
    missed: MissedPass | None = field(default=None, metadata={_FLATTEN: True})


#: The planner's events, on turn_status.
TURN_STATUS = (TurnPlanned, TurnReplaced, TurnRejected, TurnStarted, TurnAborted,
               TurnMissPredicted, TurnCompleted)
#: The simulator's events, on sim_status.
SIM_STATUS = (SimReady, SimPassEnd, SimTurn, SimFieldDone, SimFailed)
#: Every event record by its kind (the kinds of the two topics are distinct).
KINDS = {cls.EVENT: cls for cls in TURN_STATUS + SIM_STATUS}

Event = (TurnPlanned | TurnReplaced | TurnRejected | TurnStarted | TurnAborted | TurnCompleted
         | SimReady | SimPassEnd | SimTurn | SimFieldDone | SimFailed)


# -- writing ------------------------------------------------------------------------

def as_dict(event: Event) -> dict:
    """Return an event as the JSON object it is on the wire, its kind under 'event'."""
    if type(event) not in KINDS.values():
        raise TypeError(f'not an event record: {event!r}')
    return {'event': event.EVENT, **_object(event)}


def encode(event: Event) -> str:
    """Write an event as its line of JSON (sorted keys, as every reader expects)."""
    return json.dumps(as_dict(event), sort_keys=True)


def _object(record) -> dict:
    out = {}
    for f in fields(record):
        value = getattr(record, f.name)
        if value is None and f.metadata.get(_OMIT_NONE):
            continue
        if f.metadata.get(_FLATTEN):
            out.update(_object(value) if value is not None else {})
            continue
        out[f.name] = _json_value(value)
    return out


def _json_value(value):
    if is_dataclass(value):
        return _object(value)
    if isinstance(value, tuple):
        return list(value)
    return value


# -- reading ------------------------------------------------------------------------

def decode(line: str) -> Event:
    """Read a line of JSON into its event record; ValueError says why it is not one."""
    try:
        obj = json.loads(line)
    except (TypeError, ValueError) as exc:
        raise ValueError(f'an event is a line of JSON; this is not ({exc}): {line!r:.200}') \
            from None
    if not isinstance(obj, dict):
        raise ValueError(f'an event is a JSON object, got {type(obj).__name__}: {line!r:.200}')
    kind = obj.get('event')
    if not isinstance(kind, str):
        raise ValueError(f'an event names its kind as a string under "event", got {kind!r}')
    cls = KINDS.get(kind)
    if cls is None:
        raise ValueError(f'unknown event {kind!r}; the events are {", ".join(KINDS)}')
    rest = {k: v for k, v in obj.items() if k != 'event'}
    record, left = _read(cls, rest, f'{kind} event')
    if left:
        raise ValueError(f'{kind} event has unknown field(s) {", ".join(sorted(left))}')
    return record


def _read(cls, obj: dict, where: str):
    """Build ``cls`` from the keys of ``obj`` it names; return it and the keys left over."""
    hints = typing.get_type_hints(cls)
    left = dict(obj)
    values, missing = {}, []
    for f in fields(cls):
        hint = hints[f.name]
        if f.metadata.get(_FLATTEN):
            values[f.name], left = _read_flattened(_optional(hint), left, where)
        elif f.name in left:
            values[f.name] = _value(hint, left.pop(f.name), f'{where}: {f.name}')
        elif not f.metadata.get(_OMIT_NONE):
            missing.append(f.name)
    if missing:
        raise ValueError(f'{where} lacks {", ".join(missing)}')
    return cls(**values), left


def _read_flattened(cls, obj: dict, where: str):
    """Read a nested record whose keys sit beside the others: all of them or none."""
    names = [f.name for f in fields(cls)]
    present = [n for n in names if n in obj]
    if not present:
        return None, obj
    if len(present) < len(names):
        missing = [n for n in names if n not in obj]
        raise ValueError(f'{where} names {", ".join(present)} of a {cls.__name__} but '
                         f'lacks {", ".join(missing)}')
    return _read(cls, obj, where)


def _optional(hint):
    """Return X of ``X | None``."""
    args = [a for a in typing.get_args(hint) if a is not type(None)]
    return args[0] if args else hint


def _value(hint, raw, where: str):
    """Check ``raw`` (as json.loads gave it) against ``hint``; return the record's value."""
    if isinstance(hint, types.UnionType):        # X | None
        return None if raw is None else _value(_optional(hint), raw, where)
    if typing.get_origin(hint) is tuple:         # a Pose
        size = len(typing.get_args(hint))
        if not (isinstance(raw, list) and len(raw) == size and all(map(_is_number, raw))):
            raise ValueError(f'{where} must be a list of {size} numbers, got {raw!r}')
        return tuple(raw)
    if is_dataclass(hint):
        if not isinstance(raw, dict):
            raise ValueError(f'{where} must be an object, got {raw!r}')
        record, left = _read(hint, raw, where)
        if left:
            raise ValueError(f'{where} has unknown field(s) {", ".join(sorted(left))}')
        return record
    ok = {int: lambda v: isinstance(v, int) and not isinstance(v, bool),
          float: _is_number,
          str: lambda v: isinstance(v, str),
          dict: lambda v: isinstance(v, dict)}[hint]
    if not ok(raw):
        raise ValueError(f'{where} must be {_NAMES[hint]}, got {raw!r}')
    return raw


_NAMES = {int: 'a whole number', float: 'a number', str: 'a string', dict: 'an object'}


def _is_number(value) -> bool:
    # JSON writes 2.0 of a float as 2.0, but a reader may also meet an integer.
    return isinstance(value, (int, float)) and not isinstance(value, bool)
