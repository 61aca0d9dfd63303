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
(theta, wheel angles and rates).  It is strict JSON: a figure that is infinite
(the steering rate, dkappa/dt and jerk of a turn whose curvature jumps) is
``null``, and ``jumps`` lists every jump (``analysis.curvature_jumps``): where,
between which curvatures and by how much each wheel's angle steps.
"""

import math

import numpy as np

from headland_turns.core.analysis import curvature_jumps, peaks
from headland_turns.core.steering import WHEELS, Vehicle
from headland_turns.core.turn import Turn

#: Columns of the CSV profile, in order (SI units, radians).
CSV_COLUMNS = ('t', 's', 'x', 'y', 'heading', 'kappa', 'dkappa_ds', 'vx', 'vy', 'ax', 'ay',
               'jx', 'jy') + tuple(f'delta_{w}' for w in WHEELS) + tuple(
                   f'rate_{w}' for w in WHEELS)


def finite_or_none(value: float):
    """Return ``value``, or None (JSON null) where it is infinite or NaN."""
    return value if math.isfinite(value) else None


def summary(turn: Turn, vehicle: Vehicle, inputs: dict) -> dict:
    """Summarise ``turn`` driven by ``vehicle`` as the JSON document of the README."""
    pk = peaks(turn, vehicle)
    jumps = curvature_jumps(turn, vehicle)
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
            'dkappa_ds': finite_or_none(pk['dkappa_ds']),
            'dkappa_dt': finite_or_none(pk['dkappa_dt']),
            'acceleration': pk['acceleration'],
            'jerk': finite_or_none(pk['jerk']),
            'curvature_jump': pk['curvature_jump'],
            'wheels': {w: {'angle_deg': math.degrees(v['angle']),
                           'rate_deg_s': finite_or_none(math.degrees(v['rate']))}
                       for w, v in pk['wheels'].items()},
        },
        'jumps': [{'s': j.s, 't': j.t, 'kappa_before': j.kappa_before,
                   'kappa_after': j.kappa_after,
                   'wheel_steps_deg': {w: math.degrees(d) for w, d in zip(WHEELS, j.wheel_steps)}}
                  for j in jumps],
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
    jump = f"infinite (curvature jumps by {pk['curvature_jump']:.4f} 1/m)"
    lines.append(f"  peaks: kappa {pk['kappa']:.4f} 1/m, dkappa/dt "
                 f"{_figure(pk['dkappa_dt'], '1/(m s)', jump)}, "
                 f"jerk {_figure(pk['jerk'], 'm/s^3', 'infinite')}")
    for wheel, v in pk['wheels'].items():
        step = max((abs(j['wheel_steps_deg'][wheel]) for j in data['jumps']), default=0.0)
        rate = _figure(v['rate_deg_s'], 'deg/s', f'infinite (steps by {step:.3f} deg)', '7.3f')
        lines.append(f"    {wheel}: angle {v['angle_deg']:7.3f} deg, rate {rate}")
    if data['jumps']:
        lines.append('  curvature jumps (each needs an infinite steering rate: '
                     'the machine would have to stop and steer):')
    for j in data['jumps']:
        steps = ', '.join(f'{w} {d:+.3f}' for w, d in j['wheel_steps_deg'].items())
        lines.append(f"    s {j['s']:.3f} m, t {j['t']:.3f} s: kappa {j['kappa_before']:.4f} -> "
                     f"{j['kappa_after']:.4f} 1/m; wheel angles step {steps} deg")
    return '\n'.join(lines)


def _figure(value, unit: str, if_none: str, fmt: str = '.4f') -> str:
    """Format a peak for the terminal: ``if_none`` where it is infinite (null)."""
    return if_none if value is None else f'{value:{fmt}} {unit}'
