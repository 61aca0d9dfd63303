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
Planning a turn from a request: pick the manoeuvre, solve its width, build it.

This is the core's front door.  A ``TurnRequest`` (``request``) names the manoeuvre, the
working width Wset (the lateral distance between the two passes), Rmin, the
turn speed and the side of the next pass; ``plan_turn`` validates it, solves
L3 or theta (``width``) and returns the ``Turn``.

Optional fields: ``skip`` (the next pass is ``skip`` working widths away, so
the turn spans skip * Wset), ``max_depth`` (the headland depth available past
the pass-end line, m), ``vehicle`` and ``limits`` (the steering geometry and
the actuator limits, ``limits.SteeringLimits``) and ``min_speed`` (the auto
planner may slow down to it to fit the depth).

``kind='auto'`` is the automatic planner (``auto``): the shortest smooth turn
of any family within Rmin, the steering limits and the depth.  The paper's
turns keep their names and are planned exactly as printed; given limits or a
depth they are checked against them and refused, naming the limit, if they
break one.
"""

from headland_turns.core import manoeuvres, width as width_solve
from headland_turns.core.auto import plan_auto
from headland_turns.core.limits import limit_violations
# The request is its own module so that auto can take one without importing
# plan, which dispatches to auto; it is still plan's to hand out.
from headland_turns.core.request import SIDES, TURN_KINDS, TurnRequest
from headland_turns.core.turn import Turn

__all__ = ['SIDES', 'TURN_KINDS', 'TurnRequest', 'plan_turn']


def plan_turn(request: TurnRequest) -> Turn:
    """
    Plan the turn that ``request`` asks for, ending on the next pass.

    Raises ValueError, naming the feasible range or the binding limit and by
    how much, if the manoeuvre cannot reach the working width.
    """
    r = request
    w = r.span
    if r.kind == 'auto':
        return plan_auto(r)
    if r.kind == 'u':
        turn = manoeuvres.modified_u_turn(r.rmin, width_solve.u_turn_l3(w, r.rmin),
                                          r.speed, r.side)
    elif r.kind == 'omega':
        theta = width_solve.omega_theta(w, r.rmin)
        turn = manoeuvres.modified_omega_turn(r.rmin, theta, r.speed, r.side)
    elif r.kind == 'classic-u':
        turn = manoeuvres.classical_u_turn(r.rmin, w, r.speed, r.side)
    else:
        turn = manoeuvres.classical_omega_turn(r.rmin, w, r.speed, r.side)
    _check_named(turn, r)
    return turn


def _check_named(turn: Turn, r: TurnRequest):
    """Refuse a named turn that breaks the request's limits or depth."""
    problems = list(limit_violations(turn, r.rmin, r.vehicle, r.limits)) if r.limits else []
    if r.max_depth is not None and turn.headland_depth > r.max_depth * (1.0 + 1e-12):
        problems.append(f'max headland depth: the turn needs {turn.headland_depth:.6g} m, '
                        f'{turn.headland_depth - r.max_depth:.6g} m more than the limit of '
                        f'{r.max_depth:.6g} m')
    if problems:
        raise ValueError(f'the {r.kind} turn for a working width of {r.span:.6g} m breaks '
                         + '; '.join(problems) + "; turn type 'auto' plans within the limits")
