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
What to plan: the request the planners take, validated on construction.

A ``TurnRequest`` names the manoeuvre, the working width, Rmin, the turn speed
and the side of the next pass, with the optional skip, headland depth,
steering geometry, limits and minimum speed.  ``plan`` plans one and ``auto``
searches for one; both import it from here, so neither imports the other for
its type.
"""

from dataclasses import dataclass
import numbers

from headland_turns.core.limits import SteeringLimits
from headland_turns.core.steering import Vehicle
from headland_turns.core.validation import require_choice, require_positive

#: The paper's manoeuvres by name, then the automatic planner.
TURN_KINDS = ('u', 'omega', 'classic-u', 'classic-omega', 'auto')
SIDES = ('left', 'right')
#: What the auto planner optimises: the shortest turn within the limits, or
#: the gentlest (lowest peak wheel steering rate) within a length or depth budget.
OBJECTIVES = ('shortest', 'gentlest')


@dataclass(frozen=True)
class TurnRequest:
    """
    What to plan: manoeuvre, working width (m), Rmin (m), speed (m/s), side.

    Optional: ``skip`` (int >= 1), ``max_depth`` (m), ``vehicle``
    (``Vehicle``, default the paper's), ``limits`` (``SteeringLimits``) and
    ``min_speed`` (m/s, auto only, <= speed).

    The auto planner's own options: ``design_rate_fraction`` (0 < f <= 1,
    default 1) is the fraction of ``limits.max_rate`` that its turns are
    planned to, so that the follower's corrections and the lag inversion
    have steering rate to spare; ``objective`` ('shortest' or 'gentlest')
    and ``max_length`` (m, a budget on the turn's length).  'gentlest' needs
    a budget (``max_length`` or ``max_depth``) and is planned at the turn
    speed (no ``min_speed``).  The paper's named turns take none of these:
    they are the user's explicit choice, planned as printed and refused only
    if they break the machine's own limits (``limits``, not the design
    fraction of them) or the depth.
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
    design_rate_fraction: float = 1.0
    objective: str = 'shortest'
    max_length: float | None = None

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
        # The planners are built and tested for spans up to 50 Rmin (README);
        # past that a "turn" is a field crossing (1e6 m planned a 1000 km turn).
        if self.span > 50.0 * self.rmin * (1.0 + 1e-9):
            raise ValueError(f'the span to the next pass (skip x working width) must be '
                             f'<= 50 Rmin = {50.0 * self.rmin:.6g} m, got {self.span:.6g} m')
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
        self._check_auto_options()

    def _check_auto_options(self):
        f = require_positive('design steering-rate fraction', self.design_rate_fraction)
        if f > 1.0:
            raise ValueError(f'design steering-rate fraction must be within (0, 1] (the share '
                             f'of the max steering rate that turns are planned to), got {f!r}')
        object.__setattr__(self, 'design_rate_fraction', f)
        require_choice('objective', self.objective, OBJECTIVES)
        if self.max_length is not None:
            object.__setattr__(self, 'max_length',
                               require_positive('max turn length', self.max_length))
        if self.kind == 'auto' and self.objective == 'gentlest':
            if self.max_length is None and self.max_depth is None:
                raise ValueError("objective 'gentlest' needs a budget: a max turn length or a "
                                 'max headland depth (without one the gentlest turn is '
                                 'infinitely long)')
            if self.min_speed is not None:
                raise ValueError("objective 'gentlest' plans at the turn speed; a minimum "
                                 "turn speed is for objective 'shortest' (the fastest turn)")

    @property
    def span(self) -> float:
        """Return the lateral distance to the next pass, skip * working width, m."""
        return self.skip * self.width
