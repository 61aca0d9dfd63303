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
Placing a turn in the world: pass-end poses and the rigid transform.

A turn is planned in its own frame (P0 at the origin, heading 0); the pass-end
pose (x, y, yaw) in a fixed frame such as ``map`` or ``odom`` (REP-105) maps it
there by a rotation about z and a translation.  Orientation inputs arrive as
quaternions, converted by the rotation matrix's closed form (held to scipy's
``Rotation`` by the tests); a pose that is not level (roll or pitch beyond a
tolerance) is refused, because the planar turn would then be wrong on the
ground.

Headings inside a turn are continuous and never wrapped (``turn``); where an
angle is compared with another (a heading error, a yaw to report) it is
wrapped by ``wrap_angle`` to one range, (-pi, pi], that of atan2.
"""

from dataclasses import dataclass
import math

import numpy as np

from headland_turns.core.validation import require_finite, require_non_negative

#: Default largest roll or pitch of a pass-end pose that still counts as level.
LEVEL_TOLERANCE = math.radians(10.0)
#: One turn, rad: exactly twice the float pi, so that whole turns of it add
#: and subtract without rounding.
FULL_TURN = 2.0 * math.pi


def wrap_angle(angle):
    """
    Return ``angle`` wrapped to (-pi, pi], rad: the range of atan2.

    The result differs from ``angle`` by a whole number of turns (of the float
    2 pi) and is exact: wrapping adds no rounding error, so a heading error
    near 0 keeps every digit.  Half a turn is pi, never -pi, so that it has one
    value.  A number in gives a float out; an array in gives an array of the
    same values out.  Raises ValueError for a NaN or infinite angle.
    """
    if isinstance(angle, (int, float)):
        # The scalar path without numpy: control loops wrap one angle a tick.
        if not math.isfinite(angle):
            raise ValueError(f'an angle to wrap must be finite, got {angle!r}')
        wrapped = math.remainder(angle, FULL_TURN)
        return math.pi if wrapped == -math.pi else wrapped
    angle = np.asarray(angle, dtype=float)
    if not np.isfinite(angle).all():
        raise ValueError(f'angles to wrap must be finite, got {angle!r}')
    # fmod is exact and keeps the sign, leaving (-2 pi, 2 pi); one more turn
    # either way is then exact too (Sterbenz), so this is math.remainder's
    # value elementwise.
    wrapped = np.fmod(angle, FULL_TURN)
    wrapped = np.where(wrapped > math.pi, wrapped - FULL_TURN, wrapped)
    return np.where(wrapped <= -math.pi, wrapped + FULL_TURN, wrapped)


@dataclass(frozen=True)
class Pose2D:
    """A planar pose: position (m) and yaw (rad, counter-clockwise from +x)."""

    x: float = 0.0
    y: float = 0.0
    yaw: float = 0.0

    def __post_init__(self):
        for name in ('x', 'y', 'yaw'):
            object.__setattr__(self, name, require_finite(f'pose {name}', getattr(self, name)))

    def apply(self, x, y, heading):
        """Map turn-frame points and headings into this pose's frame."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        x = np.asarray(x, dtype=float)
        y = np.asarray(y, dtype=float)
        return (self.x + c * x - s * y, self.y + s * x + c * y,
                np.asarray(heading, dtype=float) + self.yaw)

    def to_local(self, x, y, heading):
        """Map points and headings of this pose's frame into the turn frame (inverse of apply)."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        dx = np.asarray(x, dtype=float) - self.x
        dy = np.asarray(y, dtype=float) - self.y
        return c * dx + s * dy, -s * dx + c * dy, np.asarray(heading, dtype=float) - self.yaw


def yaw_from_quaternion(qx, qy, qz, qw, level_tolerance: float = LEVEL_TOLERANCE) -> float:
    """
    Yaw (rad) of a quaternion, refusing bad or tilted orientations.

    A zero or non-finite quaternion raises ValueError; a non-unit one is
    normalised.  If the pose's roll or pitch exceeds ``level_tolerance`` (rad)
    the turn could not be driven as planned on level ground, so that raises too.
    """
    q = [require_finite(f'quaternion {n}', v) for n, v in zip('xyzw', (qx, qy, qz, qw))]
    require_non_negative('level tolerance', level_tolerance)
    # Scaled by its largest component first, so that one near the float
    # range still normalises.
    scale = max(abs(c) for c in q)
    unit = [c / scale for c in q] if scale > 0.0 else q
    length = math.hypot(*unit)
    norm = scale * length
    if norm < 1e-9:
        raise ValueError(f'orientation quaternion has norm {norm:.3g}; it must be non-zero '
                         '(a unit quaternion, or one that can be normalised)')
    # The rotation matrix's first and third columns (the body x and z axes
    # in the world) of the normalised quaternion.  Written out, not scipy's
    # Rotation: this runs for every pass end before its path is published
    # and for every odometry message, and building a Rotation costs 0.3 ms;
    # test_frames holds it to scipy's.
    x, y, z, w = (c / length for c in unit)
    # Tilt of the body z axis from world z: roll and pitch combined, with no
    # gimbal ambiguity.
    body_z_up = 1.0 - 2.0 * (x * x + y * y)
    tilt = math.acos(max(-1.0, min(1.0, body_z_up)))
    if tilt > level_tolerance:
        raise ValueError(f'pass-end pose is tilted {math.degrees(tilt):.2f} deg from level; '
                         f'at most {math.degrees(level_tolerance):.2f} deg of roll/pitch '
                         'is allowed')
    return math.atan2(2.0 * (x * y + w * z), 1.0 - 2.0 * (y * y + z * z))
