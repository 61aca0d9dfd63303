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
Benchmark of the planner node through real topics (rclpy + rmw_fastrtps).

Starts the planner as its own process (as users run it), then measures from a
probe process:

- latency from publishing a pass-end pose to receiving its turn_path (p50, p99);
- the achieved stream rate and its period jitter at 50 and 100 Hz, from the
  setpoints' header stamps (the node's clock) and from their arrival times;
- the planner process's CPU share while streaming, from /proc.

Run: ``make bench`` (or, with the Makefile's environment, ``python bench/bench_node.py``).
"""

import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'test')]
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
os.environ.setdefault('ROS_LOG_DIR', str(ROOT / 'log' / 'ros'))

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from rclpy.node import Node  # noqa: E402
from headland_turns.ros.interface import LATCHED  # noqa: E402
from ros_harness import Probe, RosFixture, stamp_seconds  # noqa: E402

CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    """Return user + system CPU time of process ``pid``, s."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def start(namespace, rate):
    """Start a planner process streaming at ``rate`` Hz in ``namespace``."""
    args = [sys.executable, '-m', 'headland_turns.ros.planner', '--ros-args', '--params-file',
            str(ROOT / 'config' / 'planner.yaml'), '-r', f'__ns:={namespace}',
            '-p', f'stream.control_rate:={rate}', '-p', 'pass_end.min_interval:=0.0',
            '-p', 'turn.side:=left']
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def pct(values, q):
    """Return the q-th percentile of ``values`` in ms."""
    return float(np.percentile(values, q)) * 1e3


class PathClient(Node):
    """
    A consumer of the turn only, as a Nav2 controller would be: pass ends out, paths in.

    With ``raw`` it takes the serialized path without turning it into Python
    objects (3.5 ms for 246 poses in rclpy), which is closer to what a C++
    consumer such as Nav2 or RViz sees.
    """

    def __init__(self, context, namespace, raw):
        super().__init__('bench_path_client', namespace=namespace, context=context)
        self.pub = self.create_publisher(PoseStamped, 'pass_end', 10)
        self.arrivals = []
        self.arrived = threading.Event()
        self.create_subscription(Path, 'turn_path', self._on_path, LATCHED, raw=raw)

    def _on_path(self, msg):
        self.arrivals.append(time.monotonic())
        self.arrived.set()


def measure_latency(client, n=60):
    """Return pass-end-to-path latencies, s."""
    out = []
    deadline = time.monotonic() + 30
    while client.pub.get_subscription_count() == 0 and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(0.5)
    client.arrivals.clear()
    for i in range(n):
        before = len(client.arrivals)
        client.arrived.clear()
        msg = PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x = float(i)
        msg.pose.orientation.w = 1.0
        t0 = time.monotonic()
        client.pub.publish(msg)
        # Block on an event, not a polling loop: polling would hold the GIL
        # that the executor thread needs to deliver the path.
        client.arrived.wait(timeout=5)
        if len(client.arrivals) > before:
            out.append(client.arrivals[-1] - t0)
        time.sleep(0.1)
    return np.array(out)


def measure_stream(probe, pid, rate, window=8.0):
    """Stream one turn; return (rate from stamps, jitter stamps, jitter arrivals, CPU share)."""
    probe.clear()
    probe.send_pass_end()
    probe.wait_for(lambda: len(probe.messages('reference')) > 5)
    c0, w0 = cpu_seconds(pid), time.monotonic()
    time.sleep(window)
    c1, w1 = cpu_seconds(pid), time.monotonic()
    arr = probe.arrivals('reference')
    stamps = np.array([stamp_seconds(m.header.stamp) for _, m in arr])
    recv = np.array([a for a, _ in arr])
    period = 1.0 / rate
    achieved = (len(stamps) - 1) / (stamps[-1] - stamps[0])
    return (achieved, np.abs(np.diff(stamps) - period), np.abs(np.diff(recv) - period),
            (c1 - c0) / (w1 - w0))


def main():
    """Print the figures."""
    ros = RosFixture()
    results = {}
    try:
        for rate in (50.0, 100.0):
            ns = f'/bench{int(rate)}'
            proc = start(ns, rate)
            if rate == 50.0:
                for raw in (True, False):
                    client = ros.add(PathClient(ros.context, ns, raw))
                    results['latency', raw] = measure_latency(client)
                    ros.remove(client)
                time.sleep(12.0)  # let the last turn finish before streaming
            probe = ros.add(Probe(ros.context, namespace=ns, name='bench_probe'))
            try:
                assert probe.wait_for_subscriber(timeout=30), 'planner did not start'
                time.sleep(0.5)
                results[rate] = measure_stream(probe, proc.pid, rate)
            finally:
                ros.remove(probe)
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=20)
    finally:
        ros.close()
    for raw, what in ((True, 'serialized (as a C++ consumer)'),
                      (False, 'deserialized into rclpy objects')):
        lat = results['latency', raw]
        print(f'pass_end -> turn_path latency, {what}: p50 {pct(lat, 50):.2f} ms, '
              f'p99 {pct(lat, 99):.2f} ms  (n={len(lat)}; target p99 < 5 ms)')
    for rate in (50.0, 100.0):
        achieved, jit_stamp, jit_recv, cpu = results[rate]
        print(f'{rate:5.0f} Hz: achieved {achieved:.3f} Hz ({(achieved / rate - 1) * 100:+.3f} %, '
              f'target within 1 %); jitter from stamps p50 {pct(jit_stamp, 50):.3f} ms, '
              f'p99 {pct(jit_stamp, 99):.3f} ms; at the receiver p50 {pct(jit_recv, 50):.3f} '
              f'ms, p99 {pct(jit_recv, 99):.3f} ms; planner CPU {cpu * 100:.1f} % of a core')
    print('targets: jitter p99 < 2 ms at 100 Hz; CPU < 10 % of a core at 100 Hz')


if __name__ == '__main__':
    main()
