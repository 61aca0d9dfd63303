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
The exact Dubins yardstick: the shortest forward path with |kappa| <= 1/R between two poses.

The six words LSL, RSR, LSR, RSL, RLR, LRL in closed form (Dubins 1957; the
formulas of Shkel and Lumelsky 2001), each checked by driving its three
pieces exactly (``analysis.drive_word``): a word counts only if it really ends on the goal.
For the tests and the benchmark of the pose-to-pose planner.
"""

import math

# Driving the pieces exactly is the check, shared with the core's yardstick;
# the words' formulas below are this module's own transcription.
from headland_turns.core.analysis import drive_word as drive

TWO_PI = 2.0 * math.pi


def _mod(a):
    return a % TWO_PI


def _words(d, a, b):
    """Yield (word, t, p, q) in units of R for normalised distance d and angles a, b."""
    sa, sb, ca, cb, cab = math.sin(a), math.sin(b), math.cos(a), math.cos(b), math.cos(a - b)
    p2 = 2 + d * d - 2 * cab + 2 * d * (sa - sb)
    if p2 >= 0:
        tmp = math.atan2(cb - ca, d + sa - sb)
        yield 'LSL', _mod(-a + tmp), math.sqrt(p2), _mod(b - tmp)
    p2 = 2 + d * d - 2 * cab + 2 * d * (sb - sa)
    if p2 >= 0:
        tmp = math.atan2(ca - cb, d - sa + sb)
        yield 'RSR', _mod(a - tmp), math.sqrt(p2), _mod(-b + tmp)
    p2 = -2 + d * d + 2 * cab + 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
        yield 'LSR', _mod(-a + tmp), p, _mod(-_mod(b) + tmp)
    p2 = d * d - 2 + 2 * cab - 2 * d * (sa + sb)
    if p2 >= 0:
        p = math.sqrt(p2)
        tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
        yield 'RSL', _mod(a - tmp), p, _mod(b - tmp)
    c = (6 - d * d + 2 * cab + 2 * d * (sa - sb)) / 8
    if abs(c) <= 1:
        p = _mod(TWO_PI - math.acos(c))
        t = _mod(a - math.atan2(ca - cb, d - sa + sb) + p / 2)
        yield 'RLR', t, p, _mod(a - b - t + p)
    c = (6 - d * d + 2 * cab + 2 * d * (sb - sa)) / 8
    if abs(c) <= 1:
        p = _mod(TWO_PI - math.acos(c))
        t = _mod(-a - math.atan2(ca - cb, d + sa - sb) + p / 2)
        yield 'LRL', t, p, _mod(_mod(b) - a - t + p)


def dubins_length(x, y, yaw, r):
    """Return (length, word) of the shortest forward path to (x, y, yaw) within radius r."""
    d = math.hypot(x, y) / r
    th = math.atan2(y, x) if d > 0 else 0.0
    a, b = _mod(-th), _mod(yaw - th)
    best = (math.inf, '')
    for word, t, p, q in _words(d, a, b):
        pieces = (t * r, p * r, q * r)
        ex, ey, eh = drive(word, pieces, r)
        if (math.hypot(ex - x, ey - y) > 1e-6 * max(1.0, r)
                or abs(math.remainder(eh - yaw, TWO_PI)) > 1e-6):
            continue  # the formula's branch does not reach this goal
        best = min(best, (sum(pieces), word))
    return best
