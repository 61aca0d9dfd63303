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

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, PoseStamped, Quaternion, TwistStamped
from nav_msgs.msg import Path
import numpy as np
from rclpy.serialization import serialize_message
from std_msgs.msg import ColorRGBA, Float64, Float64MultiArray, Header, MultiArrayDimension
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

    Each marker's points are in the turn frame and its pose places it at
    ``pass_end`` (RViz draws a marker's points in its pose), so the markers
    of a turn planned ahead differ from one pass end to the next only in
    their stamps and poses (``PlacedMarkers``).  ``samples`` is
    ``turn.sample_spacing(spacing)``, if the caller has it.
    """
    markers, local = _turn_markers(turn, spacing, samples)
    for marker, (x, y, z, qx, qy, qz, qw) in zip(markers, _placed(pass_end, local)):
        marker.header = header
        marker.pose.position = Point(x=x, y=y, z=z)
        marker.pose.orientation = Quaternion(x=qx, y=qy, z=qz, w=qw)
    return MarkerArray(markers=markers)


def _turn_markers(turn, spacing: float, samples=None) -> tuple:
    """Return the markers without header or pose, and each one's (x, y, z) in the turn frame."""
    smp = turn.sample_spacing(spacing) if samples is None else samples
    kmax = max(float(np.max(np.abs(smp.kappa))), 1e-12)
    line = Marker(ns='turn_path', id=0, type=Marker.LINE_STRIP, action=Marker.ADD)
    line.scale.x = 0.08
    line.points = [_point(a, b) for a, b in zip(smp.x.tolist(), smp.y.tolist())]
    # Blue on straights, red at full curvature: where the steering works hardest.
    line.colors = [ColorRGBA(r=float(abs(k) / kmax), g=0.2, b=float(1 - abs(k) / kmax), a=1.0)
                   for k in smp.kappa]
    # DELETEALL first, so that the previous turn's labels do not linger.
    clear = Marker(ns='turn_points', id=0, action=Marker.DELETEALL)
    markers, local = [clear, line], [(0.0, 0.0, 0.0), (0.0, 0.0, 0.0)]
    for i, name in enumerate(sorted(turn.points, key=turn.points.get)):
        px, py, _ = turn.point(name)
        for kind, offset in ((Marker.SPHERE, 0.0), (Marker.TEXT_VIEW_FACING, 0.4)):
            m = Marker(ns='turn_points', id=2 * i + (kind == Marker.SPHERE), type=kind,
                       action=Marker.ADD)
            m.scale.x = m.scale.y = m.scale.z = 0.25 if kind == Marker.SPHERE else 0.4
            m.color = ColorRGBA(r=1.0, g=1.0, b=1.0, a=1.0)
            m.text = name if kind == Marker.TEXT_VIEW_FACING else ''
            markers.append(m)
            local.append((float(px), float(py), offset))
    return markers, local


def _placed(pass_end: Pose2D, local) -> list:
    """Return the poses (x, y, z, qx, qy, qz, qw) of markers at ``local`` in the turn frame."""
    c, s = math.cos(pass_end.yaw), math.sin(pass_end.yaw)
    qz, qw = math.sin(0.5 * pass_end.yaw), math.cos(0.5 * pass_end.yaw)
    return [(pass_end.x + c * x - s * y, pass_end.y + s * x + c * y, z, 0.0, 0.0, qz, qw)
            for x, y, z in local]


class PlacedMarkers:
    """
    A turn's markers serialized once, placed at any pass end by rewriting bytes.

    Building and serializing the markers' few hundred Python objects costs
    some 25 ms, on the thread that streams the turn's setpoints; a turn
    planned ahead is placed at a pass end by writing each marker's stamp and
    pose (``marker_array``'s layout) into its CDR, some microseconds.  The
    offsets are found by serializing once with a distinct stamp and pose per
    marker; ``test_messages`` holds the result byte for byte to rclpy's
    serialization of ``marker_array``.
    """

    def __init__(self, turn, frame_id: str, spacing: float, samples=None):
        markers, self._local = _turn_markers(turn, spacing, samples)
        stamps = [(2_000_000_011 + 7919 * i, 999_999_937 - 104_729 * i)
                  for i in range(len(markers))]
        poses = [tuple(1e-300 * (1 + i) + j * 1e-250 for j in range(7))
                 for i in range(len(markers))]
        for marker, (sec, nanosec), pose in zip(markers, stamps, poses):
            marker.header = Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=frame_id)
            marker.pose.position = Point(x=pose[0], y=pose[1], z=pose[2])
            marker.pose.orientation = Quaternion(x=pose[3], y=pose[4], z=pose[5], w=pose[6])
        self._cdr = serialize_message(MarkerArray(markers=markers))
        self._stamp_at = [self._find(struct.pack('<iI', *stamp)) for stamp in stamps]
        self._pose_at = [self._find(struct.pack('<7d', *pose)) for pose in poses]

    def _find(self, pattern: bytes) -> int:
        at = self._cdr.find(pattern)
        if at < 0 or self._cdr.find(pattern, at + 1) >= 0:
            raise ValueError('the markers\' CDR does not hold each stamp and pose once')
        return at

    def cdr(self, pass_end: Pose2D, stamp) -> bytes:
        """Return the markers placed at ``pass_end`` and stamped ``stamp``, serialized."""
        out = bytearray(self._cdr)
        poses = _placed(pass_end, self._local)
        for stamp_at, pose_at, pose in zip(self._stamp_at, self._pose_at, poses):
            struct.pack_into('<iI', out, stamp_at, stamp.sec, stamp.nanosec)
            struct.pack_into('<7d', out, pose_at, *pose)
        return bytes(out)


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


def header(stamp_ns: int, frame_id: str) -> Header:
    """Return a header stamped ``stamp_ns`` (ns of the node's clock) in ``frame_id``."""
    # builtin Time directly: through rclpy.time.Time it costs twice as much,
    # at every control tick.
    return Header(stamp=Time(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9),
                  frame_id=frame_id)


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
