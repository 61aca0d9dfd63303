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

"""The turn_path serialized by hand is the Path rclpy would serialize."""

import math

from hypothesis import given, settings, strategies as st
from nav_msgs.msg import Path
import pytest
import rclpy.time
from rclpy.serialization import deserialize_message, serialize_message
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from headland_turns.core.frames import Pose2D
from headland_turns.core.plan import plan_turn, TurnRequest
from headland_turns.ros import messages

pytestmark = pytest.mark.ros

TURNS = [plan_turn(TurnRequest(kind, w, 3.25, 2.0, side)) for kind, w, side in (
    ('auto', 16.0, 'left'), ('omega', 2.0, 'right'), ('classic-u', 9.0, 'left'))]


@settings(max_examples=25, deadline=None)
@given(turn=st.sampled_from(TURNS), frame=st.text(max_size=12).filter(lambda s: '\0' not in s),
       sec=st.integers(0, 2**31 - 1), nanosec=st.integers(0, 10**9 - 1),
       x=st.floats(-1e4, 1e4), y=st.floats(-1e4, 1e4), yaw=st.floats(-math.pi, math.pi),
       spacing=st.sampled_from([0.05, 0.1, 0.37, 5.0]))
def test_path_cdr_is_the_path_message_serialized(turn, frame, sec, nanosec, x, y, yaw, spacing):
    header = Header(frame_id=frame)
    header.stamp.sec, header.stamp.nanosec = sec, nanosec
    pass_end = Pose2D(x, y, yaw)
    expected = messages.path_message(turn, pass_end, header, spacing)
    raw = messages.path_cdr(turn, pass_end, header, spacing)
    # Byte for byte except the padding, which rmw leaves uninitialised.
    assert len(raw) == len(serialize_message(expected))
    assert deserialize_message(raw, Path) == expected


@settings(max_examples=10, deadline=None)
@given(turn=st.sampled_from(TURNS), frame=st.text(max_size=12).filter(lambda s: '\0' not in s),
       sec=st.integers(0, 2**31 - 1), nanosec=st.integers(0, 10**9 - 1),
       x=st.floats(-1e4, 1e4), y=st.floats(-1e4, 1e4), yaw=st.floats(-math.pi, math.pi))
def test_placed_markers_are_the_marker_array_serialized(turn, frame, sec, nanosec, x, y, yaw):
    header = Header(frame_id=frame)
    header.stamp.sec, header.stamp.nanosec = sec, nanosec
    pass_end = Pose2D(x, y, yaw)
    expected = messages.marker_array(turn, pass_end, header, 0.1)
    placed = messages.PlacedMarkers(turn, frame, 0.1)
    # Placed twice: the second placing owes nothing to the first.
    placed.cdr(Pose2D(-x, 3.0, 1.0), header.stamp)
    raw = placed.cdr(pass_end, header.stamp)
    serialized = serialize_message(expected)
    # As received: the colours are float32 on the wire.
    assert len(raw) == len(serialized)
    assert deserialize_message(raw, MarkerArray) == deserialize_message(serialized, MarkerArray)


def test_markers_draw_the_path_where_it_is():
    # RViz draws a marker's points in its pose: placed, the line is the path.
    turn, pass_end = TURNS[0], Pose2D(12.0, -4.0, 2.0)
    header = Header(frame_id='map')
    line = next(m for m in messages.marker_array(turn, pass_end, header, 0.1).markers
                if m.type == m.LINE_STRIP)
    path = messages.path_message(turn, pass_end, header, 0.1)
    q = line.pose.orientation
    yaw = 2.0 * math.atan2(q.z, q.w)
    c, s = math.cos(yaw), math.sin(yaw)
    for point, pose in zip(line.points, path.poses):
        wx = line.pose.position.x + c * point.x - s * point.y
        wy = line.pose.position.y + s * point.x + c * point.y
        assert (wx, wy) == pytest.approx((pose.pose.position.x, pose.pose.position.y), abs=1e-9)
    assert len(line.points) == len(path.poses)


@settings(max_examples=200, deadline=None)
@given(st.integers(0, 2**31 * 10**9 - 1), st.sampled_from(['', 'base_link']))
def test_a_header_is_stamped_as_rclpy_would_stamp_it(stamp_ns, frame):
    header = messages.header(stamp_ns, frame)
    assert header.stamp == rclpy.time.Time(nanoseconds=stamp_ns).to_msg()
    assert header.frame_id == frame
