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
The paper's headland manoeuvres as chains of segments.

Each builder takes the already-solved free parameter (L3 of the U-turn, theta
of the Omega-turn; see ``width`` for the solves) and returns a ``Turn`` in the
turn frame, in the side the paper draws it:

- modified U-turn, Table 1 and Figure 3: two transitions 0 -> 1/Rmin -> 0
  turning pi/4 each (L1 = L2 = pi Rmin / 2, eq. 9), then the straight L3; ends
  on the left at (0, W).
- modified Omega-turn, Table 2 and Figure 4: transitions of L1 = L2 = 2 theta
  Rmin swing out by 2 theta, a transition of L3 = 4 theta Rmin turns back to 0
  at curvature -1/Rmin, then a quarter circle of Rmin; ends on the right at
  (0, -W).
- classical U-turn and Omega-turn (Figure 1b, 1c): arcs of Rmin and straights
  only, with the curvature jumps the paper criticises (Figures 12, 13).

Every turn is symmetric: the builders make the half from P0 to H and mirror it.
"""

import itertools
import math

from headland_turns.core.curves import arc, Segment, straight, transition_for_heading
from headland_turns.core.turn import mirror_points, mirrored_joints, Turn, TurnInfo
from headland_turns.core.validation import (
    require_choice, require_non_negative, require_positive)

#: Turn kinds and the side of the next pass each ends on as the paper draws it.
NATIVE_SIDE = {
    'u': 'left',
    'omega': 'right',
    'classic-u': 'left',
    'classic-omega': 'right',
}

#: Largest swing-out angle of the modified Omega-turn: W(theta) reaches 0 here
#: (18.9678 deg, whatever Rmin; test_width checks it); beyond it the two
#: halves of the loop would cross.
OMEGA_THETA_MAX = math.radians(18.967761373933257)


def u_turn_half(rmin: float, l3: float) -> tuple:
    """Segments P0-P1, P1-P2, P2-H of the modified U-turn (Table 1)."""
    k = 1.0 / require_positive('Rmin', rmin)
    require_non_negative('straight length L3', l3)
    return (transition_for_heading(math.pi / 4, k, rising=True),
            transition_for_heading(math.pi / 4, k, rising=False),
            straight(l3))


def omega_turn_half(rmin: float, theta: float) -> tuple:
    """Segments P0-P1, P1-P2, P2-P3, P3-H of the modified Omega-turn (Table 2)."""
    k = 1.0 / require_positive('Rmin', rmin)
    theta = require_positive('swing-out angle theta', theta)
    # transition_for_heading's lengths (L = 2 theta / k), built directly: with
    # Rmin and theta checked, every length and curvature here is finite and
    # the transitions' curvatures differ, so the per-segment checks can say
    # nothing new (this is the Omega planner's inner step).
    l1 = 2.0 * theta / k
    return (Segment(l1, 0.0, k), Segment(l1, k, 0.0), Segment(4.0 * theta * rmin, 0.0, -k),
            Segment(math.pi * rmin / 2.0, -k, -k))


def _symmetric_turn(kind, half, names, speed, info, side, joints=None):
    """Build the whole turn from its native half; ``joints`` are ``chain(half)`` if known."""
    require_choice('side', side, ('left', 'right'))
    if side != NATIVE_SIDE[kind]:
        half = tuple(seg.mirrored() for seg in half)
        joints = None if joints is None else mirrored_joints(joints)
    # Arc lengths only: summed as chain sums them, without its quadrature.
    s = tuple(itertools.accumulate((seg.length for seg in half), initial=0.0))
    return Turn.from_half(kind, half, mirror_points(list(zip(names, s)), s[-1]), speed, info,
                          joints)


def modified_u_turn(rmin: float, l3: float, speed: float, side: str = 'left') -> Turn:
    """Build the modified U-turn with straight L3 between its transition pairs."""
    half = u_turn_half(rmin, l3)
    return _symmetric_turn('u', half, ('P0', 'P1', 'P2', 'H'), speed,
                           TurnInfo(l3=float(l3), rmin=float(rmin)), side)


def modified_omega_turn(rmin: float, theta: float, speed: float,
                        side: str = 'right') -> Turn:
    """Build the modified Omega-turn with swing-out angle ``theta`` (rad)."""
    # Here, not at the top: width builds on this module's halves.
    from headland_turns.core.width import omega_half_joints
    half = omega_turn_half(rmin, theta)
    return _symmetric_turn('omega', half, ('P0', 'P1', 'P2', 'P3', 'H'), speed,
                           TurnInfo(theta=float(theta), rmin=float(rmin)), side,
                           omega_half_joints(half))


def classical_u_turn(rmin: float, width: float, speed: float, side: str = 'left') -> Turn:
    """Quarter circle, straight, quarter circle: needs W >= 2 Rmin."""
    require_positive('Rmin', rmin)
    require_positive('working width', width)
    if width < 2.0 * rmin:
        raise ValueError(f'the classical U-turn needs a working width >= 2 Rmin = '
                         f'{2 * rmin:.6g} m, got {width:.6g} m; use the Omega-turn')
    half = (arc(math.pi * rmin / 2.0, 1.0 / rmin), straight(width / 2.0 - rmin))
    return _symmetric_turn('classic-u', half, ('P0', 'P1', 'H'), speed,
                           TurnInfo(rmin=float(rmin)), side)


def classical_omega_turn(rmin: float, width: float, speed: float,
                         side: str = 'right') -> Turn:
    """
    Arc out by alpha, loop back by pi + 2 alpha, arc in: needs W < 2 Rmin.

    The three circles of radius Rmin touch one another; the middle one's centre
    sits on the line of symmetry y = -W/2, which fixes
    cos(alpha) = (Rmin + W/2) / (2 Rmin).
    """
    require_positive('Rmin', rmin)
    require_positive('working width', width)
    if width >= 2.0 * rmin:
        raise ValueError(f'the classical Omega-turn needs a working width < 2 Rmin = '
                         f'{2 * rmin:.6g} m, got {width:.6g} m; use the U-turn')
    k = 1.0 / rmin
    alpha = math.acos((rmin + width / 2.0) / (2.0 * rmin))
    half = (arc(alpha * rmin, k), arc((math.pi / 2.0 + alpha) * rmin, -k))
    return _symmetric_turn('classic-omega', half, ('P0', 'P1', 'H'), speed,
                           TurnInfo(alpha=alpha, rmin=float(rmin)), side)
