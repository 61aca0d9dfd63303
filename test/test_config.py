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

"""The one configuration path, ``core.config``, without ROS: files, defaults, validation."""

import dataclasses
import math

import pytest
import yaml

from headland_turns.core.config import (
    DEFAULTS, first_side, flatten, follow_options, GEOMETRY, node_parameters, PARAMETERS,
    parameters, PLANNER_NODE, request, settings_from, vehicle_from, with_defaults)
from headland_turns.core.limits import SteeringLimits
from headland_turns.core.plan import plan_turn
from headland_turns.core.steering import Vehicle


def _doc(text):
    return yaml.safe_load(text)


def _settings(**overrides):
    return settings_from(with_defaults(overrides))


# -- the table and its defaults ---------------------------------------------------


def test_the_table_names_each_parameter_once_with_a_description():
    names = [p.name for p in PARAMETERS]
    assert len(names) == len(set(names)) == len(DEFAULTS)
    assert all(p.description for p in PARAMETERS)
    for p in PARAMETERS:
        if p.bounds is not None:
            lo, hi = p.bounds
            assert lo <= p.default <= hi, p.name


def test_the_defaults_are_the_papers_tractor_with_its_steering_limits():
    s = settings_from(DEFAULTS)
    assert s.vehicle == Vehicle('II', 0.65, 0.8, 1.65, 0.8)
    assert s.rmin == 3.25 and s.speed == pytest.approx(2 * math.pi / 3)
    assert s.limits == SteeringLimits(0.6, 1.0)
    assert (s.kind, s.width, s.side, s.skip, s.max_depth) == ('auto', 16.0, 'alternate', 1,
                                                              None)
    assert s.curvature_margin == 0.0 and s.steering_lag == 0.0
    # The node's default turn: 20.83 m, peaking at the design fraction (0.8)
    # of the rate limit exactly (issue 11; 20.80 m at the old bound's 82 %).
    assert plan_turn(request(s, first_side(s))).length == pytest.approx(20.8268, abs=1e-4)


def test_parameters_picks_entries_in_the_order_asked():
    assert [p.name for p in parameters(GEOMETRY)] == list(GEOMETRY)
    assert parameters(('base_frame',))[0].default == 'base_link'
    with pytest.raises(KeyError):
        parameters(('sim.rate',))


# -- parameter files --------------------------------------------------------------


def test_nested_names_flatten_to_dotted_names():
    assert flatten({'turn': {'width': 9.0, 'side': 'left'}, 'vehicle.rmin': 4.0,
                    'base_frame': 'b'}) == {'turn.width': 9.0, 'turn.side': 'left',
                                            'vehicle.rmin': 4.0, 'base_frame': 'b'}


def test_a_wildcard_section_applies_to_every_node():
    doc = _doc('/**:\n  ros__parameters:\n    turn:\n      width: 9.0\n')
    assert node_parameters(doc) == {'turn.width': 9.0}
    assert node_parameters(doc, 'field_sim', '/ns') == {'turn.width': 9.0}


@pytest.mark.parametrize('key', [PLANNER_NODE, '/' + PLANNER_NODE])
def test_sections_apply_in_file_order_so_the_last_one_wins_as_in_rclpy(key):
    # Measured with rclpy (Jazzy): a wildcard after the node's own section
    # overrides it.
    own = f'{key}:\n  ros__parameters:\n    turn: {{width: 9.0}}\n'
    wild = '/**:\n  ros__parameters:\n    turn: {width: 5.0, speed: 1.0}\n'
    assert node_parameters(_doc(wild + own)) == {'turn.width': 9.0, 'turn.speed': 1.0}
    assert node_parameters(_doc(own + wild)) == {'turn.width': 5.0, 'turn.speed': 1.0}


def test_other_nodes_are_ignored_and_wildcards_match_by_name_token():
    doc = _doc('/**:\n  ros__parameters: {turn.width: 5.0}\n'
               'field_sim:\n  ros__parameters: {turn.width: 7.0}\n'
               '/ns/headland_planner:\n  ros__parameters: {turn.width: 6.0}\n')
    assert node_parameters(doc) == {'turn.width': 5.0}
    assert node_parameters(doc, namespace='/ns') == {'turn.width': 6.0}
    assert node_parameters(doc, 'field_sim') == {'turn.width': 7.0}
    star = _doc('/*:\n  ros__parameters: {turn.width: 8.0}\n'
                '/**/field_sim:\n  ros__parameters: {turn.width: 4.0}\n')
    assert node_parameters(star) == {'turn.width': 8.0}       # one name: the root namespace
    with pytest.raises(ValueError, match='no section for /ns/headland_planner'):
        node_parameters(star, namespace='/ns')
    assert node_parameters(star, 'field_sim', '/a/b') == {'turn.width': 4.0}


def test_a_namespace_may_be_nested_in_the_file():
    doc = _doc('ns:\n  headland_planner:\n    ros__parameters: {turn.width: 6.0}\n')
    assert node_parameters(doc, namespace='/ns') == {'turn.width': 6.0}


@pytest.mark.parametrize('text, message', [
    ('', 'no section for /headland_planner .*none'),
    ('field_sim:\n  ros__parameters: {sim.rate: 1.0}\n',
     r'no section for /headland_planner \(sections: /field_sim\); key it /\*\* or'),
    ('- 1\n- 2\n', 'must be a mapping of node names'),
    ('/**:\n  ros__parameters: [1, 2]\n', 'ros__parameters .* must be a mapping'),
    ('/**: 3\n', 'must be a mapping of node names'),
])
def test_a_file_the_planner_cannot_read_says_why(text, message):
    with pytest.raises(ValueError, match=message):
        node_parameters(_doc(text))


def test_names_the_planner_does_not_declare_are_ignored_over_the_defaults():
    values = with_defaults({'turn.width': 9.0, 'sim.rate': 100.0, 'turn.widht': 3.0})
    assert values == dict(DEFAULTS, **{'turn.width': 9.0})
    assert with_defaults({}) == DEFAULTS and with_defaults({}) is not DEFAULTS


# -- validation -----------------------------------------------------------------------


@pytest.mark.parametrize('name, value, message', [
    ('turn.width', 16, r'turn.width must be a floating-point number \(write it with a '
                       r'decimal point, e.g. 16.0\), got 16'),
    ('turn.width', '16', "turn.width must be a floating-point number, got '16'"),
    ('turn.skip', 1.0, 'turn.skip must be a whole number, got 1.0'),
    ('turn.skip', True, 'turn.skip must be a whole number, got True'),
    ('follow.odometry', 'yes', "follow.odometry must be true or false, got 'yes'"),
    ('vehicle.model', 2, 'vehicle.model must be a string, got 2'),
    ('vehicle.joint_names', ['a', 1], 'vehicle.joint_names must be a list of strings'),
    ('turn.width', 0.0, r'turn.width must be within \[0.001, 10000.0\] \(working width'),
    ('vehicle.max_steering_angle', 1.6, r'within \[0.001, 1.5\]'),
    ('turn.skip', 0, r'turn.skip must be within \[1, 1000\]'),
    ('turn.speed', math.nan, 'turn.speed must be finite'),
    ('turn.curvature_margin', 0.6, r'turn.curvature_margin must be within \[0.0, 0.5\]'),
    ('vehicle.steering_lag', -0.1, r'vehicle.steering_lag must be within \[0.0, 5.0\]'),
])
def test_a_value_ros_would_refuse_is_refused_naming_what_is_allowed(name, value, message):
    with pytest.raises(ValueError, match=message):
        _settings(**{name: value})


@pytest.mark.parametrize('overrides, message', [
    ({'vehicle.model': 'III'}, "steering model must be one of 'I', 'II', got 'III'"),
    ({'turn.type': 'loop'}, "turn.type must be one of 'u', .*got 'loop'"),
    ({'turn.side': 'up'}, "turn.side must be one of 'left', 'right', 'alternate', got 'up'"),
    ({'base_frame': ' '}, 'base_frame must name the frame of the setpoints'),
    ({'vehicle.joint_names': ['a', 'b', 'c']}, 'vehicle.joint_names .*: 4 distinct names'),
    ({'vehicle.joint_names': ['a', 'a', 'b', 'c']}, '4 distinct names'),
    ({'vehicle.joint_names': ['a', ' ', 'b', 'c']}, '4 distinct names'),
    ({'vehicle.model': 'I', 'vehicle.joint_names': ['a']},
     r'2 or 4 distinct names \(model I uses the first two\)'),
    ({'turn.type': 'u', 'turn.width': 8.0}, 'reaches working widths >= 11.9338 m'),
    ({'turn.width': 150.0, 'stream.path_spacing': 0.001},
     'turn_path would have .* poses .*raise stream.path_spacing'),
    ({'turn.speed': 0.05, 'stream.control_rate': 1000.0},
     'steering/trajectory would have .* points'),
])
def test_a_meaningless_setting_is_refused_naming_what_is_allowed(overrides, message):
    with pytest.raises(ValueError, match=message):
        _settings(**overrides)


def test_a_missing_parameter_is_named():
    values = dict(DEFAULTS)
    del values['turn.width']
    with pytest.raises(ValueError, match='parameter turn.width is missing'):
        settings_from(values)


def test_without_a_trial_plan_an_unreachable_width_waits_for_the_plan():
    s = settings_from(with_defaults({'turn.type': 'u', 'turn.width': 8.0}), trial=False)
    with pytest.raises(ValueError, match='11.9338'):
        plan_turn(request(s, 'left'))


def test_without_limits_the_plan_is_the_papers_turn():
    s = settings_from(DEFAULTS, limited=False)
    assert s.limits is None and s.kappa_max == pytest.approx(1 / 3.25)
    assert plan_turn(request(s, 'left')).length == pytest.approx(24.487, abs=1e-3)


def test_the_margin_widens_the_plan_but_not_the_machines_curvature_limit():
    s = _settings(**{'turn.curvature_margin': 0.2})
    r = request(s, 'right')
    assert r.rmin == pytest.approx(3.25 / 0.8, rel=1e-15) and r.side == 'right'
    assert s.kappa_max == pytest.approx(1 / 3.25)
    assert follow_options(s).kappa_max == s.kappa_max
    # Issue 10's figures for this file at the design rate fraction 0.8 (issue 11):
    # 21.52 m, 4.51 m deep (21.43 m, 4.46 m at the old conservative bound).
    turn = plan_turn(r)
    assert (turn.length, turn.headland_depth) == pytest.approx((21.5179, 4.5116), abs=1e-4)


def test_the_first_side_of_an_alternating_field_is_left():
    assert first_side(_settings()) == 'left'
    assert first_side(_settings(**{'turn.side': 'right'})) == 'right'


def test_the_follower_gets_the_settings_it_follows_by():
    s = _settings(**{'vehicle.steering_lag': 0.2, 'follow.odometry': True,
                     'stream.control_rate': 40.0})
    opts = follow_options(s)
    assert (opts.steering_lag, opts.odometry, opts.control_rate, opts.max_angle) == (
        0.2, True, 40.0, 0.6)
    assert opts.vehicle == s.vehicle and opts.gains == s.gains


def test_the_geometry_alone_is_what_the_simulator_drives():
    values = with_defaults({'vehicle.model': 'I', 'vehicle.ltf': 2.6})
    assert vehicle_from(values) == Vehicle('I', 2.6, 0.0, 1.65, 0.8)
    with pytest.raises(ValueError, match='vehicle.ltf must be a floating-point number'):
        vehicle_from(dict(values, **{'vehicle.ltf': 2}))


def test_settings_are_immutable():
    with pytest.raises(dataclasses.FrozenInstanceError):
        _settings().width = 3.0
