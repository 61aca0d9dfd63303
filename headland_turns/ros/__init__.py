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
The ROS 2 side of headland_turns: everything that imports rclpy or a message package.

- ``planner``     the planner node: pass ends in, turn_path and steering setpoints out
- ``field_sim``   the simulated tractor node: a field worked in sim time, in lockstep
- ``parameters``  parameter descriptors over the core's one parameter table
- ``messages``    core types to ROS messages
- ``interface``   topic names, QoS profiles, and the events on turn_status and sim_status
- ``entry``       a node's ``main()``: init, spin, and a shutdown that always ends

The mathematics and the state machines live in ``headland_turns.core``.
"""
