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
The whole-field demo in sim time on the shipped field, checked from its recording.

``field_demo --field config/fields/lublin_oblique.geojson`` works three of its
swaths (the first turn beside the power pole in the headland, the second at
the other, oblique end) with a mounted implement as wide as the swaths.
Everything asserted here is read back from the rosbag2 MCAP bag the demo
wrote, with rosbags' reader, not from the demo's own figures: the odometry
track, the field boundary and each next pass's start.  The footprint is
rebuilt independently of the planner and of the demo's checks (plain
rectangles at poses at most 5 cm apart, and the hulls between consecutive
ones, against the field polygon from the GeoJSON, the pole included), and
each next pass is met where the track crosses its start line.  The straight
passes are driven at 12 m/s to keep the test short (the turns at the
planner's speed, which is all the checks look at).
"""

import json
import math
import os
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest
import shapely
import yaml

from headland_turns.core.boundary import field_polygon_from_points
from headland_turns.core.field_plan import plan_field, read_field_file
from headland_turns.core.footprint import default_body
from headland_turns.core.steering import Vehicle
from headland_turns.tools.whole_field import read_counts, SETPOINT_TOPICS

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIELD = ROOT / 'config' / 'fields' / 'lublin_oblique.geojson'
WIDTH, HEADLAND, FIRST, SWATHS = 8.0, 12.0, 2, 3
OFFSET, DEPTH = 1.5, 1.0            # the demo's mounted implement: its centre behind OT, m
#: The follower's tolerance of a met next pass (core.follow.FollowOptions).
LATERAL_TOL, HEADING_TOL = 0.025, math.radians(0.3)


@pytest.fixture(scope='module')
def demo(tmp_path_factory):
    """Run the demo once: its output, and the bag it wrote."""
    out = tmp_path_factory.mktemp('whole_field')
    cmd = [sys.executable, '-m', 'headland_turns.tools.field_demo', '--out',
           str(out / 'whole.png'), '--namespace', f'/whole{os.getpid()}', '--field', str(FIELD),
           '--first-swath', str(FIRST), '--swaths', str(SWATHS), '--pass-speed', '12',
           '--timeout', '200']
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=260, cwd=out, env=env)
    assert res.returncode == 0, res.stdout + res.stderr
    return res, out / 'whole_bag', out / 'whole.png'


def _messages(bag, topic_end):
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_typestore, Stores
    store = get_typestore(Stores.ROS2_JAZZY)
    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic.endswith(topic_end)]
        return [store.deserialize_cdr(raw, c.msgtype) for c, _, raw in reader.messages(conns)]


def _yaw(q):
    return 2.0 * math.atan2(q.z, q.w)


def _track(bag):
    """Return odom's poses (t, x, y, yaw), in time order, once each."""
    rows = sorted({(m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, m.pose.pose.position.x,
                    m.pose.pose.position.y, _yaw(m.pose.pose.orientation))
                   for m in _messages(bag, '/odom')})
    return np.array(rows)


def _dense(track, spacing=0.05):
    """Return the poses linearly interpolated to at most ``spacing`` m apart."""
    t, x, y, yaw = track.T
    yaw = np.unwrap(yaw)
    s = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))))
    fine = np.linspace(0.0, s[-1], int(math.ceil(s[-1] / spacing)) + 1)
    return np.interp(fine, s, x), np.interp(fine, s, y), np.interp(fine, s, yaw)


def _rectangles(x, y, yaw, behind, width, depth):
    """Return the rectangles (shapely) ``width`` x ``depth`` centred ``behind`` each pose."""
    along = np.array([0.5, -0.5, -0.5, 0.5]) * depth - behind
    across = np.array([0.5, 0.5, -0.5, -0.5]) * width
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px, py = x[:, None] + c * along - s * across, y[:, None] + s * along + c * across
    corners = np.stack((px, py), axis=-1)
    pairs = np.concatenate((corners[:-1], corners[1:]), axis=1)
    return shapely.convex_hull(shapely.multipoints(pairs))


def test_the_demo_reports_every_turn_inside_and_every_next_pass_met(demo):
    res, _, png = demo
    out = res.stdout
    assert 'Traceback' not in out + res.stderr
    rows = re.findall(r'^\s+(\d+)\s+([-\d.]+)\s+([-\d.]+)\s+([-\d.]+)\s+([\d.]+)\s+'
                      r'([-+][\d.]+)\s+([-+][\d.]+)\s+([\d.]+)\s+([\d.]+)$', out, re.M)
    assert [r[0] for r in rows] == ['1', '2'], out
    for r in rows:
        clearance, body, implement, outside = map(float, r[1:5])
        assert clearance >= 0.0 and outside == 0.0
        assert clearance == pytest.approx(min(body, implement), abs=1e-3)
        assert abs(float(r[5])) < LATERAL_TOL * 1e3 and abs(float(r[6])) < math.degrees(
            HEADING_TOL)
        assert float(r[7]) < 1e-3      # each turn was planned to the pipeline's next start
        assert float(r[8]) < 0.5       # measured on a track with no pose lost for long
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_the_bag_is_a_rosbag2_mcap_bag_with_every_topic(demo):
    _, bag, _ = demo
    meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert meta['storage_identifier'] == 'mcap'
    assert [pathlib.Path(p).suffix for p in meta['relative_file_paths']] == ['.mcap']
    assert (bag / meta['relative_file_paths'][0]).is_file()
    # Topic names without the demo's namespace.
    counts = {t.split('/', 2)[2]: n for t, n in read_counts(bag).items()}
    recorded = {e['topic_metadata']['name']: e['message_count']
                for e in meta['topics_with_message_count']}
    assert sum(recorded.values()) == sum(counts.values()) == meta['message_count']
    turns = SWATHS - 1
    assert counts['field_boundary'] == 1
    assert counts['pass_end'] == turns and counts['next_pass_start'] == turns
    assert counts['turn_path'] == turns
    # Per turn the planner says planned, started, completed; the simulator says ready,
    # a pass end per pass, a turn per turn and field_done.
    said = [json.loads(m.data)['event'] for m in _messages(bag, '/turn_status')]
    assert [said.count(e) for e in ('planned', 'started', 'completed')] == [turns] * 3
    assert 'rejected' not in said and 'aborted' not in said
    sim = [json.loads(m.data)['event'] for m in _messages(bag, '/sim_status')]
    assert sim == ['ready'] + ['pass_end', 'turn'] * turns + ['pass_end', 'field_done']
    assert counts['turn_status'] == len(said) and counts['sim_status'] == len(sim)
    # Every setpoint the simulator received of each topic (it pairs the i-th of
    # every one and reports each turn's count, none missed) is in the bag: the
    # recorder keeps all, so none is lost to a bounded queue.  Model II steers all
    # four wheels: one message per wheel per setpoint.
    turned = [json.loads(m.data) for m in _messages(bag, '/sim_status')]
    turned = [e for e in turned if e['event'] == 'turn']
    assert [e['missed_setpoints'] for e in turned] == [0] * turns
    sent = sum(e['setpoints'] for e in turned)
    for topic in SETPOINT_TOPICS:
        assert counts[topic] == sent, topic
    # And that is a setpoint per control period (50 Hz) of each planned turn.
    planned = [json.loads(m.data) for m in _messages(bag, '/turn_status')]
    periods = sum(e['duration'] * 50.0 for e in planned if e['event'] == 'planned')
    assert periods - turns <= sent <= periods + 3 * turns
    assert counts['odom'] > 1000


def test_every_turn_keeps_the_machine_inside_the_field_checked_on_the_track(demo):
    _, bag, _ = demo
    plan = plan_field(read_field_file(FIELD), WIDTH, HEADLAND, None, FIRST, SWATHS)
    field = plan.field.polygon
    # The boundary the planner was told is the GeoJSON's edge and its pole in the
    # same map frame (the outer ring, then the pole's, each closed).
    (boundary,) = _messages(bag, '/field_boundary')
    told = field_polygon_from_points([(p.x, p.y) for p in boundary.polygon.points])
    assert boundary.header.frame_id == 'map'
    assert len(told.interiors) == len(field.interiors) == 1
    for got, want in zip((told.exterior, *told.interiors), (field.exterior, *field.interiors)):
        assert np.max(np.abs(np.asarray(got.coords) - np.asarray(want.coords))) < 1e-4
    x, y, yaw = _dense(_track(bag))
    body = default_body(Vehicle('II', 0.65, 0.8, 1.65, 0.8))
    parts = {'body': _rectangles(x, y, yaw, 0.5 * (body.behind - body.ahead), body.width,
                                 body.ahead + body.behind),
             'implement': _rectangles(x, y, yaw, OFFSET, WIDTH, DEPTH)}
    shapely.prepare(field)
    clearance = {}
    for name, pieces in parts.items():
        outside = np.count_nonzero(~shapely.contains(field, pieces))
        assert outside == 0, f'{name}: {outside} pieces leave the field'
        clearance[name] = float(shapely.distance(field.boundary, pieces).min())
    # The pole really is close: the turn beside it comes within a few metres.
    pole = shapely.Polygon(field.interiors[0])
    near_pole = float(shapely.distance(pole, parts['implement']).min())
    assert 0.0 < near_pole < 15.0
    assert min(clearance.values()) > 0.0


def test_every_next_pass_is_met_where_the_track_crosses_its_start_line(demo):
    _, bag, _ = demo
    plan = plan_field(read_field_file(FIELD), WIDTH, HEADLAND, None, FIRST, SWATHS)
    starts = _messages(bag, '/next_pass_start')
    assert len(starts) == len(plan.goals)
    t, x, y, yaw = _track(bag).T
    for msg, goal in zip(starts, plan.goals):
        p = msg.pose.position
        sx, sy, syaw = p.x, p.y, _yaw(msg.pose.orientation)
        assert math.hypot(sx - goal.next_start.x, sy - goal.next_start.y) < 1e-9
        c, s = math.cos(syaw), math.sin(syaw)
        along = c * (x - sx) + s * (y - sy)
        lateral = -s * (x - sx) + c * (y - sy)
        heading = np.angle(np.exp(1j * (yaw - syaw)))
        # The crossing of the start line from the headland side, near the start.
        hits = np.nonzero((along[:-1] < 0.0) & (along[1:] >= 0.0)
                          & (np.abs(lateral[:-1]) < 1.0))[0]
        assert len(hits) == 1
        i = hits[0]
        f = -along[i] / (along[i + 1] - along[i])
        lat = lateral[i] + f * (lateral[i + 1] - lateral[i])
        head = heading[i] + f * (heading[i + 1] - heading[i])
        assert abs(lat) < LATERAL_TOL and abs(head) < HEADING_TOL
