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

"""The event schema without ROS: every record round-trips, and every bad line is refused."""

from dataclasses import fields
import json

from hypothesis import given, strategies as st
import pytest

from headland_turns.core import events as ev

finite = st.floats(allow_nan=False, allow_infinity=False)
text = st.text(max_size=20)
whole = st.integers(min_value=0, max_value=10**12)
pose = st.tuples(finite, finite, finite)
params = st.dictionaries(st.text(max_size=8), st.one_of(finite, text, st.booleans(), whole),
                         max_size=4)


def _records():
    """Return a strategy for every event record, each field of its wire type."""
    by_type = {int: whole, float: finite, str: text, dict: params, ev.Pose: pose,
               float | None: st.none() | finite}
    nested = {}
    for cls in (ev.Stamp, ev.SimActuator, ev.SimDisturbance, ev.Miss):
        nested[cls] = st.builds(cls, **{f.name: by_type[f.type] for f in fields(cls)})
    nested[ev.Miss | None] = st.none() | nested[ev.Miss]
    by_type.update(nested)
    by_type[ev.MissedPass | None] = st.none() | st.builds(
        ev.MissedPass, **{f.name: by_type[f.type] for f in fields(ev.MissedPass)})
    return st.one_of([st.builds(cls, **{f.name: by_type[f.type] for f in fields(cls)})
                      for cls in ev.KINDS.values()])


@given(_records())
def test_every_record_reads_back_as_itself_and_writes_back_the_same_line(event):
    line = ev.encode(event)
    assert ev.decode(line) == event
    assert ev.encode(ev.decode(line)) == line
    obj = json.loads(line)
    assert obj['event'] == event.EVENT and list(obj) == sorted(obj)
    assert ev.as_dict(event) == obj


def _planned(**changes):
    fields = dict(event='planned', turn_number=1, turn='u', frame_id='map', length=30.0,
                  duration=10.0, side='left', end_pose=[0.0, 16.0, 3.14], params={'a': 1})
    fields.update(changes)
    return {k: v for k, v in fields.items() if v is not _GONE}


_GONE = object()


def test_the_line_is_the_one_the_planner_wrote_before_the_schema():
    # What node.py published with json.dumps(dict(event=..., **fields), sort_keys=True).
    planned = ev.TurnPlanned(turn_number=3, turn='auto:u-arc', frame_id='odom', length=31.5,
                             duration=9.93, side='right', end_pose=(0.0, -16.0, 3.14),
                             params={'family': 'u-arc', 'sigma': 0.5})
    before = json.dumps(dict(event='planned', turn_number=3, turn='auto:u-arc',
                             frame_id='odom', length=31.5, duration=9.93, side='right',
                             end_pose=[0.0, -16.0, 3.14],
                             params={'family': 'u-arc', 'sigma': 0.5}), sort_keys=True)
    assert ev.encode(planned) == before


def test_grip_is_a_key_only_when_the_planner_estimates_it():
    assert 'grip' not in json.loads(ev.encode(ev.TurnCompleted(1, 10.0)))
    assert json.loads(ev.encode(ev.TurnCompleted(1, 10.0, 0.9)))['grip'] == 0.9
    assert ev.decode('{"event": "completed", "turn_number": 1, "duration": 10.0}').grip is None


def test_a_missed_next_pass_is_a_record_of_its_own_beside_the_reason():
    miss = ev.MissedPass(turn_number=2, turn='u', side='right', width=16.0, duration=11.7,
                         miss=ev.Miss(-3.0, 1.25, -0.5), pass_end=(4.0, 0.0, 0.0),
                         next_pass_start=(4.0, 16.0, 3.14))
    line = ev.encode(ev.SimFailed('turn 2 never reached the start line', miss))
    obj = json.loads(line)
    # On the wire the turn's keys sit beside the reason, as the simulator always wrote them.
    assert obj['turn_number'] == 2 and obj['miss'] == {'along': -3.0, 'lateral': 1.25,
                                                       'heading': -0.5}
    assert ev.decode(line).missed == miss
    assert ev.decode('{"event": "failed", "reason": "no planner"}') == ev.SimFailed('no planner')
    unmeasured = ev.SimFailed('x', ev.MissedPass(2, 'u', 'left', 8.0, 5.0, None, (0, 0, 0),
                                                 (0, 8, 3)))
    assert json.loads(ev.encode(unmeasured))['miss'] is None
    assert ev.decode(ev.encode(unmeasured)) == unmeasured


def test_the_kinds_are_distinct_across_the_two_topics():
    kinds = [cls.EVENT for cls in ev.TURN_STATUS + ev.SIM_STATUS]
    assert len(set(kinds)) == len(kinds) == len(ev.KINDS)


def test_an_integer_where_a_number_is_due_is_read_as_it_is_written():
    event = ev.decode(json.dumps(_planned(length=30)))
    assert event.length == 30 and ev.encode(event) == json.dumps(_planned(length=30),
                                                                 sort_keys=True)


@pytest.mark.parametrize('line, reason', [
    ('not json', 'line of JSON'),
    (None, 'line of JSON'),
    ('[1, 2]', 'JSON object, got list'),
    ('{"turn_number": 1}', 'names its kind'),
    ('{"event": 3}', 'names its kind'),
    ('{"event": "landed"}', "unknown event 'landed'"),
    (json.dumps(_planned(length=_GONE, side=_GONE)), 'planned event lacks length, side'),
    (json.dumps(_planned(colour='red')), 'unknown field(s) colour'),
    (json.dumps(_planned(turn_number='1')), 'turn_number must be a whole number'),
    (json.dumps(_planned(turn_number=1.0)), 'turn_number must be a whole number'),
    (json.dumps(_planned(turn_number=True)), 'turn_number must be a whole number'),
    (json.dumps(_planned(length='long')), 'length must be a number'),
    (json.dumps(_planned(length=None)), 'length must be a number'),
    (json.dumps(_planned(length=False)), 'length must be a number'),
    (json.dumps(_planned(turn=7)), 'turn must be a string'),
    (json.dumps(_planned(params=[1])), 'params must be an object'),
    (json.dumps(_planned(end_pose=[0.0, 1.0])), 'end_pose must be a list of 3 numbers'),
    (json.dumps(_planned(end_pose=[0.0, 1.0, 'x'])), 'end_pose must be a list of 3 numbers'),
    (json.dumps(_planned(end_pose={'x': 0})), 'end_pose must be a list of 3 numbers'),
    ('{"event": "started", "turn_number": 1, "start_time": 0.0, "start_stamp": 5}',
     'start_stamp must be an object'),
    ('{"event": "started", "turn_number": 1, "start_time": 0.0, "start_stamp": {"sec": 1}}',
     'started event: start_stamp lacks nanosec'),
    ('{"event": "started", "turn_number": 1, "start_time": 0.0, '
     '"start_stamp": {"sec": 1, "nanosec": 2, "ms": 3}}', 'start_stamp has unknown field(s) ms'),
    ('{"event": "failed", "reason": "x", "turn_number": 2, "side": "left"}',
     'names turn_number, side of a MissedPass but lacks turn, width, duration, miss'),
    ('{"event": "completed", "turn_number": 1, "duration": 1.0, "grip": "high"}',
     'grip must be a number'),
])
def test_a_line_that_is_no_event_is_refused_with_its_reason(line, reason):
    with pytest.raises(ValueError) as err:
        ev.decode(line)
    assert reason in str(err.value)


def test_only_event_records_are_written():
    with pytest.raises(TypeError, match='not an event record'):
        ev.encode({'event': 'planned'})
    with pytest.raises(TypeError, match='not an event record'):
        ev.encode(ev.Stamp(1, 2))
