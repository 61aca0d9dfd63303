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

"""The paper's published numbers (section 3), to the digits it prints."""

import math

import pytest

from headland_turns.core import width
from headland_turns.core.manoeuvres import OMEGA_THETA_MAX
from paper import RMIN, SPEED


def test_u_turn_l3_for_16_m():
    assert round(width.u_turn_l3(16.0, RMIN), 3) == 2.033


def test_u_turn_y_p2_is_1_8359749799_rmin():
    assert width.u_turn_y_p2(RMIN) / RMIN == pytest.approx(1.8359749799, abs=1e-10)


def test_algorithm1_coarse_search():
    res = width.algorithm1(math.radians(9.0), math.radians(1.0), RMIN, SPEED, 2.0)
    assert res.iterations == 7
    assert round(res.theta_deg, 3) == 16.0
    assert round(res.width, 3) == 1.803


def test_algorithm1_fine_search():
    res = width.algorithm1(math.radians(15.5), math.radians(0.025), RMIN, SPEED, 2.0)
    assert res.iterations == 6
    assert round(res.theta_deg, 3) == 15.650
    assert round(res.width, 3) == 1.999


def test_root_finder_agrees_with_algorithm1_within_its_step():
    theta = width.omega_theta(2.0, RMIN)
    fine = width.algorithm1(math.radians(15.5), math.radians(0.025), RMIN, SPEED, 2.0)
    assert fine.theta - math.radians(0.025) < theta <= fine.theta
    assert width.omega_width(theta, RMIN) == pytest.approx(2.0, abs=1e-12)


def test_omega_width_reaches_zero_at_18_9678_deg_whatever_rmin():
    for rmin in (1.0, RMIN, 12.0):
        assert abs(width.omega_width(OMEGA_THETA_MAX, rmin)) < 1e-12 * rmin
    assert round(math.degrees(OMEGA_THETA_MAX), 4) == 18.9678
