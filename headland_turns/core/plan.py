"""
Planning a turn from a request: pick the manoeuvre, solve its width, build it.

This is the core's front door.  A ``TurnRequest`` names the manoeuvre, the
working width Wset (the lateral distance between the two passes), Rmin, the
turn speed and the side of the next pass; ``plan_turn`` validates it, solves
L3 or theta (``width``) and returns the ``Turn``.
"""

from dataclasses import dataclass

from headland_turns.core import manoeuvres, width as width_solve
from headland_turns.core.turn import Turn
from headland_turns.core.validation import require_choice, require_positive

#: The paper's manoeuvres by name.
TURN_KINDS = ('u', 'omega', 'classic-u', 'classic-omega')
SIDES = ('left', 'right')


@dataclass(frozen=True)
class TurnRequest:
    """What to plan: manoeuvre, working width (m), Rmin (m), speed (m/s), side."""

    kind: str
    width: float
    rmin: float
    speed: float
    side: str = 'left'

    def __post_init__(self):
        require_choice('turn type', self.kind, TURN_KINDS)
        require_choice('side', self.side, SIDES)
        object.__setattr__(self, 'width', require_positive('working width', self.width))
        object.__setattr__(self, 'rmin', require_positive('Rmin', self.rmin))
        object.__setattr__(self, 'speed', require_positive('turn speed', self.speed))


def plan_turn(request: TurnRequest) -> Turn:
    """
    Plan the turn that ``request`` asks for, ending on the next pass.

    Raises ValueError, naming the feasible range, if the manoeuvre cannot
    reach the working width.
    """
    r = request
    if r.kind == 'u':
        return manoeuvres.modified_u_turn(r.rmin, width_solve.u_turn_l3(r.width, r.rmin),
                                          r.speed, r.side)
    if r.kind == 'omega':
        theta = width_solve.omega_theta(r.width, r.rmin)
        return manoeuvres.modified_omega_turn(r.rmin, theta, r.speed, r.side)
    if r.kind == 'classic-u':
        return manoeuvres.classical_u_turn(r.rmin, r.width, r.speed, r.side)
    return manoeuvres.classical_omega_turn(r.rmin, r.width, r.speed, r.side)
