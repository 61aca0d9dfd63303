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
Checks for numbers that cross the core's boundary.

Every public constructor and planner in the core validates its inputs with
these helpers, so that a bad value is refused with a message saying what was
wrong and what is allowed, instead of propagating NaN into a turn.
"""

import math
import numbers


def require_finite(name: str, value) -> float:
    """Return ``value`` as a float, or raise ValueError if it is not a finite real."""
    if type(value) is float and math.isfinite(value):
        return value  # the common case, without the slow ABC check below
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f'{name} must be a finite real number, got {value!r}')
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f'{name} must be finite, got {value!r}')
    return value


def require_positive(name: str, value) -> float:
    """Return ``value`` as a float, or raise ValueError unless it is finite and > 0."""
    value = require_finite(name, value)
    if value <= 0.0:
        raise ValueError(f'{name} must be > 0, got {value!r}')
    return value


def require_non_negative(name: str, value) -> float:
    """Return ``value`` as a float, or raise ValueError unless it is finite and >= 0."""
    value = require_finite(name, value)
    if value < 0.0:
        raise ValueError(f'{name} must be >= 0, got {value!r}')
    return value


def require_choice(name: str, value, choices):
    """Return ``value`` if it is one of ``choices``, else raise ValueError naming them."""
    if value not in choices:
        allowed = ', '.join(repr(c) for c in choices)
        raise ValueError(f'{name} must be one of {allowed}, got {value!r}')
    return value


def require_within(name: str, value, low: float, high: float, unit: str = '') -> float:
    """Return ``value`` as a float, or raise ValueError unless low <= value <= high."""
    value = require_finite(name, value)
    if not low <= value <= high:
        unit = f' {unit}' if unit else ''
        raise ValueError(f'{name} must be within [{low:g}, {high:g}]{unit}, got {value!r}{unit}')
    return value
