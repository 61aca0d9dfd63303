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
The order the swaths are worked in: passes, pass ends and next-pass starts (pipeline step 3).

The swaths (``swaths.plan_swaths``) are worked one after the other across
the field, boustrophedon: the first along the AB line (A to B), the next
back, and so on, so that every turn is a headland turn to the neighbouring
swath.  A pass runs from its swath's start to its end where the swath meets
the shrunk boundary; its pass end is that point with the pass's heading,
and the next pass starts at its own swath's end on the same side of the
field, heading back.  With an oblique headland edge the two are not level:
in the pass end's turn frame the next pass starts at (stagger, +-W, pi), the
stagger being the shrunk boundary's run along the pass between the swaths.
"""

from dataclasses import dataclass
import math

from headland_turns.core.frames import Pose2D, wrap_angle
from headland_turns.core.swaths import SwathPlan


@dataclass(frozen=True)
class Pass:
    """One pass: its swath's index, ``start`` and ``end`` poses (local frame), length (m)."""

    swath: int
    start: Pose2D
    end: Pose2D
    length: float


@dataclass(frozen=True)
class HeadlandTurnGoal:
    """
    A turn of the field: from pass ``number``'s end to the next pass's start.

    ``stagger`` (m, along the pass: > 0 the next pass starts beyond the pass
    end), ``lateral`` (m, > 0 to the left) and ``heading`` (rad) are the next
    start in the pass end's turn frame.
    """

    number: int
    pass_end: Pose2D
    next_start: Pose2D
    stagger: float
    lateral: float
    heading: float


def order_passes(plan: SwathPlan, first: int = 0, count: int | None = None,
                 reverse_first: bool = False) -> tuple:
    """
    Return the passes over ``count`` swaths from swath ``first`` (default all), alternating.

    ``reverse_first`` starts along B to A.  ValueError if the range is empty
    or out of the plan's swaths.
    """
    n = len(plan.swaths)
    if isinstance(first, bool) or not isinstance(first, int) or not 0 <= first < n:
        raise ValueError(f'the first swath must be a whole number in [0, {n - 1}], got {first!r}')
    count = n - first if count is None else count
    if isinstance(count, bool) or not isinstance(count, int) or not 1 <= count <= n - first:
        raise ValueError(f'the number of swaths must be a whole number in [1, {n - first}] '
                         f'from swath {first} of {n}, got {count!r}')
    out = []
    for k, sw in enumerate(plan.swaths[first:first + count]):
        backwards = (k % 2 == 1) != reverse_first
        a, b = (sw.end, sw.start) if backwards else (sw.start, sw.end)
        yaw = wrap_angle(sw.heading + (math.pi if backwards else 0.0))
        out.append(Pass(sw.index, Pose2D(a[0], a[1], yaw), Pose2D(b[0], b[1], yaw), sw.length))
    return tuple(out)


def turn_goals(passes) -> tuple:
    """Return the turn from each pass's end to the next pass's start, in order."""
    out = []
    for i, (this, nxt) in enumerate(zip(passes[:-1], passes[1:]), 1):
        x, y, h = this.end.to_local(nxt.start.x, nxt.start.y, nxt.start.yaw)
        out.append(HeadlandTurnGoal(i, this.end, nxt.start, float(x), float(y),
                                    wrap_angle(float(h))))
    return tuple(out)
