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
The planner's CPU while it streams, against a bare rclpy node doing only the publishing.

Both run at once as their own processes, on the same executor, at the same
control rate, for the same window, so that the machine's load is the same
for both and their ratio is a figure of the planner's own work.  The bare
node (``BareStream``) has the planner's setpoint publishers (a Float64 per
steered wheel, the commands array, the reference twist and ackermann_cmd when
ackermann_msgs is there) with the same QoS and one timer, and publishes fresh
messages of the same types at every tick; what the planner adds is following
the turn.  Each node has the same consumer, a probe subscribing to every
topic the planner publishes: a reliable writer with a matched reader in
another process sends, and takes acknowledgements, in its own process, which
costs a 100 Hz stream about as much as rclpy's whole executor; a bare node
publishing to nobody does none of that (``--bare-unheard`` measures it so, as
this benchmark did before: then the ratio is mostly that delivery).  Each
executor rclpy offers is measured, so that the nodes' choice rests on
figures.  CPU is user + system time from /proc over the window.

``--odometry`` measures the planner as it runs on a real machine: following
odometry (``follow.odometry``, with the default online identification and
speed governor), from ``OdometryPlayback``, a machine exactly on the plan
at 50 Hz; the bare node subscribes to the same odometry.  Without it the
planner streams by time, as it does by default.  On a machine loaded past
its cores the playback (in this process) can fall behind by more than
follow.odom_timeout, and the planner then rightly aborts the turn.

Each executor is measured over ``--windows`` windows (3), each a turn started
anew by a fresh pass end; every window's shares are printed, and the median
ratio is the figure (one 10 s window's ratio moved by 0.1 from run to run).

Run: ``make bench`` (or, with the Makefile's environment,
``python bench/bench_cpu.py [--rate HZ] [--window S] [--windows N] [--odometry]``).
"""

import argparse
import os
import pathlib
import signal
import statistics
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / 'test')]
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % 100 + 1))
os.environ.setdefault('ROS_LOG_DIR', str(ROOT / 'log' / 'ros'))

from geometry_msgs.msg import TwistStamped  # noqa: E402
from nav_msgs.msg import Odometry  # noqa: E402
from rclpy.event_handler import PublisherEventCallbacks  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import Float64, Float64MultiArray, Header  # noqa: E402
import yaml  # noqa: E402

from headland_turns.core import config  # noqa: E402
from headland_turns.core.plan import plan_turn  # noqa: E402
from headland_turns.ros import interface, messages  # noqa: E402
from bench_node import cpu_seconds  # noqa: E402 - this directory is on the path
from ros_harness import odometry, Probe, RosFixture  # noqa: E402

EXECUTORS = ('single', 'events')


class BareStream(Node):
    """The planner's setpoint publishers and timer, publishing constants: the floor."""

    def __init__(self):
        super().__init__('bare_stream')
        rate = self.declare_parameter('rate', 100.0).value
        quiet = PublisherEventCallbacks(use_default_callbacks=False)

        def pub(msg_type, topic):
            return self.create_publisher(msg_type, topic, interface.STREAM,
                                         event_callbacks=quiet)
        self._wheels = [pub(Float64, t) for t in interface.WHEEL_TOPICS.values()]
        self._cmd = pub(Float64MultiArray, interface.COMMANDS)
        self._ref = pub(TwistStamped, interface.REFERENCE)
        self._ack = (None if messages.AckermannDriveStamped is None
                     else pub(messages.AckermannDriveStamped, interface.ACKERMANN))
        if self.declare_parameter('odometry', False).value:
            # The planner's odom subscription, its message kept and unused.
            self._odom = None
            self.create_subscription(Odometry, interface.ODOM, self._on_odom, interface.DEFAULT)
        self.create_timer(1.0 / rate, self._tick)

    def _on_odom(self, msg):
        self._odom = msg

    def _tick(self):
        header = Header(stamp=self.get_clock().now().to_msg(), frame_id='base_link')
        values = (0.1, 0.2, -0.1, -0.2)
        for pub, value in zip(self._wheels, values):
            pub.publish(messages.float64(value))
        self._cmd.publish(messages.commands(values))
        self._ref.publish(messages.reference(header, 2.0, 0.1))
        if self._ack is not None:
            self._ack.publish(messages.ackermann(header, 0.1, 0.0, 2.0))


def _child(which, executor, args):
    """Run the planner or the bare node on ``executor`` (this script, as a child)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from headland_turns.ros import entry
    from headland_turns.ros.planner import PlannerNode
    node = PlannerNode if which == 'planner' else BareStream
    cls = SingleThreadedExecutor if executor == 'single' else EventsExecutor
    entry.run_node(node, which, args, executor_class=cls)


#: The planner's parameters over config/planner.yaml: a turn longer than the window.
PLANNER = {'pass_end.min_interval': 0.0, 'turn.side': 'left', 'turn.width': 40.0}


def _start(which, executor, namespace, rate, odometry):
    ros_args = ['--ros-args', '-r', f'__ns:={namespace}']
    if which == 'planner':
        params = {**PLANNER, 'stream.control_rate': rate, 'follow.odometry': odometry}
        ros_args += ['--params-file', str(ROOT / 'config' / 'planner.yaml')]
        for name, value in params.items():
            text = str(value).lower() if isinstance(value, bool) else value
            ros_args += ['-p', f'{name}:={text}']
    else:
        ros_args += ['-p', f'rate:={rate}', '-p', f'odometry:={str(odometry).lower()}']
    return subprocess.Popen([sys.executable, __file__, '--child', which, executor] + ros_args,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


class OdometryPlayback(Node):
    """
    A machine exactly on the planned turn: its odometry, at 50 Hz, to both nodes.

    Before the pass end it stands at the turn's start; from then on it is
    where the plan puts it (the turn of ``PLANNER``, placed at the pass end
    the probe sends, the origin of map).  The planner follows it by
    odometry, identifying lag and grip as on a real machine; the bare node
    takes the same messages.
    """

    def __init__(self, context, namespaces):
        super().__init__('cpu_odometry', context=context)
        with open(ROOT / 'config' / 'planner.yaml', encoding='utf-8') as f:
            values = config.node_parameters(yaml.safe_load(f))
        settings = config.settings_from(config.with_defaults({**values, **PLANNER}))
        self.turn = plan_turn(config.request(settings, 'left'))
        self.pass_end_ns = None
        self._pubs = [self.create_publisher(Odometry, f'{ns}/{interface.ODOM}',
                                            interface.DEFAULT) for ns in namespaces]
        self.create_timer(0.02, self._tick)

    def _tick(self):
        now = self.get_clock().now()
        t = 0.0 if self.pass_end_ns is None else (now.nanoseconds - self.pass_end_ns) * 1e-9
        at = self.turn.at_s(self.turn.speed * t)
        msg = odometry(at.x[0], at.y[0], at.heading[0], self.turn.speed, 'map', now.to_msg())
        msg.twist.twist.angular.z = float(at.kappa[0]) * self.turn.speed
        for pub in self._pubs:
            pub.publish(msg)


def measure(ros, executor, rate, window, bare_heard=True, odometry=False, windows=1):
    """
    Return [(planner CPU share, bare node CPU share)], one per window, at ``rate`` on ``executor``.

    Each window starts a turn anew (a fresh pass end, its stream running) so
    that it streams all through, however many windows.
    """
    ns = f'/cpu_{executor}'
    planner = _start('planner', executor, ns + '/planner', rate, odometry)
    bare = _start('bare', executor, ns + '/bare', rate, odometry)
    machine = (ros.add(OdometryPlayback(ros.context, [ns + '/planner', ns + '/bare']))
               if odometry else None)
    probe = ros.add(Probe(ros.context, namespace=ns + '/planner', name='cpu_probe'))
    # The bare node's consumer: the same subscriptions, in its namespace.
    listener = (ros.add(Probe(ros.context, namespace=ns + '/bare', name='cpu_listener'))
                if bare_heard else None)
    shares = []
    try:
        if listener is not None:
            assert listener.wait_for(
                lambda: listener.count_publishers(f'{ns}/bare/{interface.REFERENCE}') > 0,
                timeout=30), 'bare node did not start'
        assert probe.wait_for_subscriber(timeout=30), 'planner did not start'
        time.sleep(1.0)
        for _ in range(windows):
            shares.append(_window(probe, machine, (planner.pid, bare.pid), window))
    finally:
        ros.remove(probe)
        for node in (listener, machine):
            if node is not None:
                ros.remove(node)
        for proc in (planner, bare):
            proc.send_signal(signal.SIGINT)
        for proc in (planner, bare):
            proc.wait(timeout=20)
    return shares


def _window(probe, machine, pids, window):
    """Start a turn, let it stream, and return both processes' CPU shares over ``window`` s."""
    if machine is not None:
        # Back at the turn's start, and the planner told so, before the pass end.
        machine.pass_end_ns = None
        time.sleep(0.2)
        machine.pass_end_ns = machine.get_clock().now().nanoseconds
    seen, streamed = len(probe.events()), len(probe.messages('reference'))
    probe.send_pass_end()
    assert probe.wait_for(lambda: [e for e in probe.events()[seen:] if e['event'] == 'started']
                          ), f'the pass end started no turn: {probe.events()[seen:]}'
    assert probe.wait_for(lambda: len(probe.messages('reference')) > streamed + 10), 'no stream'
    c0 = [cpu_seconds(pid) for pid in pids]
    w0 = time.monotonic()
    time.sleep(window)
    c1 = [cpu_seconds(pid) for pid in pids]
    wall = time.monotonic() - w0
    ended = [e for e in probe.events()[seen:]
             if e['event'] in ('rejected', 'aborted', 'completed')]
    assert not ended, f'the turn did not stream through the window: {ended}'
    return (c1[0] - c0[0]) / wall, (c1[1] - c0[1]) / wall


def main():
    """Print the figures."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[1])
    parser.add_argument('--rate', type=float, default=100.0, help='control rate, Hz')
    parser.add_argument('--window', type=float, default=10.0,
                        help='measuring window, s (at most 20: one turn streams about 21 s)')
    parser.add_argument('--windows', type=int, default=3,
                        help='windows per executor, each a new turn (the median is the figure)')
    parser.add_argument('--bare-unheard', action='store_true',
                        help='no subscriber for the bare node (its messages go nowhere)')
    parser.add_argument('--odometry', action='store_true',
                        help='the planner follows a machine\'s odometry (follow.odometry, '
                        'identifying it: the default with odometry); both nodes take it')
    opts = parser.parse_args()
    ros = RosFixture()
    try:
        results = {ex: measure(ros, ex, opts.rate, opts.window, not opts.bare_unheard,
                               opts.odometry, opts.windows)
                   for ex in EXECUTORS}
    finally:
        ros.close()
    heard = ('the bare node publishing to nobody' if opts.bare_unheard
             else 'each node heard by the same probe')
    indexed = ('following odometry at 50 Hz' if opts.odometry
               else 'indexed by time (no odometry)')
    print(f'streaming at {opts.rate:g} Hz, {indexed}, {opts.windows} windows of '
          f'{opts.window:g} s per executor, both processes at once, {heard} (CPU is user + '
          'system time, % of one core)')
    for ex, shares in results.items():
        ratios = [planner / bare for planner, bare in shares]
        each = ', '.join(f'{p * 100:.1f} / {b * 100:.1f} % ({p / b:.2f})' for p, b in shares)
        print(f'  {ex:>6} executor: planner / bare node {each}; median ratio '
              f'{statistics.median(ratios):.2f} (target <= 1.3)')


if __name__ == '__main__':
    if len(sys.argv) > 3 and sys.argv[1] == '--child':
        _child(sys.argv[2], sys.argv[3], sys.argv[4:])
    else:
        main()
