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
Headless figures of a turn, as a reader of the paper would compare them.

One PNG with the path (Figures 3, 4), curvature and heading over time
(Figures 6, 9), x, y, velocity, acceleration and jerk over time (Figures 7,
10), and the wheel steering angles of models I and II (Figures 8, 11).
Degrees appear here because people read them.
"""

import matplotlib

matplotlib.use('Agg')

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from headland_turns.core.analysis import profiles  # noqa: E402
from headland_turns.core.steering import Vehicle, WHEELS  # noqa: E402


def plot_turn(turn, vehicle: Vehicle, path: str, dt: float = 0.01, title: str = ''):
    """Write the figure sheet of ``turn`` to ``path`` (PNG)."""
    smp = turn.sample(dt)
    prof = profiles(turn, vehicle, smp)
    # The other model on the same axles; its LTR is its own (0 for model I).
    other = Vehicle('I' if vehicle.model == 'II' else 'II', vehicle.ltf, None,
                    vehicle.btf, vehicle.btr)
    by_model = {vehicle.model: prof.angles, other.model: profiles(turn, other, smp).angles}
    kin, t = prof.kinematics, smp.t
    fig, axes = plt.subplots(4, 2, figsize=(12, 14), constrained_layout=True)
    fig.suptitle(title or f'{turn.kind} turn, {turn.length:.2f} m in {turn.duration:.2f} s')

    ax = axes[0, 0]
    ax.plot(smp.x, smp.y, 'k-')
    for name in turn.points:
        px, py, _ = turn.point(name)
        ax.plot(px, py, 'o', color='tab:red', ms=4)
        ax.annotate(name, (px, py), textcoords='offset points', xytext=(4, 4), fontsize=8)
    ax.axvline(0.0, color='tab:green', lw=0.8, ls='--', label='pass-end line')
    ax.set(aspect='equal', xlabel='x [m]', ylabel='y [m]', title='path')
    ax.legend(fontsize=8)

    _twin(axes[0, 1], t, smp.kappa, 'curvature [1/m]', np.degrees(smp.heading),
          'heading [deg]', 'curvature and heading')
    _pair(axes[1, 0], t, smp.x, smp.y, 'x', 'y', 'displacement [m]')
    _pair(axes[1, 1], t, kin.vx, kin.vy, 'vx', 'vy', 'velocity [m/s]')
    _pair(axes[2, 0], t, kin.ax, kin.ay, 'ax', 'ay', 'acceleration [m/s^2]')
    _pair(axes[2, 1], t, kin.jx, kin.jy, 'jx', 'jy', 'jerk [m/s^3]')
    for ax, model in zip(axes[3], ('I', 'II')):
        for i, wheel in enumerate(WHEELS):
            ax.plot(t, np.degrees(by_model[model][:, i]), label=wheel)
        ax.set(xlabel='t [s]', ylabel='wheel angle [deg]', title=f'model {model}')
        ax.legend(fontsize=8)
        ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def _pair(ax, t, a, b, la, lb, ylabel):
    ax.plot(t, a, label=la)
    ax.plot(t, b, label=lb)
    ax.set(xlabel='t [s]', ylabel=ylabel)
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)


def _twin(ax, t, a, la, b, lb, title):
    ax.plot(t, a, color='tab:blue')
    ax.set(xlabel='t [s]', ylabel=la, title=title)
    ax.grid(True, alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(t, b, color='tab:orange')
    ax2.set_ylabel(lb)
