"""
Planning a turn from a request: pick the manoeuvre, solve its width, build it.

This is the core's front door.  A ``TurnRequest`` names the manoeuvre, the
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

from dataclasses import dataclass
import numbers

from headland_turns.core import manoeuvres, width as width_solve
from headland_turns.core.auto import plan_auto
from headland_turns.core.limits import limit_violations, SteeringLimits
from headland_turns.core.steering import Vehicle
from headland_turns.core.turn import Turn
from headland_turns.core.validation import require_choice, require_positive

#: The paper's manoeuvres by name, then the automatic planner.
TURN_KINDS = ('u', 'omega', 'classic-u', 'classic-omega', 'auto')
SIDES = ('left', 'right')


@dataclass(frozen=True)
class TurnRequest:
    """
    What to plan: manoeuvre, working width (m), Rmin (m), speed (m/s), side.

    Optional: ``skip`` (int >= 1), ``max_depth`` (m), ``vehicle``
    (``Vehicle``, default the paper's), ``limits`` (``SteeringLimits``) and
    ``min_speed`` (m/s, auto only, <= speed).
    """

    kind: str
    width: float
    rmin: float
    speed: float
    side: str = 'left'
    skip: int = 1
    max_depth: float | None = None
    vehicle: Vehicle | None = None
    limits: SteeringLimits | None = None
    min_speed: float | None = None

    def __post_init__(self):
        require_choice('turn type', self.kind, TURN_KINDS)
        require_choice('side', self.side, SIDES)
        object.__setattr__(self, 'width', require_positive('working width', self.width))
        object.__setattr__(self, 'rmin', require_positive('Rmin', self.rmin))
        object.__setattr__(self, 'speed', require_positive('turn speed', self.speed))
        if (isinstance(self.skip, bool) or not isinstance(self.skip, numbers.Integral)
                or self.skip < 1):
            raise ValueError(f'skip must be a whole number of passes >= 1, got {self.skip!r}')
        object.__setattr__(self, 'skip', int(self.skip))
        if self.max_depth is not None:
            object.__setattr__(self, 'max_depth',
                               require_positive('max headland depth', self.max_depth))
        if self.vehicle is not None and not isinstance(self.vehicle, Vehicle):
            raise ValueError(f'vehicle must be a Vehicle, got {self.vehicle!r}')
        if self.limits is not None and not isinstance(self.limits, SteeringLimits):
            raise ValueError(f'limits must be SteeringLimits, got {self.limits!r}')
        if self.min_speed is not None:
            v = require_positive('minimum turn speed', self.min_speed)
            if v > self.speed:
                raise ValueError(f'minimum turn speed {v!r} m/s exceeds the turn speed '
                                 f'{self.speed!r} m/s')
            object.__setattr__(self, 'min_speed', v)

    @property
    def span(self) -> float:
        """Return the lateral distance to the next pass, skip * working width, m."""
        return self.skip * self.width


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
