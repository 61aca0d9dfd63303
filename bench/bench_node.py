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

- latency from publishing a pass-end pose to receiving its turn_path (p50,
  p95, p99), per executor of the planner, side by side in one run with a bare
  rclpy echo node (``Echo``: the same subscription and the same latched
  publisher on the same executor, publishing an already serialized Path of
  the planner's size at every pass end, no planning), the floor that DDS and
  process wake-ups set.  Each latency is split at the path's header stamp
  (the planner stamps it after planning, the echo at callback entry): send
  to stamp is delivery, wake-up and planning, stamp to receipt serializing,
  publishing and delivery back.  The receipt is taken twice: by the probe's
  middleware (rmw's received timestamp: what a C++ consumer would see) and
  in its rclpy callback (after the probe's own Python wake-up);
- the achieved stream rate and its period jitter at 50 and 100 Hz, from the
  setpoints' header stamps (the node's clock) and from their arrival times
  (the middleware's), the rate counting the setpoints the planner published
  by their sequence numbers, not those the probe kept up with;
- the planner process's CPU share while streaming, from /proc.

Run: ``make bench`` (or, with the Makefile's environment, ``python bench/bench_node.py
[--n 200] [--rounds 3] [--executors single,events] [--latency-only]``).
"""

import argparse
from dataclasses import dataclass
import os
import pathlib
import signal
import struct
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
from geometry_msgs.msg import TwistStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.experimental import EventsExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import QoSProfile, ReliabilityPolicy  # noqa: E402
from headland_turns.ros import interface  # noqa: E402
from headland_turns.ros.interface import LATCHED  # noqa: E402
from ros_harness import Probe, RosFixture  # noqa: E402

CLK_TCK = os.sysconf('SC_CLK_TCK')


def cpu_seconds(pid):
    """Return user + system CPU time of process ``pid``, s."""
    with open(f'/proc/{pid}/stat', encoding='ascii') as f:
        fields = f.read().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


EXECUTORS = {'single': SingleThreadedExecutor, 'events': EventsExecutor}
PARAMS = ROOT / 'config' / 'planner.yaml'


def start(namespace, rate, executor=None, which='planner'):
    """
    Start a planner (or ``which='echo'``) process streaming at ``rate`` Hz in ``namespace``.

    With ``executor`` ('single' or 'events') the node runs on that executor
    (through this script, as a child); without it the planner runs as its
    console script does.
    """
    ros_args = ['--ros-args', '--params-file', str(PARAMS), '-r', f'__ns:={namespace}',
                '-p', f'stream.control_rate:={rate}', '-p', 'pass_end.min_interval:=0.0',
                '-p', 'turn.side:=left']
    if executor is None:
        args = [sys.executable, '-m', 'headland_turns.ros.planner'] + ros_args
    else:
        args = [sys.executable, __file__, '--child', which, executor] + ros_args
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


class Echo(Node):
    """
    The floor: a pass end in, a Path of the planner's size out, no planning.

    The planner's pass_end subscription and latched turn_path publisher (same
    QoS, same quiet event callbacks); the path is the planner's own first
    turn serialized once at start, restamped at callback entry.
    """

    def __init__(self):
        super().__init__('planner')
        from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
        import yaml
        from headland_turns.core import config
        from headland_turns.core.frames import Pose2D
        from headland_turns.core.plan import plan_turn
        from headland_turns.ros import messages
        from std_msgs.msg import Header
        with open(PARAMS, encoding='utf-8') as f:
            values = config.node_parameters(yaml.safe_load(f))
        settings = config.settings_from(config.with_defaults(values))
        turn = plan_turn(config.request(settings, 'left'))
        self._cdr = messages.path_cdr(turn, Pose2D(0.0, 0.0, 0.0), Header(frame_id='map'),
                                      settings.path_spacing)
        self._restamped = messages.restamped
        self._pub = self.create_publisher(
            Path, interface.TURN_PATH, LATCHED,
            event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))
        self.create_subscription(
            PoseStamped, interface.PASS_END, self._on_pass_end, interface.DEFAULT,
            event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False))

    def _on_pass_end(self, msg):
        self._pub.publish(self._restamped(self._cdr, self.get_clock().now().to_msg()))


def _child(which, executor, args):
    """Run the planner or the echo on ``executor`` (this script, as a child)."""
    from headland_turns.ros import entry
    from headland_turns.ros.planner import PlannerNode
    entry.run_node(PlannerNode if which == 'planner' else Echo, which, args,
                   executor_class=EXECUTORS[executor])


def pct(values, q):
    """Return the q-th percentile of ``values`` in ms."""
    return float(np.percentile(values, q)) * 1e3


class PathClient(Node):
    """
    A consumer of the turn only, as a Nav2 controller would be: pass ends out, paths in.

    With ``raw`` it takes the serialized path without turning it into Python
    objects (3.5 ms for 246 poses in rclpy), which is closer to what a C++
    consumer such as Nav2 or RViz sees; it then reads the path's header
    stamp from the bytes (CDR: the stamp follows the 4-byte encapsulation).
    """

    def __init__(self, context, namespace, raw):
        super().__init__('bench_path_client', namespace=namespace, context=context)
        self.pub = self.create_publisher(PoseStamped, 'pass_end', 10)
        self.arrivals = []
        self.arrived = threading.Event()
        self.raw = raw
        self.create_subscription(Path, 'turn_path', self._on_path, LATCHED, raw=raw)

    def _on_path(self, msg, info):
        now = time.time()
        if self.raw:
            sec, nanosec = struct.unpack_from('<iI', msg, 4)
        else:
            sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
        # The middleware's own receipt time (the system clock, as time.time):
        # when the path reached this process, before its executor woke.
        self.arrivals.append((now, sec + nanosec * 1e-9, info['received_timestamp'] * 1e-9))
        self.arrived.set()

    def wait_matched(self, timeout=30.0):
        """Wait until the node under test has matched our pass_end publisher."""
        deadline = time.monotonic() + timeout
        while self.pub.get_subscription_count() == 0 and time.monotonic() < deadline:
            time.sleep(0.05)
        return self.pub.get_subscription_count() > 0

    def send(self, i):
        """
        Publish pass end ``i`` and wait for its path; return its times, or None.

        (send, stamp, receipt in the callback, receipt by the middleware):
        wall-clock times (time.time, the clock ROS stamps with), s.  The pass
        end's own stamp is zero, so the planner stamps the path itself.
        """
        before = len(self.arrivals)
        self.arrived.clear()
        msg = PoseStamped()
        msg.header.frame_id = 'map'
        msg.pose.position.x = float(i)
        msg.pose.orientation.w = 1.0
        t0 = time.time()
        self.pub.publish(msg)
        # Block on an event, not a polling loop: polling would hold the GIL
        # that the executor thread needs to deliver the path.
        self.arrived.wait(timeout=5)
        if len(self.arrivals) > before:
            received, stamp, taken = self.arrivals[-1]
            return t0, stamp, received, taken
        return None


class Receiver:
    """
    The bench's receiving side: its own context and executor, with only the clients on it.

    Not the test fixture's executor, which also spins its keeper node and
    wakes every 50 ms: the receiver's own wake-ups would be counted as the
    planner's latency.  rclpy's SingleThreadedExecutor, spun without a
    timeout; its EventsExecutor delivered no serialized (raw) message here.
    """

    def __init__(self):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.nodes = []
        self._thread = threading.Thread(target=self._spin, daemon=True)

    def _spin(self):
        try:
            self.executor.spin()
        except Exception:  # noqa: BLE001 - the context shut down under it
            pass

    def add(self, node):
        """Spin ``node`` once started."""
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def start(self):
        """Start spinning, in a thread of its own."""
        self._thread.start()

    def close(self):
        """Destroy the nodes and shut the context down."""
        rclpy.try_shutdown(context=self.context)
        self._thread.join(timeout=5)
        for node in self.nodes:
            node.destroy_node()


def measure_latency(clients, n, period=0.1):
    """
    Send ``n`` pass ends to each of ``clients`` in turn, ``period`` s apart; return their times.

    Interleaved, so that every node under test sees the same load. Returns
    {name: array of (send, stamp, receipt)}.
    """
    for client in clients.values():
        assert client.wait_matched(), f'{client.get_namespace()} did not start'
    time.sleep(0.5)
    out = {name: [] for name in clients}
    for i in range(n):
        for name, client in clients.items():
            times = client.send(i)
            if times is not None:
                out[name].append(times)
            time.sleep(period / len(clients))
    return {name: np.array(times) for name, times in out.items()}


def describe_latency(name, times):
    """
    Print the latency's percentiles and its split at the path's stamp.

    Two receipts: by the receiving process's middleware (rmw's received
    timestamp, which a C++ consumer such as Nav2 would see within tens of
    microseconds) and in its rclpy callback (after this Python executor's own
    wake-up, the bench's cost, not the planner's).
    """
    total, taken = times[:, 2] - times[:, 0], times[:, 3] - times[:, 0]
    inward, outward = times[:, 1] - times[:, 0], times[:, 3] - times[:, 1]
    print(f'  {name:<18} received p50 {pct(taken, 50):5.2f}  p95 {pct(taken, 95):5.2f}  '
          f'p99 {pct(taken, 99):5.2f}  max {pct(taken, 100):5.2f} ms;  in the callback '
          f'p50 {pct(total, 50):5.2f}  p95 {pct(total, 95):5.2f}  p99 {pct(total, 99):5.2f} '
          f'ms  (n={len(total)}); send->stamp p50 {pct(inward, 50):.2f} '
          f'p99 {pct(inward, 99):.2f}, stamp->received p50 {pct(outward, 50):.2f} '
          f'p99 {pct(outward, 99):.2f}')


def latency_round(executors, n, rate=50.0):
    """Measure the planner and the echo on each executor, side by side; print them."""
    results = {}
    for ex in executors:
        procs = {'planner': start(f'/lat_{ex}_planner', rate, ex, 'planner'),
                 'echo': start(f'/lat_{ex}_echo', rate, ex, 'echo')}
        rx = Receiver()
        try:
            clients = {f'{which} ({ex})': rx.add(PathClient(rx.context, f'/lat_{ex}_{which}',
                                                            True))
                       for which in procs}
            rx.start()
            results.update(measure_latency(clients, n))
        finally:
            rx.close()
            for proc in procs.values():
                proc.send_signal(signal.SIGINT)
            for proc in procs.values():
                proc.wait(timeout=20)
    return results


class StreamMeter(Node):
    """
    The stream as it left the planner: each reference setpoint's stamp and sequence number.

    A raw subscription with the message info: the publication sequence
    number counts what the planner published, so a setpoint this process
    was too slow to take is told from a tick the planner did not make (a
    loaded receiver's losses once read as a slow stream), and the
    middleware's receipt time is free of this process's own wake-ups.
    """

    def __init__(self, context, namespace):
        super().__init__('bench_stream_meter', namespace=namespace, context=context)
        self.lock = threading.Lock()
        self.records = []
        self.create_subscription(TwistStamped, interface.REFERENCE, self._on_reference,
                                 QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE),
                                 raw=True)

    def _on_reference(self, msg, info):
        sec, nanosec = struct.unpack_from('<iI', msg, 4)
        with self.lock:
            self.records.append((info['publication_sequence_number'], sec + nanosec * 1e-9,
                                 info['received_timestamp'] * 1e-9))

    def window(self):
        """Return (sequence numbers, stamps s, receipts s) of the setpoints so far, in order."""
        with self.lock:
            records = sorted(self.records)
        return tuple(np.array(column) for column in zip(*records))


@dataclass(frozen=True)
class StreamFigures:
    """One stream's figures: rate (Hz), jitter arrays (s), CPU share, setpoints lost here."""

    achieved: float
    jitter_stamps: np.ndarray
    jitter_receipts: np.ndarray
    cpu: float
    lost: int


def measure_stream(probe, meter, pid, rate, window=8.0):
    """
    Stream one turn; return its figures (``StreamFigures``).

    The rate is the planner's: setpoints published (by sequence number) over
    the time their stamps span; jitter is taken between consecutive
    setpoints only; ``lost`` counts those published that this process never
    received.
    """
    probe.clear()
    probe.send_pass_end()
    probe.wait_for(lambda: len(probe.messages('reference')) > 5)
    with meter.lock:
        meter.records.clear()
    c0, w0 = cpu_seconds(pid), time.monotonic()
    time.sleep(window)
    c1, w1 = cpu_seconds(pid), time.monotonic()
    seq, stamps, recv = meter.window()
    period = 1.0 / rate
    consecutive = np.diff(seq) == 1
    return StreamFigures(
        achieved=(seq[-1] - seq[0]) / (stamps[-1] - stamps[0]),
        jitter_stamps=np.abs(np.diff(stamps) - period)[consecutive],
        jitter_receipts=np.abs(np.diff(recv) - period)[consecutive],
        cpu=(c1 - c0) / (w1 - w0), lost=int(seq[-1] - seq[0] + 1 - len(seq)))


def main():
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--n', type=int, default=200, help='pass ends per node and round')
    parser.add_argument('--rounds', type=int, default=1, help='latency rounds')
    parser.add_argument('--executors', default='single,events',
                        help='executors of the nodes under test, comma separated')
    parser.add_argument('--latency-only', action='store_true', help='skip the stream figures')
    opts = parser.parse_args()
    executors = opts.executors.split(',')
    for r in range(opts.rounds):
        load = os.getloadavg()[0]
        results = latency_round(executors, opts.n)
        print(f'pass_end -> turn_path latency, round {r + 1}, serialized path (as a C++ '
              f'consumer), load {load:.2f} -> '
              f'{os.getloadavg()[0]:.2f} (target p99 < 5 ms):')
        for name, times in results.items():
            describe_latency(name, times)
    if opts.latency_only:
        return
    ros = RosFixture()
    results = {}
    try:
        for rate in (50.0, 100.0):
            ns = f'/bench{int(rate)}'
            proc = start(ns, rate)
            probe = ros.add(Probe(ros.context, namespace=ns, name='bench_probe'))
            meter = ros.add(StreamMeter(ros.context, ns))
            try:
                assert probe.wait_for_subscriber(timeout=30), 'planner did not start'
                time.sleep(0.5)
                results[rate] = measure_stream(probe, meter, proc.pid, rate)
            finally:
                ros.remove(meter)
                ros.remove(probe)
                proc.send_signal(signal.SIGINT)
                proc.wait(timeout=20)
    finally:
        ros.close()
    for rate in (50.0, 100.0):
        f = results[rate]
        print(f'{rate:5.0f} Hz: achieved {f.achieved:.3f} Hz '
              f'({(f.achieved / rate - 1) * 100:+.3f} %, target within 1 %); jitter from '
              f'stamps p50 {pct(f.jitter_stamps, 50):.3f} ms, p99 {pct(f.jitter_stamps, 99):.3f} '
              f'ms; at the receiver p50 {pct(f.jitter_receipts, 50):.3f} ms, p99 '
              f'{pct(f.jitter_receipts, 99):.3f} ms; {f.lost} setpoints not received here; '
              f'planner CPU {f.cpu * 100:.1f} % of a core')
    print('targets: rate within 1 %, jitter p99 < 2 ms at 100 Hz; CPU: at most 1.3 times a '
          'bare node\'s, side by side (bench_cpu.py)')


if __name__ == '__main__':
    if len(sys.argv) > 3 and sys.argv[1] == '--child':
        _child(sys.argv[2], sys.argv[3], sys.argv[4:])
    else:
        main()
