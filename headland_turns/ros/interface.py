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
The protocol between the planner, the field simulator, the demo and the tests.

One place for what the two nodes and their observers must agree on: the
topic and service names, the QoS of each, and the events on ``turn_status`` and
``sim_status`` (their records and JSON are ``headland_turns.core.events``,
pure Python, and are re-exported here).  Every topic name is relative, so a
namespace and remapping work, except the two that ROS makes global.
"""

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from headland_turns.core.events import (  # noqa: F401 - the schema is part of the interface
    as_dict, decode, encode, Event, KINDS, Miss, MissedPass, Pose, SIM_STATUS, SimActuator,
    SimDisturbance, SimFailed, SimFieldDone, SimPassEnd, SimReady, SimTurn, Stamp,
    TURN_STATUS, TurnAborted, TurnCompleted, TurnMissPredicted, TurnPlanned, TurnRejected,
    TurnReplaced, TurnStarted)

# -- topics ---------------------------------------------------------------------

#: Into the planner: where a pass ended (geometry_msgs/PoseStamped), and the machine's
#: odometry (nav_msgs/Odometry) for the odometry-indexed stream.
PASS_END = 'pass_end'
ODOM = 'odom'
#: The planner's service (std_srvs/Trigger): release the stop an aborted turn holds.
RESET = 'reset'
#: Into the planner, latched (geometry_msgs/PoseStamped): the next pass's start,
#: in the pass ends' fixed frame; the next accepted pass_end turns to it, once.
NEXT_PASS_START = 'next_pass_start'
#: The planner's path-only service (nav_msgs/GetPlan): start = the pass end,
#: goal = the next pass's start; the turn as a Path, nothing streamed.
GET_PLAN = 'plan_turn'
#: Into the planner, latched (geometry_msgs/PolygonStamped): the field's boundary in
#: the pass ends' fixed frame; every turn's swept areas are checked against the last one.
#: A PolygonStamped has no holes, so obstacles (poles, ponds) ride in the same message:
#: the outer ring first; a ring is closed explicitly by repeating its first point, and
#: the points after that closing point are the next ring, an obstacle, closed the same
#: way.  Points whose first never repeats are one ring (the field's edge alone, closed
#: implicitly).  One message stays atomic and latched; the planner reads it with
#: ``core.boundary.field_polygon_from_points`` and ignores (logs why) a bad one: a ring
#: of fewer than 3 points, crossing itself, an obstacle outside the outer ring or
#: overlapping another, a non-finite point, an obstacle ring left open.
FIELD_BOUNDARY = 'field_boundary'
#: Out of the planner, once a turn: its path, markers and whole-turn trajectory.
TURN_PATH = 'turn_path'
TURN_MARKERS = 'turn_markers'
TRAJECTORY = 'steering/trajectory'
#: Out of the planner at control rate: a Float64 per steered wheel (``WHEEL_TOPICS``),
#: all of them in joint order, the body's velocity reference and the Ackermann drive.
COMMANDS = 'steering/commands'
REFERENCE = 'reference'
ACKERMANN = 'ackermann_cmd'
#: The planner's events (TURN_STATUS records) and the simulator's (SIM_STATUS).
TURN_STATUS_TOPIC = 'turn_status'
SIM_STATUS_TOPIC = 'sim_status'
#: The simulated tractor's pose, without TF.
SIM_POSE = 'sim_pose'
#: The simulator's steering angle sensor: the steered wheels' actual angles.
JOINT_STATES = 'joint_states'
#: Global by ROS convention.
DIAGNOSTICS = '/diagnostics'
CLOCK = '/clock'

#: The per-wheel setpoint topic of each wheel (core.steering.WHEELS).
WHEEL_TOPICS = {'fl': 'steering/front_left', 'fr': 'steering/front_right',
                'rl': 'steering/rear_left', 'rr': 'steering/rear_right'}

# -- QoS ------------------------------------------------------------------------
# The planner's publishers are all reliable, and the latched ones
# transient-local, so no subscriber's QoS is incompatible with them.

#: Once per turn, the latest kept for a late subscriber (RViz, a controller
#: that starts later): the turn's path, markers and trajectory.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: Events are said once and each matters: reliable, and the last 100 kept
#: for a subscriber that joins late (the simulator, the demo, a test).
EVENTS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                    durability=DurabilityPolicy.TRANSIENT_LOCAL)
#: The planner's setpoint stream and diagnostics: reliable, since the
#: simulator pairs the i-th message of every topic and a lost one would
#: shift the pairs; volatile, since an old setpoint is of no use.
STREAM = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
#: The simulator's side of the stream (its setpoint subscriptions, its odom
#: and sim_pose): 100 deep, two seconds at 50 Hz, so that none is dropped
#: while it is busy integrating.
BUFFERED = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
#: ROS's default (reliable, volatile, 10 deep), what a bare depth of 10
#: means: pass_end, the planner's odom subscription and /clock.
DEFAULT = QoSProfile(depth=10)

# Observers that record a whole run keep deeper queues than the streams'
# publishers, so that a burst arriving while they are busy is all kept.

#: A test's recorder of a turn's setpoint topics (500 a 10 s turn at 50 Hz).
RECORDER = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
#: A recorder of the simulated track (sim_pose, odom): a whole field.
TRACK_RECORDER = QoSProfile(depth=10000, reliability=ReliabilityPolicy.RELIABLE)
#: A recorder of every turn's path: the latest on joining, then each new one.
PATH_RECORDER = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                           durability=DurabilityPolicy.TRANSIENT_LOCAL)


# -- quiet endpoints ----------------------------------------------------------------

def quiet_publisher(node, msg_type, topic: str, qos: QoSProfile):
    """
    Create a publisher without rclpy's default QoS event handlers.

    Those handlers (incompatible QoS, incompatible type) are two waitables
    per endpoint that the executor walks at every wake-up, for events that
    come at discovery: in lockstep sim time, hundreds of wake-ups a second.
    Every publisher here is reliable, so only a durability mismatch can be
    incompatible, and the subscriber's own node reports that; the planner
    also reports it from the ROS graph (``_check_publishers``).
    """
    return node.create_publisher(
        msg_type, topic, qos,
        event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))


def quiet_subscription(node, msg_type, topic: str, callback, qos: QoSProfile):
    """Create a subscription without rclpy's default QoS event handlers (as above)."""
    return node.create_subscription(
        msg_type, topic, callback, qos,
        event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))


# -- events as messages -------------------------------------------------------------

def status_message(event: Event) -> String:
    """Wrap an event for turn_status or sim_status: its line of JSON."""
    return String(data=encode(event))


def read_status(msg: String) -> Event:
    """Read a turn_status or sim_status message into its event; ValueError if it is none."""
    return decode(msg.data)
