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

"""Wheel steering angles and rates of models I and II (eqs. 15-18)."""

import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core.steering import (
    max_rate_per_curvature_rate, steered_wheel_columns, steered_wheels_at, Vehicle,
    wheel_angles, wheel_rates)
from paper import RMIN, VEHICLE_I, VEHICLE_II


def test_left_turn_angles_follow_eqs_15_to_18_with_restored_signs():
    R = RMIN
    a = wheel_angles(VEHICLE_II, 1.0 / R)[0]
    assert a[0] == pytest.approx(math.atan(0.65 / (R - 1.65 / 2)))
    assert a[1] == pytest.approx(math.atan(0.65 / (R + 1.65 / 2)))
    assert a[2] == pytest.approx(-math.atan(0.8 / (R - 0.8 / 2)))
    assert a[3] == pytest.approx(-math.atan(0.8 / (R + 0.8 / 2)))
    # The inner (left) front wheel steers more, and both steer left.
    assert a[0] > a[1] > 0.0
    # The rear wheels counter-steer.
    assert a[2] < a[3] < 0.0


def test_model_i_steers_the_front_axle_only():
    a = wheel_angles(VEHICLE_I, np.array([0.1, -0.2]))
    assert np.all(a[:, 2:] == 0.0)
    assert np.all(a[:, :2] == wheel_angles(VEHICLE_II, np.array([0.1, -0.2]))[:, :2])
    assert VEHICLE_I.steered_wheels == ('fl', 'fr')


def test_steered_wheel_columns_are_the_steered_wheels_in_their_order():
    kappa, dk_dt = np.array([0.1, -0.2]), np.array([0.3, 0.05])
    for vehicle, columns in ((VEHICLE_I, [0, 1]), (VEHICLE_II, [0, 1, 2, 3])):
        angles, rates = steered_wheel_columns(vehicle, kappa, dk_dt)
        assert np.array_equal(angles, wheel_angles(vehicle, kappa)[:, columns])
        assert np.array_equal(rates, wheel_rates(vehicle, kappa, dk_dt)[:, columns])


def test_straight_gives_zero_angles_exactly():
    assert np.all(wheel_angles(VEHICLE_II, 0.0) == 0.0)


def test_rates_are_the_chain_rule_of_the_angles():
    kappa = np.linspace(-0.3, 0.3, 41)
    dk_dt = 0.7
    h = 1e-7
    numeric = (wheel_angles(VEHICLE_II, kappa + h) - wheel_angles(VEHICLE_II, kappa - h)) / (2 * h)
    assert wheel_rates(VEHICLE_II, kappa, dk_dt) == pytest.approx(numeric * dk_dt, abs=1e-7)


def test_max_slope_bounds_every_wheel_rate():
    kmax = 1.0 / RMIN
    bound = max_rate_per_curvature_rate(VEHICLE_II, kmax)
    kappa = np.linspace(-kmax, kmax, 10001)
    slopes = np.abs(wheel_rates(VEHICLE_II, kappa, 1.0))
    assert slopes.max() <= bound + 1e-12
    assert slopes.max() == pytest.approx(bound, rel=1e-6)


@pytest.mark.parametrize('kwargs, message', [
    (dict(model='III'), 'steering model'),
    (dict(ltf=0.0), 'LTF'),
    (dict(btr=float('nan')), 'BTR'),
    (dict(ltr=-1.0), 'LTR'),
    (dict(ltr=0.0), 'LTR'),
    (dict(model='I', ltr=0.8), 'LTR must be 0 m for model I'),
])
def test_vehicle_refuses_bad_geometry(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Vehicle(**kwargs)


def test_model_i_has_its_reference_point_on_the_rear_axle():
    assert Vehicle('I').ltr == 0.0 and Vehicle('I', 2.6, 0.0).ltr == 0.0
    assert Vehicle('II').ltr == 0.8


def test_turn_tighter_than_half_the_track_is_refused():
    with pytest.raises(ValueError, match='half the steered track'):
        VEHICLE_II.check_curvature(1.0 / 0.8)


@settings(max_examples=60, deadline=None)
@given(kappa=st.floats(-0.5, 0.5), rate=st.floats(-2.0, 2.0), model=st.sampled_from(['I', 'II']))
def test_one_sample_in_floats_is_the_array_form(kappa, rate, model):
    vehicle = Vehicle(model)
    angles, rates = steered_wheel_columns(vehicle, [kappa], [rate])
    one = steered_wheels_at(vehicle, kappa, rate)
    np.testing.assert_allclose(one[0], angles[0], rtol=1e-15, atol=1e-300)
    np.testing.assert_allclose(one[1], rates[0], rtol=1e-14, atol=1e-300)
