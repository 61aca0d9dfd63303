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
The whole-field pipeline in one call: a WGS84 field to the passes and turns that work it.

``plan_field`` chains the steps, each its own module: ``geodesy`` (the
GeoJSON outline, WGS84, into the local ENU frame), ``swaths`` (swaths
parallel to the AB line, W apart, clipped to the headland-shrunk boundary)
and ``passes`` (their order, and each turn's pass end and next-pass start).
The field simulator drives the result and the field demo draws it: both call
this with the same inputs, so they agree on every swath.
"""

from dataclasses import dataclass
import json
import pathlib

from headland_turns.core.geodesy import field_from_geojson, LocalField
from headland_turns.core.passes import order_passes, turn_goals
from headland_turns.core.swaths import plan_swaths, SwathPlan


@dataclass(frozen=True)
class FieldPlan:
    """A field, its swaths, the passes worked (in order) and the turns between them."""

    field: LocalField
    swaths: SwathPlan
    passes: tuple
    goals: tuple


def parse_ab(text: str) -> tuple | None:
    """
    Return the AB line of 'xa,ya,xb,yb' (m, the local frame), or None for ''.

    ValueError unless it is four finite numbers.
    """
    text = str(text).strip()
    if not text:
        return None
    try:
        xa, ya, xb, yb = (float(v) for v in text.replace(' ', ',').split(',') if v)
    except ValueError:
        raise ValueError(f"the AB line is 'xa,ya,xb,yb' in metres (the field's local frame), "
                         f'got {text!r}') from None
    return (xa, ya), (xb, yb)


def plan_field(obj, width: float, headland: float, ab: tuple | None = None,
               first: int = 0, count: int | None = None) -> FieldPlan:
    """
    Return the plan of a parsed WGS84 GeoJSON field (see ``geodesy.field_from_geojson``).

    ``width`` is the working width and ``headland`` the headland width, m;
    ``ab`` the AB line in the local frame (default the longest edge);
    ``first`` and ``count`` the swaths worked (default all).  ValueError
    from the step that refuses its input.
    """
    local = field_from_geojson(obj)
    swaths = plan_swaths(local.polygon, width, headland, ab)
    passes = order_passes(swaths, first, count)
    return FieldPlan(local, swaths, passes, turn_goals(passes))


def read_field_file(path) -> dict:
    """Return a GeoJSON file's parsed content; ValueError if it cannot be read as JSON."""
    path = pathlib.Path(path)
    try:
        return json.loads(path.read_text(encoding='utf-8'))
    except OSError as exc:
        raise ValueError(f'cannot read the field file {str(path)!r}: {exc.strerror}') from None
    except json.JSONDecodeError as exc:
        raise ValueError(f'the field file {str(path)!r} is not JSON: {exc}') from None
