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
Closed loop: the planner's stream drives the simulated tractor onto each next pass.

Both nodes run in sim time, in lockstep (the simulator waits for each
setpoint before integrating on), so the result does not depend on the
machine's load.  Every field has three passes: a turn to the left, then one
to the right.  With an ideal actuator the closing error is what the 50 Hz
zero-order hold costs (about 0.04 mm); a first-order steering lag makes it
grow, quadratically in the time constant.

The whole matrix (turn, model, actuator) is asserted on the core's field
model driven by test_field_model's pure stand-in for the planner; three
fields of it (every turn, every model and every actuator at least once) run
through the two nodes over DDS, and must give the same figures to 1e-12.
"""

import itertools
import math
import threading
import time

import pytest
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_msgs.msg import String

from headland_turns.core.field import TurnResult
from headland_turns.ros import interface
from headland_turns.ros.field_sim import FieldSim, turn_event
from headland_turns.ros.interface import SimFailed, SimFieldDone, SimTurn
from headland_turns.ros.planner import PlannerNode
from test_field_model import of, worked

#: (turn type, working width): the paper's U- and Omega-turns at the paper's
#: widths, and the auto planner in the gap neither of them reaches.
TURNS = (('u', 16.0), ('omega', 2.0), ('auto', 8.0))
MODELS = ('I', 'II')
LAG = 0.1  # s, first-order time constant of every steering actuator
PERIOD = 0.02  # s, the planner's stream period (stream.control_rate 50 Hz)


class StatusRecorder(Node):
    """Collect the simulator's sim_status events, read by the schema, as JSON objects."""

    def __init__(self, context, namespace):
        super().__init__('status_recorder', namespace=namespace, context=context)
        self.lock = threading.Lock()
        self.events = []
        self.create_subscription(String, interface.SIM_STATUS_TOPIC, self._record,
                                 interface.EVENTS)

    def _record(self, msg):
        with self.lock:
            self.events.append(interface.as_dict(interface.read_status(msg)))

    def wait_for_end(self, timeout):
        """Wait for field_done or failed; return every event so far."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            with self.lock:
                if any(e['event'] in (SimFieldDone.EVENT, SimFailed.EVENT) for e in self.events):
                    break
            time.sleep(0.02)
        with self.lock:
            return list(self.events)


_counter = itertools.count()


def drive_field(ros, planner=None, sim=None, extra_nodes=(), timeout=300.0, until=None):
    """
    Work a field with a planner and a simulator in sim time; return (events, nodes).

    ``planner`` and ``sim`` are parameter overrides (name -> value) on top of
    a short field: three passes of 4 m, alternate sides.  ``extra_nodes``
    are factories (context, namespace) of more nodes to spin alongside; after
    the end they keep spinning until ``until(nodes)`` is true (the last
    messages they wait for have arrived; at most 30 s).  The lockstep
    waits for every setpoint however loaded the machine is (a simulator that
    gave up after its default 10 s of real time would hold the last one and
    spoil the figures); ``timeout`` (s, real) only bounds a run that hangs.
    """
    ns = f'/field{next(_counter)}'
    planner_params = {'use_sim_time': True, 'turn.side': 'alternate'}
    planner_params.update(planner or {})
    sim_params = {'field.passes': 3, 'field.pass_length': 4.0, 'sim.publish_clock': True,
                  'sim.setpoint_timeout': 60.0}
    sim_params.update(sim or {})
    if 'vehicle.model' in planner_params:
        sim_params.setdefault('vehicle.model', planner_params['vehicle.model'])
    nodes = [
        PlannerNode(context=ros.context, namespace=ns, parameter_overrides=[
            Parameter(k, value=v) for k, v in planner_params.items()]),
        FieldSim(context=ros.context, namespace=ns, parameter_overrides=[
            Parameter(k, value=v) for k, v in sim_params.items()]),
        StatusRecorder(ros.context, ns),
    ] + [make(ros.context, ns) for make in extra_nodes]
    for node in nodes:
        ros.add(node)
    try:
        events = nodes[2].wait_for_end(timeout)
        deadline = time.monotonic() + 30.0
        while until is not None and not until(nodes) and time.monotonic() < deadline:
            time.sleep(0.02)
        return events, nodes
    finally:
        for node in nodes:
            ros.remove(node)


def turns_of(events):
    """Return the per-turn results among ``events``, after checking the field ended well."""
    failed = [e for e in events if e['event'] == SimFailed.EVENT]
    assert not failed, failed
    assert events and events[-1]['event'] == SimFieldDone.EVENT, events[-3:]
    return [e for e in events if e['event'] == SimTurn.EVENT]


def field(kind, width, model, lag=0.0, compensate=False):
    """Return the turns of a field worked by the field model and the pure planner stand-in."""
    return [interface.as_dict(turn_event(r))
            for r in of(TurnResult, worked(kind, width, model, lag, compensate))]


#: The fields driven through the nodes: every turn, every model and every
#: actuator (ideal, lagged, lag told to the planner) at least once.
THROUGH_ROS = [('u', 16.0, 'I', 0.0, False), ('omega', 2.0, 'II', LAG, False),
               ('auto', 8.0, 'I', LAG, True)]


def _setpoints_of(duration):
    """Return how many setpoints the planner streams for a turn: one per period, and a zero."""
    n = 0
    while (n * round(PERIOD * 1e9)) * 1e-9 < duration:
        n += 1
    return n + 1


@pytest.mark.parametrize('model', MODELS)
@pytest.mark.parametrize('kind, width', TURNS)
def test_ideal_actuator_reaches_each_next_pass_within_5_cm_and_half_a_degree(kind, width, model):
    turns = field(kind, width, model)
    assert [t['side'] for t in turns] == ['left', 'right']
    for t in turns:
        assert t['turn'] == kind or (kind == 'auto' and t['turn'].startswith('auto:'))
        assert t['width'] == pytest.approx(width, abs=1e-9)
        assert abs(t['lateral_error']) < 0.05, t
        assert abs(math.degrees(t['heading_error'])) < 0.5, t


@pytest.mark.parametrize('model', MODELS)
@pytest.mark.parametrize('kind, width', TURNS)
def test_a_steering_lag_makes_the_closing_error_grow(kind, width, model):
    ideal = field(kind, width, model)
    lagged = field(kind, width, model, LAG)
    worst_ideal = max(abs(t['lateral_error']) for t in ideal)
    worst_lagged = max(abs(t['lateral_error']) for t in lagged)
    # Measured: ~0.04 mm ideal, 10-13 mm with a 0.1 s lag (about 250 times).
    assert worst_lagged > 10.0 * worst_ideal
    assert worst_lagged > 1e-3
    # The lagging tractor swings out: it ends outside the planned turn, every time.
    for t in lagged:
        outside = -1.0 if t['side'] == 'left' else 1.0
        assert t['lateral_error'] * outside > 0.0
    # And it arrives late, by about the lag twice (in, and back out of, the turn).
    assert min(t['time_error'] for t in lagged) > max(t['time_error'] for t in ideal)


@pytest.mark.parametrize('model', MODELS)
@pytest.mark.parametrize('kind, width', TURNS)
def test_a_planner_told_the_lag_streams_its_inverse_and_the_error_is_gone(kind, width, model):
    ideal = field(kind, width, model)
    lagged = field(kind, width, model, LAG)
    compensated = field(kind, width, model, LAG, compensate=True)
    worst = {name: max(abs(t['lateral_error']) for t in turns)
             for name, turns in (('ideal', ideal), ('lagged', lagged),
                                 ('compensated', compensated))}
    print(f'{kind} {model}: worst lateral error, mm: ' + ', '.join(
        f'{name} {value * 1e3:.4f}' for name, value in worst.items()))
    # angle + lag * rate is the lag's exact inverse: what is left is the 50 Hz
    # hold's error (measured: 0.02-0.13 mm, against 10-13 mm uncompensated).
    assert worst['compensated'] < 0.02 * worst['lagged']
    assert worst['compensated'] < 0.5e-3
    for t in compensated:
        assert abs(math.degrees(t['heading_error'])) < 0.01


@pytest.mark.parametrize('kind, width, model, lag, compensate', THROUGH_ROS)
def test_through_the_nodes_each_turn_closes_as_the_field_model_says(
        ros, kind, width, model, lag, compensate):
    planner = {'turn.type': kind, 'turn.width': width, 'vehicle.model': model,
               'vehicle.steering_lag': lag if compensate else 0.0}
    events, _ = drive_field(ros, planner=planner, sim={'actuator.time_constant': lag})
    nodes = turns_of(events)
    assert [t['side'] for t in nodes] == ['left', 'right']
    for t in nodes:
        # Lockstep: every setpoint of the stream was applied, each for one
        # period, none was waited out.
        assert t['missed_setpoints'] == 0
        assert t['setpoints'] == _setpoints_of(t['duration'])
        assert t['max_setpoint_gap'] == pytest.approx(PERIOD, abs=1e-9)
    # In lockstep nothing but the transport is left to differ from the model.
    alone = field(kind, width, model, lag, compensate)
    assert [a.keys() for a in alone] == [n.keys() for n in nodes]
    for a, n in zip(alone, nodes):
        for key, value in n.items():
            if isinstance(value, (float, list)):
                assert a[key] == pytest.approx(value, rel=0.0, abs=1e-12), (key, a, n)
            else:
                assert a[key] == value, (key, a, n)
