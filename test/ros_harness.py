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
Test harness for the planner node through real topics (rclpy + rmw_fastrtps).

``RosFixture`` owns one rclpy context and an executor spinning in a thread;
``Probe`` is a node that records every message the planner publishes, with
the time it arrived, and can publish pass-end poses.
"""

import itertools
import math
import threading
import time

import yaml

from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
import rclpy
from rclpy.executors import ExternalShutdownException, ShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from std_msgs.msg import Float64, Float64MultiArray, String
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import MarkerArray

from headland_turns.ros import interface, messages

# What the planner publishes, as the Probe subscribes to it: the latched and
# event topics as the planner offers them, the stream deeper (a whole turn).
TOPICS = {
    interface.TURN_PATH: (Path, interface.LATCHED),
    interface.TURN_MARKERS: (MarkerArray, interface.LATCHED),
    interface.TRAJECTORY: (JointTrajectory, interface.LATCHED),
    **{topic: (Float64, interface.RECORDER) for topic in interface.WHEEL_TOPICS.values()},
    interface.COMMANDS: (Float64MultiArray, interface.RECORDER),
    interface.REFERENCE: (TwistStamped, interface.RECORDER),
    interface.TURN_STATUS_TOPIC: (String, interface.EVENTS),
    interface.DIAGNOSTICS: (DiagnosticArray, interface.BUFFERED),
}
if messages.AckermannDriveStamped is not None:
    TOPICS[interface.ACKERMANN] = (messages.AckermannDriveStamped, interface.RECORDER)


#: Time for the last departures to be discovered before the context's DDS
#: participant is destroyed, s.
SETTLE = 0.5


class RosFixture:
    """
    One rclpy context with a background executor; add nodes, then close.

    A keeper node holds the context's DDS participant for the fixture's life.
    rmw_fastrtps destroys the participant with the context's last node, and
    destroying it while a discovery callback runs (a subprocess planner that
    just exited) deadlocked the whole test process once, holding the GIL.
    """

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self._keeper = rclpy.create_node('ros_fixture_keeper', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._nodes = []
        self._stopping = False
        self.errors = []
        self._thread.start()

    def _spin(self):
        # spin_once in a loop, not spin(): a callback racing a node's removal
        # raises in the executor, and spin() would then end for good, leaving
        # every later test without callbacks.
        while self.context.ok() and not self._stopping:
            try:
                self.executor.spin_once(timeout_sec=0.05)
            except (ExternalShutdownException, ShutdownException):
                break
            except Exception as exc:  # noqa: BLE001 - keep serving the other nodes
                self.errors.append(repr(exc))

    def add(self, node):
        """Spin ``node`` in the background executor."""
        self._nodes.append(node)
        self.executor.add_node(node)
        return node

    def remove(self, node):
        """Stop spinning ``node`` and destroy it."""
        self.executor.remove_node(node)
        self._nodes.remove(node)
        node.destroy_node()

    def close(self):
        """Destroy every node and shut the context down."""
        time.sleep(SETTLE)
        self._stopping = True
        self._thread.join(timeout=5)
        for node in list(self._nodes):
            self.remove(node)
        self._keeper.destroy_node()
        self.executor.shutdown()
        rclpy.shutdown(context=self.context)
        self._thread.join(timeout=5)


class Probe(Node):
    """Record what the planner publishes in ``namespace``; publish pass ends."""

    def __init__(self, context, namespace='/', name='probe'):
        super().__init__(name, namespace=namespace, context=context)
        self.lock = threading.Lock()
        self.received = {topic: [] for topic in TOPICS}
        for topic, (msg_type, qos) in TOPICS.items():
            self.create_subscription(msg_type, topic, self._recorder(topic), qos)
        self.pass_end_pub = self.create_publisher(PoseStamped, interface.PASS_END,
                                                  interface.DEFAULT)
        self.odom_pub = self.create_publisher(Odometry, interface.ODOM, interface.DEFAULT)
        self._repeated = None
        self.create_timer(0.02, self._repeat)

    def keep_publishing_odom(self, msg, age=0.0):
        """Publish ``msg`` on odom now and every 20 ms, stamped ``age`` s ago (None: stop)."""
        with self.lock:
            self._repeated = None if msg is None else (msg, age)
        self._repeat()

    def _repeat(self):
        # Under the lock: the test thread and the executor's timer both
        # restamp this one message.
        with self.lock:
            if self._repeated is not None:
                msg, age = self._repeated
                now = self.get_clock().now().nanoseconds - int(age * 1e9)
                msg.header.stamp.sec, msg.header.stamp.nanosec = now // 10**9, now % 10**9
                self.odom_pub.publish(msg)

    def _recorder(self, topic):
        def record(msg):
            with self.lock:
                self.received[topic].append((time.monotonic(), msg))
        return record

    def messages(self, topic):
        """Return the messages received on ``topic`` so far."""
        with self.lock:
            return [m for _, m in self.received[topic]]

    def arrivals(self, topic):
        """Return (monotonic arrival time, message) pairs for ``topic``."""
        with self.lock:
            return list(self.received[topic])

    def events(self):
        """Return the turn_status events so far, read by the schema, as their JSON objects."""
        return [interface.as_dict(interface.read_status(m))
                for m in self.messages(interface.TURN_STATUS_TOPIC)]

    def clear(self):
        """Forget everything received."""
        with self.lock:
            for topic in self.received:
                self.received[topic].clear()

    def wait_for(self, predicate, timeout=30.0):
        """Poll ``predicate`` until it is true; return it, or False after ``timeout``."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            result = predicate()
            if result:
                return result
            time.sleep(0.02)
        return predicate()

    def wait_for_event(self, event, count=1, timeout=30.0):
        """Wait until ``count`` events of record type ``event`` arrived; return them."""
        def ready():
            found = [e for e in self.events() if e['event'] == event.EVENT]
            return found if len(found) >= count else None
        return self.wait_for(ready, timeout) or []

    def wait_for_subscriber(self, timeout=30.0):
        """Wait until the planner's pass_end subscription has matched ours."""
        return self.wait_for(lambda: self.pass_end_pub.get_subscription_count() > 0, timeout)

    def send_pass_end(self, x=0.0, y=0.0, yaw=0.0, frame_id='map', quaternion=None, z=0.0):
        """Publish one pass-end pose (quaternion overrides yaw)."""
        msg = PoseStamped()
        msg.header.frame_id = frame_id
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
        q = quaternion or (0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2))
        o = msg.pose.orientation
        o.x, o.y, o.z, o.w = q
        self.pass_end_pub.publish(msg)
        return msg


class PlannerStarter:
    """
    Start planners in fresh namespaces for tests, each with a Probe; remove them after.

    ``defaults`` are the parameter overrides every planner gets; a test adds
    its own on top.
    """

    def __init__(self, ros, prefix, defaults):
        self.ros, self.prefix, self.defaults = ros, prefix, dict(defaults)
        self.made = []

    def __call__(self, **params):
        """Start one planner with ``params``; return (node, probe), matched on pass_end."""
        from headland_turns.ros.planner import PlannerNode
        from rclpy.parameter import Parameter
        ns = f'/{self.prefix}{next(_namespaces)}'
        values = dict(self.defaults, **params)
        node = self.ros.add(PlannerNode(context=self.ros.context, namespace=ns,
                                        parameter_overrides=[Parameter(k, value=v)
                                                             for k, v in values.items()]))
        probe = self.ros.add(Probe(self.ros.context, namespace=ns))
        self.made.extend([node, probe])
        assert probe.wait_for_subscriber()
        return node, probe

    def close(self):
        """Remove every node started."""
        for node in self.made:
            self.ros.remove(node)


_namespaces = itertools.count(1)


def odometry(x, y, yaw, speed, frame_id, stamp) -> Odometry:
    """Build an Odometry message of the reference point at (x, y, yaw), moving at ``speed``."""
    msg = Odometry()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.child_frame_id = 'base_link'
    msg.pose.pose.position.x, msg.pose.pose.position.y = float(x), float(y)
    msg.pose.pose.orientation.z = math.sin(yaw / 2)
    msg.pose.pose.orientation.w = math.cos(yaw / 2)
    msg.twist.twist.linear.x = float(speed)
    return msg


def stamp_seconds(stamp) -> float:
    """Return a builtin_interfaces/Time as float seconds."""
    return stamp.sec + stamp.nanosec * 1e-9


def parameter_names(path) -> set:
    """Return the dotted names a ROS parameter file sets for every node ('/**')."""
    def flatten(tree, prefix=''):
        for key, value in tree.items():
            if isinstance(value, dict):
                yield from flatten(value, f'{prefix}{key}.')
            else:
                yield prefix + key

    with open(path, encoding='utf-8') as f:
        return set(flatten(yaml.safe_load(f)['/**']['ros__parameters']))
