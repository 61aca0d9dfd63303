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
The ROS-free core of headland_turns: numpy and scipy only.

Boryga, Kolodziej, Golacki, "Modification of Typical Headland Manoeuvres Using
Transition Curves", Appl. Sci. 2025, 15, 8817.  One module per concept:

- ``curves``      straights, arcs and trigonometric transition curves (eqs. 3-8)
- ``turn``        a turn as a chain of segments with characteristic points, and
                  what was solved for it (``TurnInfo``)
- ``manoeuvres``  the modified and classical U- and Omega-turns (Tables 1, 2)
- ``width``       the working-width solves: L3, theta and Algorithm 1
- ``kinematics``  velocity, acceleration and jerk at constant speed (sec. 2.3)
- ``steering``    wheel angles and rates of models I and II (eqs. 15-18)
- ``frames``      pass-end poses, placing a turn in the world, wrapping angles
- ``limits``      steering limits -> curvature and curvature-rate bounds, checks
- ``families``    smooth turn families sized by those bounds (u-arc, dip, ...)
- ``auto``        the shortest (or fastest) turn of any family within the limits
- ``request``     what to plan: the validated ``TurnRequest``
- ``plan``        requests in, turns out
- ``analysis``    sampled profiles and peaks
- ``solvers``     scipy's root finders and quadrature, imported on first use
- ``tracking``    projection on a turn, curvature feedback, grip, lag inversion
- ``follow``      the follower: a time or odometry sample in, a setpoint out
- ``kinematic_model``  the simulated tractor: wheel angles and speed in, pose out
- ``field``       the simulated field: passes, pass ends, turns, closing errors,
                  as a state machine
- ``config``      the one parameter table (the paper's defaults), parameter
                  files, validation into Settings for node, simulator and CLI

Nothing here imports rclpy or any message package (test_core_is_ros_free).
"""

from headland_turns.core.auto import max_auto_speed, plan_auto
from headland_turns.core.families import FAMILIES
from headland_turns.core.limits import (
    advise_speed, curvature_bounds, CurvatureBounds, limit_violations, SteeringLimits)
from headland_turns.core.plan import SIDES, TURN_KINDS, TurnRequest, plan_turn
from headland_turns.core.steering import Vehicle, WHEELS
from headland_turns.core.turn import Candidate, Turn, TurnInfo, TurnSamples

__all__ = ['Candidate', 'CurvatureBounds', 'FAMILIES', 'SIDES', 'SteeringLimits', 'TURN_KINDS',
           'Turn', 'TurnInfo', 'TurnRequest', 'TurnSamples', 'Vehicle', 'WHEELS', 'advise_speed',
           'curvature_bounds', 'limit_violations', 'max_auto_speed', 'plan_auto', 'plan_turn']
