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
Closed loop with a machine that does not drive the plan: time- vs odometry-indexed.

The simulated tractor drives at 70 % or 130 % of the planned speed, and every
steering actuator lags the command by 0.2 s; both planners are told the lag
(vehicle.steering_lag) and identify nothing (follow.identify off), so that
what differs is the indexing alone (test_follow_untold and
bench/bench_follow_matrix.py drive the follower that is told nothing).  The
time-indexed stream then turns the heading by 0.7 or 1.3 times what the turn
needs and misses the next pass by metres (or never reaches its start line);
the odometry-indexed stream (follow.odometry) reaches it within 10 cm and
1 deg, in fact within a millimetre.  Sim time and lockstep make the numbers deterministic.
"""

import math

import pytest

from headland_turns.ros.interface import SimFailed, SimTurn, TurnCompleted, TurnPlanned
from ros_harness import Probe
from test_closed_loop import drive_field

pytestmark = pytest.mark.ros

LAG = 0.2


def _miss(ros, kind, width, model, scale, follow):
    """Return (|lateral| m, |heading| rad) where the turn meets or gives up on the next pass."""
    planner = {'turn.type': kind, 'turn.width': width, 'vehicle.model': model,
               'follow.odometry': follow, 'vehicle.steering_lag': LAG,
               'follow.max_offset': 3.0, 'follow.identify': False}
    if model == 'I':
        planner['vehicle.joint_names'] = ['front_left_steering_joint',
                                          'front_right_steering_joint']
    sim = {'disturbance.speed_scale': scale, 'actuator.time_constant': LAG, 'field.passes': 2}
    events, _ = drive_field(ros, planner=planner, sim=sim)
    turns = [e for e in events if e['event'] == SimTurn.EVENT]
    if turns:
        return abs(turns[0]['lateral_error']), abs(turns[0]['heading_error'])
    (failed,) = [e for e in events if e['event'] == SimFailed.EVENT]
    assert 'never reached the start line' in failed['reason'], failed
    return abs(failed['miss']['lateral']), abs(failed['miss']['heading'])


#: Through the nodes, one case per behaviour: test_follow's pure closed loop
#: (the same physics and follower, the same figures to the printed digit for
#: these) drives the whole (turn, model, speed scale) matrix.  auto I at 1.3
#: is the run that found the lockstep's race in follow mode.
SCALED = [('auto', 8.0, 'I', 1.3)]
SLIPPING = [('u', 16.0, 'II')]


@pytest.mark.parametrize('kind, width, model, scale', SCALED)
def test_odometry_indexed_reaches_the_next_pass_where_time_indexed_misses(
        ros, kind, width, model, scale):
    lat_time, head_time = _miss(ros, kind, width, model, scale, follow=False)
    lat_odom, head_odom = _miss(ros, kind, width, model, scale, follow=True)
    print(f'{kind} {model} x{scale}: time-indexed {lat_time * 1e3:.1f} mm '
          f'{math.degrees(head_time):.3f} deg; odometry-indexed {lat_odom * 1e3:.4f} mm '
          f'{math.degrees(head_odom):.5f} deg')
    assert lat_odom < 0.10 and head_odom < math.radians(1.0)
    # With the lag inverted at the wheels the miss is far inside that
    # (measured: at most 0.03 mm and 0.001 deg).
    assert lat_odom < 1e-3 and head_odom < math.radians(0.01)
    # "Much more": at least five times the odometry-indexed miss, and 10 cm or 2 deg
    # (measured 175 mm and 2.1 deg for the auto turn planned to the exact rate bound).
    assert lat_time > 5 * lat_odom or head_time > 5 * head_odom
    assert lat_time > 0.1 or head_time > math.radians(2.0)


def _closing(ros, kind, width, model, planner, sim):
    """Return (|lateral| m, |heading| rad, the planner's events) of one turn in sim time."""
    planner = {'turn.type': kind, 'turn.width': width, 'vehicle.model': model,
               'follow.odometry': True, 'vehicle.steering_lag': LAG,
               'follow.max_offset': 3.0, 'follow.identify': False, **planner}
    sim = {'actuator.time_constant': LAG, 'field.passes': 2, **sim}
    events, nodes = drive_field(
        ros, planner=planner, sim=sim,
        extra_nodes=[lambda context, ns: Probe(context, namespace=ns, name='grip_probe')],
        until=lambda nodes: any(e['event'] == TurnCompleted.EVENT for e in nodes[-1].events()))
    (turn,) = [e for e in events if e['event'] == SimTurn.EVENT]
    return abs(turn['lateral_error']), abs(turn['heading_error']), nodes[-1].events()


@pytest.mark.parametrize('kind, width, model', SLIPPING)
def test_a_grip_estimate_and_a_curvature_margin_take_wheel_slip_out(ros, kind, width, model):
    # Tyres that slip sideways drive 10 % less curvature than their wheels
    # steer, at 130 % of the planned speed.
    sim = {'disturbance.slip': 0.1, 'disturbance.speed_scale': 1.3}
    lat_plain, head_plain, _ = _closing(ros, kind, width, model, {}, sim)
    lat, head, planner_events = _closing(ros, kind, width, model, {
        'follow.estimate_grip': True, 'turn.curvature_margin': 0.15}, sim)
    print(f'{kind} {model} slip 0.1: plain {lat_plain * 1e3:.1f} mm '
          f'{math.degrees(head_plain):.3f} deg; grip estimate + margin {lat * 1e3:.2f} mm '
          f'{math.degrees(head):.4f} deg')
    # Measured: plain 25-194 mm and 1.4-5.4 deg; with both at most 1.4 mm and 0.023 deg.
    assert lat_plain > 0.02 and head_plain > math.radians(1.0)
    assert lat < 0.01 and head < math.radians(0.1)
    (completed,) = [e for e in planner_events if e['event'] == TurnCompleted.EVENT]
    assert completed['grip'] == pytest.approx(0.9, abs=0.01)


@pytest.mark.parametrize('kind, width', [('auto', 8.0)])
def test_odometry_indexed_absorbs_a_start_offset(ros, kind, width):
    lat, head, events = _closing(ros, kind, width, 'II', {}, {
        'disturbance.speed_scale': 1.3, 'disturbance.start_offset': 0.3})
    assert lat < 0.10
    assert head < math.radians(1.0)
    # The machine at 130 % of the planned speed ends the turn sooner: completed
    # says how long the turn streamed, planned the plan's duration.
    (planned,) = [e for e in events if e['event'] == TurnPlanned.EVENT]
    (completed,) = [e for e in events if e['event'] == TurnCompleted.EVENT]
    assert completed['duration'] < 0.85 * planned['duration']
