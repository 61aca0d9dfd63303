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
One parameter file, one turn: the CLI, the planner node and the simulator agree.

Issue 10: with a curvature margin in a parameter file the node planned a
21.43 m turn and ``plan --config`` the same file a 20.80 m one.  Here a file
with a margin and a steering lag (and geometry, limits and a control rate off
the defaults) is read by the CLI as a subprocess, by the planner node through
``--params-file`` (rcl's own YAML reading) and by the field simulator; their
turn, vehicle and lag agree to 1e-9 with the core's plan for the file.
"""

import json
import math
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import yaml

from headland_turns.core.config import (
    first_side, node_parameters, PLANNER_NODE, request, settings_from, with_defaults)
from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import plan_turn
from headland_turns.ros.interface import TurnPlanned

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOL = 1e-9

FILE = """\
/**:
  ros__parameters:
    vehicle:
      rmin: 3.5
      ltf: 0.7
      ltr: 0.9
      btf: 1.7
      btr: 0.9
      max_steering_angle: 0.55
      max_steering_rate: 0.9
      steering_lag: 0.15
    turn:
      type: "auto"
      width: 14.0
      speed: 2.0
      curvature_margin: 0.15
    stream:
      control_rate: 40.0
      path_spacing: 0.05
    sim:
      publish_clock: false
# Another node's section: neither the planner nor the CLI may read it.
some_other_node:
  ros__parameters:
    turn:
      curvature_margin: 0.4
      width: 30.0
    vehicle:
      ltf: 2.0
"""
PASS_END = Pose2D(12.3, -4.5, 2.2)


@pytest.fixture
def params_file(tmp_path):
    path = tmp_path / 'machine.yaml'
    path.write_text(FILE, encoding='utf-8')
    return path


def _core(path):
    """Read the file as the core does: return its Settings and the first turn."""
    settings = settings_from(with_defaults(node_parameters(yaml.safe_load(path.read_text()))))
    return settings, plan_turn(request(settings, first_side(settings)))


def _cli(path):
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get('PYTHONPATH', ''))
    out = subprocess.run([sys.executable, '-m', 'headland_turns', 'plan', '--config', str(path),
                          '--json'], capture_output=True, text=True, cwd=ROOT, env=env,
                         check=True, timeout=120)
    return json.loads(out.stdout)


def test_the_file_changes_the_plan_so_agreement_is_not_the_defaults(params_file):
    settings, turn = _core(params_file)
    assert settings.curvature_margin == 0.15 and settings.steering_lag == 0.15
    assert settings.width == 14.0 and settings.vehicle.ltf == 0.7
    # The margin plans within Rmin / (1 - margin), so the turn is gentler.
    assert request(settings, 'left').rmin == pytest.approx(3.5 / 0.85, rel=1e-15)
    peak = np.abs(turn.sample_spacing(0.01).kappa).max()
    assert peak <= 0.85 / 3.5 * (1 + 1e-9)


def test_cli_node_and_simulator_read_one_machine_and_plan_one_turn(ros, params_file):
    from headland_turns.ros.field_sim import FieldSim
    from headland_turns.ros.planner import PlannerNode
    from ros_harness import Probe

    settings, turn = _core(params_file)
    args = ['--ros-args', '--params-file', str(params_file)]

    # The CLI, as a user runs it.
    cli = _cli(params_file)
    assert cli['turn'] == turn.kind
    assert abs(cli['length'] - turn.length) <= TOL
    assert abs(cli['headland_depth'] - turn.headland_depth) <= TOL
    assert np.allclose(cli['end_pose'], turn.end_pose, rtol=0, atol=TOL)
    inputs = cli['inputs']
    v = settings.vehicle
    assert (inputs['model'], inputs['ltf'], inputs['ltr'], inputs['btf'], inputs['btr']) == (
        v.model, v.ltf, v.ltr, v.btf, v.btr)
    assert (inputs['rmin'], inputs['speed'], inputs['width'], inputs['side']) == (
        settings.rmin, settings.speed, settings.width, first_side(settings))
    assert (inputs['max_angle'], inputs['max_rate']) == (settings.limits.max_angle,
                                                         settings.limits.max_rate)
    assert inputs['curvature_margin'] == settings.curvature_margin == 0.15
    assert inputs['steering_lag'] == settings.steering_lag == 0.15

    # The planner node, given the file as ROS gives it.
    node = ros.add(PlannerNode(context=ros.context, namespace='/one_cfg', cli_args=args))
    probe = ros.add(Probe(ros.context, namespace='/one_cfg'))
    try:
        assert node.get_name() == PLANNER_NODE
        # Every validated value the node streams and plans by, the lag included.
        assert node._settings == settings
        assert node.get_parameter('vehicle.steering_lag').value == 0.15
        assert node.get_parameter('turn.curvature_margin').value == 0.15
        assert probe.wait_for_subscriber()
        probe.send_pass_end(PASS_END.x, PASS_END.y, PASS_END.yaw)
        path = probe.wait_for(lambda: probe.messages('turn_path'))[-1]
        planned = probe.wait_for_event(TurnPlanned)[0]
    finally:
        ros.remove(probe)
        ros.remove(node)
    assert abs(planned['length'] - cli['length']) <= TOL
    assert abs(planned['length'] - turn.length) <= TOL
    smp = turn.sample_spacing(settings.path_spacing)
    x, y, heading = PASS_END.apply(smp.x, smp.y, smp.heading)
    got = np.array([(p.pose.position.x, p.pose.position.y, p.pose.orientation.z,
                     p.pose.orientation.w) for p in path.poses])
    assert len(got) == len(x)
    assert np.abs(got[:, 0] - x).max() <= TOL and np.abs(got[:, 1] - y).max() <= TOL
    assert np.abs(got[:, 2] - np.sin(0.5 * heading)).max() <= TOL
    assert np.abs(got[:, 3] - np.cos(0.5 * heading)).max() <= TOL
    # The path's depth past the pass-end line (its poses, spacing 0.05 m)
    # reaches the CLI's depth and does not pass it.
    along = (got[:, 0] - PASS_END.x) * math.cos(PASS_END.yaw) + (
        got[:, 1] - PASS_END.y) * math.sin(PASS_END.yaw)
    assert along.max() <= cli['headland_depth'] + TOL
    assert along.max() >= cli['headland_depth'] - 1e-3

    # The simulator, given the same file: the machine it drives and the
    # control period it steps by are the node's (constructed, not spun: it
    # would wait for a planner).
    sim = FieldSim(context=ros.context, namespace='/one_cfg_sim', cli_args=args)
    try:
        cfg = sim._cfg
        assert cfg.vehicle == settings.vehicle
        assert cfg.control_period_ns == int(1e9 / settings.control_rate)
        assert not cfg.publish_clock     # its own sim.* names come from the file too
        for name in ('vehicle.ltf', 'vehicle.btr', 'stream.control_rate', 'base_frame'):
            assert sim.get_parameter(name).value == node_parameters(
                yaml.safe_load(params_file.read_text())).get(
                    name, with_defaults({})[name])
    finally:
        sim.destroy_node()
