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

"""Angles in the world frame: the one wrapping convention, (-pi, pi], exact; a quaternion's yaw."""

from fractions import Fraction
import math

from hypothesis import given, settings, strategies as st
import numpy as np
import pytest

from headland_turns.core.frames import FULL_TURN, wrap_angle, yaw_from_quaternion

ANGLES = st.floats(allow_nan=False, allow_infinity=False)
#: Angles a machine meets: a few turns either way, and the neighbours of +-pi.
NEAR = st.one_of(st.floats(-20.0, 20.0),
                 st.sampled_from([math.pi, -math.pi, math.nextafter(math.pi, 4.0),
                                  math.nextafter(-math.pi, -4.0), 3 * math.pi, -3 * math.pi]))


def _whole_turns(angle, wrapped):
    """Return how many turns of the float 2 pi lie between the two, exactly."""
    return (Fraction(angle) - Fraction(wrapped)) / Fraction(FULL_TURN)


@settings(max_examples=300, deadline=None)
@given(angle=st.one_of(ANGLES, NEAR))
def test_wrapped_angle_is_in_range_and_whole_turns_away_exactly(angle):
    wrapped = wrap_angle(angle)
    assert type(wrapped) is float
    assert -math.pi < wrapped <= math.pi
    # Exact: the difference is a whole number of turns with no rounding at all.
    assert _whole_turns(angle, wrapped).denominator == 1


@settings(max_examples=100, deadline=None)
@given(angles=st.lists(st.one_of(ANGLES, NEAR), min_size=1, max_size=40))
def test_array_path_gives_the_scalar_values_bit_for_bit(angles):
    wrapped = wrap_angle(np.array(angles))
    assert isinstance(wrapped, np.ndarray) and wrapped.shape == (len(angles),)
    assert wrapped.tolist() == [wrap_angle(a) for a in angles]


@settings(max_examples=100, deadline=None)
@given(angle=NEAR)
def test_wrapping_twice_changes_nothing(angle):
    assert wrap_angle(wrap_angle(angle)) == wrap_angle(angle)


def test_half_a_turn_is_pi_from_either_side():
    assert wrap_angle(math.pi) == math.pi
    assert wrap_angle(-math.pi) == math.pi
    assert wrap_angle(np.array([-math.pi, math.pi])).tolist() == [math.pi, math.pi]
    assert wrap_angle(FULL_TURN) == 0.0 and wrap_angle(-FULL_TURN) == 0.0
    assert wrap_angle(4) == 4.0 - FULL_TURN and type(wrap_angle(4)) is float
    assert wrap_angle(np.zeros((2, 3))).shape == (2, 3)


@pytest.mark.parametrize('bad', [math.nan, math.inf, -math.inf, np.array([0.0, math.nan]),
                                 np.array([math.inf])])
def test_a_non_finite_angle_is_refused(bad):
    with pytest.raises(ValueError, match='finite'):
        wrap_angle(bad)


QUATERNION = st.tuples(*[st.floats(-1.0, 1.0) for _ in range(4)]).filter(
    lambda q: math.hypot(*q) > 1e-3)


@settings(max_examples=400, deadline=None)
@given(q=QUATERNION, scale=st.sampled_from([1e-6, 1.0, 3.0, 1e300]))
def test_yaw_and_tilt_of_a_quaternion_agree_with_scipy(q, scale):
    """The closed form gives scipy Rotation's yaw, and refuses exactly the tilted ones."""
    from scipy.spatial.transform import Rotation
    rot = Rotation.from_quat(q)
    tilt = math.acos(float(np.clip(rot.apply([0.0, 0.0, 1.0])[2], -1.0, 1.0)))
    tolerance = math.radians(10.0)
    if abs(tilt - tolerance) < 1e-9:
        return    # on the line: either answer is right
    scaled = [c * scale for c in q]
    if tilt > tolerance:
        with pytest.raises(ValueError, match='tilted'):
            yaw_from_quaternion(*scaled, tolerance)
        return
    body_x = rot.apply([1.0, 0.0, 0.0])
    expected = math.atan2(body_x[1], body_x[0])
    yaw = yaw_from_quaternion(*scaled, tolerance)
    assert abs(float(wrap_angle(yaw - expected))) < 1e-12


@pytest.mark.parametrize('q, reason', [
    ((0.0, 0.0, 0.0, 0.0), 'norm'),
    ((1e-12, 0.0, 0.0, 0.0), 'norm'),
    ((0.0, 0.0, math.nan, 1.0), 'quaternion z must be finite'),
    ((0.0, 0.0, 0.0, math.inf), 'quaternion w must be finite'),
    ((math.sin(0.1), 0.0, 0.0, math.cos(0.1)), 'tilted 11.46 deg'),
])
def test_a_bad_quaternion_is_refused_with_the_reason(q, reason):
    with pytest.raises(ValueError, match=reason):
        yaw_from_quaternion(*q)
