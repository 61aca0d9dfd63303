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
The ROS side of the planner's parameters: descriptors and declaration.

The table itself (names, defaults, descriptions, ranges) and the validation
into ``Settings`` are ``core.config``, which the CLI and the field simulator
read too; this module only turns the table into ``ParameterDescriptor``s and
declares them on a node.  A node's set-parameters callback validates with the
same ``core.config.settings_from``, so a run-time change is checked exactly as
a start-up value is.
"""

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from headland_turns.core.config import PARAMETERS


def descriptor(name, description, bounds) -> ParameterDescriptor:
    """Build the descriptor of one parameter: its description and its range, if any."""
    d = ParameterDescriptor(name=name, description=description)
    if isinstance(bounds, tuple) and isinstance(bounds[0], int):
        d.integer_range = [IntegerRange(from_value=bounds[0], to_value=bounds[1], step=1)]
    elif bounds is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(bounds[0]),
                                                     to_value=float(bounds[1]), step=0.0)]
    return d


def declare_all(node, parameters=PARAMETERS):
    """Declare every (name, default, description, range) of ``parameters`` on ``node``."""
    for name, default, description, bounds in parameters:
        node.declare_parameter(name, default, descriptor(name, description, bounds))


def current_values(node, parameters=PARAMETERS, overrides=()) -> dict:
    """
    Return ``node``'s values of ``parameters`` (name -> value), ``overrides`` applied.

    ``overrides`` are the Parameters of a set-parameters request, which the
    callback validates before the node takes them.
    """
    values = {p.name: p.value for p in node.get_parameters([row[0] for row in parameters])}
    values.update((p.name, p.value) for p in overrides)
    return values
