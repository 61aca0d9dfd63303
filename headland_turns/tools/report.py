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
Summaries of a planned turn for people and programs (CLI, turn_status).

The machine-readable summary (``summary``) is documented in the README.  It
keeps SI units and radians, and adds degrees only where a person reads an angle
(theta, wheel angles and rates).
"""

import math

import numpy as np

from headland_turns.core.analysis import peaks
from headland_turns.core.steering import WHEELS, Vehicle
from headland_turns.core.turn import Turn

#: Columns of the CSV profile, in order (SI units, radians).
CSV_COLUMNS = ('t', 's', 'x', 'y', 'heading', 'kappa', 'dkappa_ds', 'vx', 'vy', 'ax', 'ay',
               'jx', 'jy') + tuple(f'delta_{w}' for w in WHEELS) + tuple(
                   f'rate_{w}' for w in WHEELS)


def summary(turn: Turn, vehicle: Vehicle, inputs: dict) -> dict:
    """Summarise ``turn`` driven by ``vehicle`` as the JSON document of the README."""
    pk = peaks(turn, vehicle)
    out = {
        'turn': turn.kind,
        'inputs': inputs,
        'length': turn.length,
        'duration': turn.duration,
        'headland_depth': turn.headland_depth,
        'end_pose': list(turn.end_pose),
        'points': {name: list(turn.point(name)) for name in
                   sorted(turn.points, key=turn.points.__getitem__)},
        'peaks': {
            'kappa': pk['kappa'],
            'dkappa_ds': pk['dkappa_ds'],
            'dkappa_dt': pk['dkappa_dt'],
            'acceleration': pk['acceleration'],
            'jerk': pk['jerk'],
            'wheels': {w: {'angle_deg': math.degrees(v['angle']),
                           'rate_deg_s': math.degrees(v['rate'])}
                       for w, v in pk['wheels'].items()},
        },
    }
    info = turn.info
    if info.l3 is not None:
        out['l3'] = info.l3
    if info.theta is not None:
        out['theta_rad'] = info.theta
        out['theta_deg'] = math.degrees(info.theta)
    return out


def profile_table(prof, pose=None) -> np.ndarray:
    """
    Tabulate the CSV profile as an array, columns as in CSV_COLUMNS.

    With a pass-end ``pose`` (frames.Pose2D) positions, headings and vectors
    are given in the world frame instead of the turn frame.
    """
    smp, kin = prof.samples, prof.kinematics
    x, y, heading = smp.x, smp.y, smp.heading
    vectors = [(kin.vx, kin.vy), (kin.ax, kin.ay), (kin.jx, kin.jy)]
    if pose is not None:
        x, y, heading = pose.apply(x, y, heading)
        c, s = math.cos(pose.yaw), math.sin(pose.yaw)
        vectors = [(c * a - s * b, s * a + c * b) for a, b in vectors]
    cols = [smp.t, smp.s, x, y, heading, smp.kappa, smp.dkappa_ds]
    for a, b in vectors:
        cols += [a, b]
    return np.column_stack(cols + [prof.angles, prof.rates])


def format_summary(data: dict) -> str:
    """Format a readable multi-line summary for the terminal (degrees for angles)."""
    lines = [f"{data['turn']} turn: length {data['length']:.3f} m, "
             f"duration {data['duration']:.3f} s, headland depth {data['headland_depth']:.3f} m"]
    if 'l3' in data:
        lines.append(f"  L3 = {data['l3']:.3f} m")
    if 'theta_deg' in data:
        lines.append(f"  theta = {data['theta_deg']:.3f} deg ({data['theta_rad']:.6f} rad)")
    x, y, h = data['end_pose']
    lines.append(f"  end pose: x {x:.6f} m, y {y:.6f} m, heading {math.degrees(h):.4f} deg")
    lines.append('  points (x m, y m, heading deg):')
    for name, (px, py, ph) in data['points'].items():
        lines.append(f'    {name:<4} {px:9.4f} {py:9.4f} {math.degrees(ph):9.3f}')
    pk = data['peaks']
    lines.append(f"  peaks: kappa {pk['kappa']:.4f} 1/m, dkappa/dt {pk['dkappa_dt']:.4f} 1/(m s), "
                 f"jerk {pk['jerk']:.4f} m/s^3")
    for wheel, v in pk['wheels'].items():
        lines.append(f"    {wheel}: angle {v['angle_deg']:7.3f} deg, "
                     f"rate {v['rate_deg_s']:7.3f} deg/s")
    return '\n'.join(lines)
