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

"""Velocity, acceleration and jerk derived analytically (section 2.3)."""

import numpy as np
import pytest

from headland_turns.core.kinematics import kinematics
from headland_turns.core.plan import plan_turn, TurnRequest
from paper import RMIN, SPEED


@pytest.mark.parametrize('kind, w', [('u', 16.0), ('omega', 2.0)])
def test_analytic_profiles_match_differentiated_positions(kind, w):
    turn = plan_turn(TurnRequest(kind, w, RMIN, SPEED, 'left'))
    t = np.linspace(0.05, turn.duration - 0.05, 400)
    # Away from joints, where the fourth derivative of x may jump.
    joint_t = turn.joints / SPEED
    t = t[np.min(np.abs(t[:, None] - joint_t[None, :]), axis=1) > 0.01]
    h = 1e-3
    at = turn.at_t
    smp = at(t)
    kin = kinematics(smp.heading, smp.kappa, smp.dkappa_ds, SPEED)
    p = [at(t + d) for d in (-2 * h, -h, h, 2 * h)]
    vx = (p[2].x - p[1].x) / (2 * h)
    ax = (p[2].x - 2 * smp.x + p[1].x) / h ** 2
    jx = (p[3].x - 2 * p[2].x + 2 * p[1].x - p[0].x) / (2 * h ** 3)
    assert kin.vx == pytest.approx(vx, abs=1e-6)
    assert kin.ax == pytest.approx(ax, abs=1e-5)
    assert kin.jx == pytest.approx(jx, abs=1e-4)


def test_acceleration_is_normal_and_v2_kappa():
    turn = plan_turn(TurnRequest('omega', 2.0, RMIN, SPEED, 'right'))
    smp = turn.sample(0.05)
    kin = kinematics(smp.heading, smp.kappa, smp.dkappa_ds, SPEED)
    assert kin.acceleration_magnitude == pytest.approx(SPEED ** 2 * np.abs(smp.kappa), abs=1e-12)
    assert kin.vx * kin.ax + kin.vy * kin.ay == pytest.approx(0.0, abs=1e-12)
    expected = SPEED ** 3 * np.hypot(smp.dkappa_ds, smp.kappa ** 2)
    assert kin.jerk_magnitude == pytest.approx(expected, abs=1e-12)
