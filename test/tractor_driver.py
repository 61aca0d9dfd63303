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
The planner's side of driving a simulated tractor through a turn, without ROS.

The pure closed-loop tests drive the core's kinematic tractor with what the
planner node streams: ``test_follow`` against the follower in lockstep, and
``test_field_model`` a whole core ``Field``.  Both build the follower the way
the node does and turn its setpoint into the four wheel angles the simulator
takes, so both do it here, once.  (``test_tracking`` drives a point at the
curvature level instead, with the core's exact arc step.)
"""

from headland_turns.core.follow import FollowOptions
from headland_turns.core.limits import curvature_bounds
from headland_turns.core.steering import Vehicle, WHEELS


def follow_options(model, speed, control_rate, rmin, limits, /, **kwargs) -> FollowOptions:
    """
    Return the node's follow options for steering ``model`` ('I' or 'II').

    Clipped to ``limits.max_angle``, with the largest curvature the node plans
    with (``curvature_bounds`` at ``rmin`` and ``speed``); ``kwargs`` override
    any option, ``speed`` too (the others are positional-only for that).
    """
    vehicle = Vehicle(model)
    options = {'vehicle': vehicle, 'speed': speed, 'control_rate': control_rate,
               'max_angle': limits.max_angle,
               'kappa_max': curvature_bounds(rmin, speed, vehicle, limits).kappa_max}
    return FollowOptions(**{**options, **kwargs})


def wheel_command(setpoint) -> tuple:
    """Return a follower setpoint's commands as the four wheel angles, WHEELS order, rad."""
    command = [0.0] * 4
    for wheel, value in zip(setpoint.wheels, setpoint.commands):
        command[WHEELS.index(wheel)] = value
    return tuple(command)
