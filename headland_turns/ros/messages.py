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
Core types to ROS messages, for the planner node.

Each function turns an already planned, already validated turn (or one
setpoint of it) into a message.  Nothing here plans or decides: the node
calls these and publishes the result.  Angles are radians (REP-103).
"""

import math
import struct

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Point, PoseStamped, Quaternion, TwistStamped
from nav_msgs.msg import Path
import numpy as np
from std_msgs.msg import ColorRGBA, Float64, Float64MultiArray, MultiArrayDimension
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import Marker, MarkerArray

from headland_turns.core.frames import Pose2D

try:  # optional: no registry serves ackermann_msgs
    from ackermann_msgs.msg import AckermannDriveStamped
except ImportError:  # pragma: no cover - depends on the machine
    AckermannDriveStamped = None


def quaternion_from_yaw(yaw: float) -> Quaternion:
    """Return the level orientation with the given yaw, rad."""
    return Quaternion(x=0.0, y=0.0, z=math.sin(0.5 * yaw), w=math.cos(0.5 * yaw))


def path_message(turn, pass_end: Pose2D, header, spacing: float) -> Path:
    """Build the turn's path in the pass-end frame, poses at most ``spacing`` apart."""
    smp = turn.sample_spacing(spacing)
    x, y, heading = pass_end.apply(smp.x, smp.y, smp.heading)
    msg = Path(header=header)
    # Setting fields on default-constructed messages is ~2.5 times faster
    # than nested keyword constructors, and this is on the latency path.
    for px, py, qz, qw in zip(x.tolist(), y.tolist(), np.sin(0.5 * heading).tolist(),
                              np.cos(0.5 * heading).tolist()):
        pose = PoseStamped()
        pose.header = header
        pose.pose.position.x, pose.pose.position.y = px, py
        pose.pose.orientation.z, pose.pose.orientation.w = qz, qw
        msg.poses.append(pose)
    return msg


#: XCDR1 little-endian encapsulation, as rmw_fastrtps_cpp writes nav_msgs/Path.
_CDR_LE = b'\x00\x01\x00\x00'


def _cdr_header(header) -> bytes:
    """Return std_msgs/Header in CDR, to start at a 4-aligned offset of the payload."""
    name = header.frame_id.encode('utf-8') + b'\x00'
    return struct.pack(f'<iII{len(name)}s', header.stamp.sec, header.stamp.nanosec,
                       len(name), name)


def path_cdr(turn, pass_end: Pose2D, header, spacing: float, samples=None) -> bytes:
    """
    Return ``path_message``'s Path already serialized (CDR), for ``publish``.

    A Path of a few hundred poses costs milliseconds as Python message
    objects and as many again to serialize them; the poses here go into one
    numpy record array of the CDR layout instead (doubles 8-aligned from the
    payload's start, so every pose after the first has the same stride).
    ``test_messages`` holds it byte for byte to rclpy's own serialization.
    ``samples`` is ``turn.sample_spacing(spacing)`` if the caller has it
    already (the node keeps it with the turn it planned ahead).
    """
    smp = turn.sample_spacing(spacing) if samples is None else samples
    x, y, heading = pass_end.apply(smp.x, smp.y, smp.heading)
    head = pose_head = _cdr_header(header)
    count = struct.pack('<I', x.size)
    out = bytearray(_CDR_LE + head + b'\x00' * (-len(head) % 4) + count)
    # Each pose: its header (4-aligned), padding to 8, then seven doubles.
    pad0 = -(len(out) - 4 + len(pose_head)) % 8
    first = pose_head + b'\x00' * pad0
    pad = -len(pose_head) % 8
    poses = np.zeros((x.size, 7))
    poses[:, 0], poses[:, 1] = x, y
    poses[:, 5], poses[:, 6] = np.sin(0.5 * heading), np.cos(0.5 * heading)
    stride = len(pose_head) + pad + 56
    body = np.zeros((x.size, stride), dtype=np.uint8)
    body[:, :len(pose_head)] = np.frombuffer(pose_head, dtype=np.uint8)
    body[:, len(pose_head) + pad:] = poses.astype('<f8').view(np.uint8).reshape(x.size, 56)
    if x.size:
        out += first + body[0, len(pose_head) + pad:].tobytes()
        out += body[1:].tobytes()
    return bytes(out)


def _point(x, y, z=0.0):
    p = Point()
    p.x, p.y, p.z = x, y, z
    return p


def marker_array(turn, pass_end: Pose2D, header, spacing: float, samples=None) -> MarkerArray:
    """
    Build markers: the path coloured by curvature and the labelled characteristic points.

    ``samples`` is ``turn.sample_spacing(spacing)``, if the caller has it.
    """
    smp = turn.sample_spacing(spacing) if samples is None else samples
    x, y, _ = pass_end.apply(smp.x, smp.y, smp.heading)
    kmax = max(float(np.max(np.abs(smp.kappa))), 1e-12)
    line = Marker(header=header, ns='turn_path', id=0, type=Marker.LINE_STRIP,
                  action=Marker.ADD)
    line.pose.orientation.w = 1.0
    line.scale.x = 0.08
    line.points = [_point(a, b) for a, b in zip(x.tolist(), y.tolist())]
    # Blue on straights, red at full curvature: where the steering works hardest.
    line.colors = [ColorRGBA(r=float(abs(k) / kmax), g=0.2, b=float(1 - abs(k) / kmax), a=1.0)
                   for k in smp.kappa]
    # DELETEALL first, so that the previous turn's labels do not linger.
    clear = Marker(header=header, ns='turn_points', id=0, action=Marker.DELETEALL)
    markers = [clear, line]
    for i, name in enumerate(sorted(turn.points, key=turn.points.get)):
        px, py, _ = turn.point(name)
        wx, wy, _ = pass_end.apply(px, py, 0.0)
        for kind, offset in ((Marker.SPHERE, 0), (Marker.TEXT_VIEW_FACING, 0.4)):
            m = Marker(header=header, ns='turn_points', id=2 * i + (kind == Marker.SPHERE),
                       type=kind, action=Marker.ADD)
            m.pose.position = Point(x=float(wx), y=float(wy), z=float(offset))
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = m.scale.z = 0.25 if kind == Marker.SPHERE else 0.4
            m.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
            m.text = name if kind == Marker.TEXT_VIEW_FACING else ''
            markers.append(m)
    return MarkerArray(markers=markers)


def joint_trajectory(joint_names, times, angles, rates, header) -> JointTrajectory:
    """Build the whole turn's wheel angles and rates for a joint_trajectory_controller."""
    msg = JointTrajectory(header=header, joint_names=list(joint_names))
    ns = np.round(np.asarray(times) * 1e9).astype(np.int64)
    for t_ns, a, r in zip(ns.tolist(), np.asarray(angles).tolist(), np.asarray(rates).tolist()):
        point = JointTrajectoryPoint()
        point.positions, point.velocities = a, r
        point.time_from_start = Duration(sec=t_ns // 10**9, nanosec=t_ns % 10**9)
        msg.points.append(point)
    return msg


def restamped(cdr: bytes, stamp) -> bytes:
    """
    Return a serialized message that starts with a std_msgs/Header, with ``stamp`` in it.

    In CDR the header's stamp (int32 sec, uint32 nanosec) is the first
    field, right after the 4-byte encapsulation: a message serialized once
    (a turn's whole JointTrajectory, thousands of Python objects) is
    published again at a new instant by rewriting those 8 bytes.
    """
    if cdr[:4] != _CDR_LE:
        raise ValueError(f'restamped takes little-endian CDR (starting {_CDR_LE!r}), '
                         f'got {cdr[:4]!r}')
    return cdr[:4] + struct.pack('<iI', stamp.sec, stamp.nanosec) + cdr[12:]


def float64(value: float) -> Float64:
    """Wrap one wheel angle."""
    return Float64(data=float(value))


def commands(values) -> Float64MultiArray:
    """Build the forward_command_controller message for the angles, in joint order."""
    msg = Float64MultiArray(data=[float(v) for v in values])
    msg.layout.dim = [MultiArrayDimension(label='joints', size=len(msg.data),
                                          stride=len(msg.data))]
    return msg


def reference(header, speed: float, kappa: float) -> TwistStamped:
    """Build the body-frame velocity reference: linear.x = v, angular.z = v kappa."""
    msg = TwistStamped(header=header)
    msg.twist.linear.x = float(speed)
    msg.twist.angular.z = float(speed * kappa)
    return msg


def ackermann(header, steering_angle, steering_rate, speed, acceleration=0.0, jerk=0.0):
    """Build an AckermannDriveStamped, or return None when the package is absent."""
    if AckermannDriveStamped is None:
        return None
    msg = AckermannDriveStamped(header=header)
    msg.drive.steering_angle = float(steering_angle)
    msg.drive.steering_angle_velocity = float(steering_rate)
    msg.drive.speed = float(speed)
    msg.drive.acceleration = float(acceleration)
    msg.drive.jerk = float(jerk)
    return msg
