"""
The field demo (``make run``): the planner and the simulated tractor work a small field.

``python -m headland_turns.field_demo`` starts the planner and the ``field_sim``
simulator as two processes with the parameter files in ``config/``, in sim
time by default (the simulator publishes ``/clock``, the planner runs with
``use_sim_time``), so the field is worked faster than real time and the result
does not depend on the machine's load.  It prints a progress line per turn,
then a table per turn (type, side, width, duration, and the lateral and heading
error where the next pass starts) and ``worst closing error: <m> m, <deg> deg``,
writes a top view of the field (planned turns and the driven track) as a PNG,
stops both processes with Ctrl-C (SIGINT) and exits 0, or 1 if anything
failed.  The processes' logs go beside the PNG.  Options override the files.
"""

import argparse
import json
import math
import os
import pathlib
import signal
import subprocess
import sys
import time

import matplotlib

matplotlib.use('Agg')

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from headland_turns.core.plan import TURN_KINDS  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]
EVENT_DEPTH = 100


def config_dir() -> pathlib.Path:
    """Return the directory of planner.yaml and field_sim.yaml (source tree, else installed)."""
    here = ROOT / 'config'
    if (here / 'field_sim.yaml').is_file():
        return here
    from ament_index_python.packages import get_package_share_directory
    return pathlib.Path(get_package_share_directory('headland_turns')) / 'config'


def parse_args(argv=None):
    """Parse the command line; every option left out keeps the parameter files' value."""
    p = argparse.ArgumentParser(prog='python -m headland_turns.field_demo',
                                description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--passes', type=int, help='straight passes (default: field_sim.yaml, 6)')
    p.add_argument('--pass-length', type=float, help='length of each pass, m')
    p.add_argument('--turn', choices=TURN_KINDS, help='turn type (default: planner.yaml)')
    p.add_argument('--width', type=float, help='working width, m')
    p.add_argument('--model', choices=('I', 'II'), help='steering model of planner and tractor')
    p.add_argument('--lag', type=float, help='steering actuator time constant, s (0: ideal)')
    p.add_argument('--max-rate', type=float, help='steering actuator rate limit, rad/s')
    p.add_argument('--real-time', action='store_true',
                   help='use the wall clock instead of sim time (takes the simulated time)')
    p.add_argument('--rtf', type=float, help='sim time: at most this many times real time')
    p.add_argument('--out', default='out/field_demo.png', help='PNG of the field (default: '
                   '%(default)s); the logs go beside it')
    p.add_argument('--namespace', default='/field_demo', help='namespace of both nodes')
    p.add_argument('--timeout', type=float, default=120.0, help='give up after this many s')
    args = p.parse_args(argv)
    for name in ('passes', 'pass_length', 'width', 'lag', 'max_rate', 'rtf', 'timeout'):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value >= 0):
            p.error(f'--{name.replace("_", "-")} must be a finite number >= 0, got {value!r}')
    return args


def _float(value) -> str:
    # A ROS parameter typed double must be written as one: 8 would be an integer.
    return repr(float(value))


def commands(args, config: pathlib.Path) -> tuple:
    """Return the planner's and the simulator's command lines."""
    sim_time = 'false' if args.real_time else 'true'
    planner = [sys.executable, '-m', 'headland_turns.node', '--ros-args',
               '--params-file', str(config / 'planner.yaml'), '-r', f'__ns:={args.namespace}',
               '-p', f'use_sim_time:={sim_time}']
    sim = [sys.executable, '-m', 'headland_turns.field_sim', '--ros-args',
           '--params-file', str(config / 'planner.yaml'),
           '--params-file', str(config / 'field_sim.yaml'), '-r', f'__ns:={args.namespace}',
           '-p', f'sim.publish_clock:={sim_time}', '-p', 'sim.wait_for_observer:=true']
    shared = []
    if args.model:
        shared.append(f'vehicle.model:={args.model}')
    if args.turn:
        planner += ['-p', f'turn.type:={args.turn}']
    if args.width is not None:
        planner += ['-p', f'turn.width:={_float(args.width)}']
    for name, value in (('field.passes', args.passes), ('field.pass_length', args.pass_length),
                        ('actuator.time_constant', args.lag),
                        ('actuator.max_rate', args.max_rate),
                        ('sim.real_time_factor', args.rtf)):
        if value is not None:
            text = str(int(value)) if name == 'field.passes' else _float(value)
            sim += ['-p', f'{name}:={text}']
    for item in shared:
        planner += ['-p', item]
        sim += ['-p', item]
    return planner, sim


def _default_sigint():
    # A shell starts background jobs with SIGINT ignored, and Python keeps an
    # ignored SIGINT ignored: give the children the Ctrl-C a terminal would.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def child_environment() -> dict:
    """Return the children's environment: loopback DDS, logs in the tree, this package."""
    env = os.environ.copy()
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
    env.setdefault('AMENT_PREFIX_PATH', sys.prefix)
    if (ROOT / 'config' / 'field_sim.yaml').is_file():   # run from the source tree
        env.setdefault('ROS_LOG_DIR', str(ROOT / 'log' / 'ros'))
        parts = [p for p in env.get('PYTHONPATH', '').split(os.pathsep) if p]
        if str(ROOT) not in parts:
            env['PYTHONPATH'] = os.pathsep.join([str(ROOT)] + parts)
    return env


def start(cmd, log_path: pathlib.Path, env):
    """Start ``cmd`` with its output in ``log_path``; return the process."""
    log = open(log_path, 'w', encoding='utf-8')  # noqa: SIM115 - closed by stop()
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                            preexec_fn=_default_sigint)
    proc.log = log
    return proc


def stop(proc, timeout=15.0) -> int:
    """Stop ``proc`` with Ctrl-C (SIGINT), kill it if it hangs; return its exit status."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    proc.log.close()
    return proc.returncode


def tail(path: pathlib.Path, lines=15) -> str:
    """Return the last ``lines`` lines of a log file."""
    try:
        return '\n'.join(path.read_text(encoding='utf-8', errors='replace').splitlines()[-lines:])
    except OSError:
        return ''


def format_table(results) -> str:
    """Build the per-turn table: type, side, width, duration, lateral and heading error."""
    head = (f'{"turn":>4}  {"type":<16} {"side":<5} {"width":>7} {"duration":>9} '
            f'{"lateral":>10} {"heading":>11}')
    lines = [head, f'{"":>4}  {"":<16} {"":<5} {"[m]":>7} {"[s]":>9} {"[mm]":>10} {"[deg]":>11}']
    for r in results:
        lines.append(f'{r["turn_number"]:>4}  {r["turn"]:<16} {r["side"]:<5} '
                     f'{r["width"]:>7.2f} {r["duration"]:>9.2f} '
                     f'{r["lateral_error"] * 1e3:>+10.3f} '
                     f'{math.degrees(r["heading_error"]):>+11.5f}')
    return '\n'.join(lines)


def worst(results) -> tuple:
    """Return the largest |lateral error| (m) and |heading error| (deg) over the turns."""
    lateral = max((abs(r['lateral_error']) for r in results), default=0.0)
    heading = max((abs(r['heading_error']) for r in results), default=0.0)
    return lateral, math.degrees(heading)


def worst_line(results) -> str:
    """Return the summary line, ``worst closing error: <m> m, <deg> deg``."""
    lateral, heading = worst(results)
    return f'worst closing error: {lateral:.6f} m, {heading:.5f} deg'


def plot_field(path, track, turn_paths, results, title):
    """Write the top view: driven track, planned turns, pass ends and next-pass starts."""
    fig = plt.figure(figsize=(11, 7.5), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, height_ratios=[2.2, 1])
    ax = fig.add_subplot(grid[0, :])
    for i, xy in enumerate(turn_paths):
        ax.plot(xy[:, 0], xy[:, 1], '-', color='tab:orange', lw=4, alpha=0.45,
                label='planned turns (turn_path)' if i == 0 else None)
    if len(track):
        ax.plot(track[:, 0], track[:, 1], 'k-', lw=1.0, label='driven track (sim_pose)')
        ax.plot(track[0, 0], track[0, 1], 'o', color='tab:green', ms=7, label='start')
    for i, r in enumerate(results):
        px, py, _ = r['pass_end']
        sx, sy, _ = r['next_pass_start']
        ax.plot(px, py, 's', color='tab:blue', ms=5, label='pass end' if i == 0 else None)
        ax.plot(sx, sy, 'x', color='tab:red', ms=8, mew=2,
                label='next pass starts' if i == 0 else None)
        ax.annotate(f'{r["turn_number"]}', (px, py), textcoords='offset points',
                    xytext=(6, -12), fontsize=9, color='tab:blue')
    ax.set(aspect='equal', xlabel='x [m] (odom)', ylabel='y [m] (odom)', title=title)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, loc='upper center', ncols=5, bbox_to_anchor=(0.5, -0.12))
    numbers = [r['turn_number'] for r in results]
    lat = fig.add_subplot(grid[1, 0])
    lat.bar(numbers, [r['lateral_error'] * 1e3 for r in results], color='tab:purple')
    lat.set(xlabel='turn', ylabel='lateral error [mm]', title='closing error: lateral')
    head = fig.add_subplot(grid[1, 1])
    head.bar(numbers, [math.degrees(r['heading_error']) for r in results], color='tab:cyan')
    head.set(xlabel='turn', ylabel='heading error [deg]', title='closing error: heading')
    for a in (lat, head):
        a.axhline(0.0, color='k', lw=0.6)
        a.set_xticks(numbers)
        a.grid(True, axis='y', alpha=0.3)
    fig.savefig(path, dpi=90)
    plt.close(fig)


class _Observer:
    """The runner's node: the simulator's events, its track and the planned turns."""

    def __init__(self, namespace):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('field_demo', namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        latched = QoSProfile(depth=EVENT_DEPTH, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.events, self.track, self.paths = [], [], []
        self.node.create_subscription(
            String, 'sim_status', lambda m: self.events.append(json.loads(m.data)), latched)
        self._paths = self.node.create_subscription(
            Path, 'turn_path', lambda m: self.paths.append(
                np.array([(p.pose.position.x, p.pose.position.y) for p in m.poses])),
            QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL))
        self._track = None
        self._track_args = (PoseStamped, 'sim_pose', QoSProfile(
            depth=10000, reliability=ReliabilityPolicy.RELIABLE))

    def follow_track(self) -> bool:
        """
        Subscribe to sim_pose once the planner's turn_path is matched; tell whether done.

        The simulator (``sim.wait_for_observer``) drives only once sim_pose has
        a subscriber, so every turn_path and every pose arrive here.
        """
        if self._track is None and self._paths.get_publisher_count() > 0:
            msg_type, topic, qos = self._track_args
            self._track = self.node.create_subscription(
                msg_type, topic,
                lambda m: self.track.append((m.pose.position.x, m.pose.position.y)), qos)
        return self._track is not None

    def spin(self, seconds):
        """Process messages for about ``seconds``."""
        self.executor.spin_once(timeout_sec=seconds)

    def close(self):
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def progress(event, ready) -> str:
    """Return the progress line for a sim_status event ('' for none)."""
    kind = event['event']
    if kind == 'ready':
        lag, rate = event['actuator']['time_constant'], event['actuator']['max_rate']
        act = ', '.join(([f'actuator lag {lag:g} s'] if lag else [])
                        + ([f'rate limit {rate:g} rad/s'] if rate is not None else []))
        return (f'connected: model {event["model"]}, {event["passes"]} passes of '
                f'{event["pass_length"]:g} m at {event["speed"]:.4g} m/s, '
                f'{act or "ideal actuator"}, {event["clock"]} time')
    if kind != 'turn':
        return ''
    line = (f'turn {event["turn_number"]}/{ready["passes"] - 1}: {event["turn"]} to the '
            f'{event["side"]}, closing error {event["lateral_error"] * 1e3:+.3f} mm, '
            f'{math.degrees(event["heading_error"]):+.5f} deg')
    if event['max_setpoint_gap'] > 2.0 / ready['control_rate']:
        line += (f'\n        (the stream stalled: a setpoint was held '
                 f'{event["max_setpoint_gap"]:.3f} s; wall time depends on the load)')
    return line


def run(args) -> int:
    """Run the demo; return the exit status."""
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    env = child_environment()
    for name in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_LOG_DIR', 'AMENT_PREFIX_PATH'):
        if name in env:
            os.environ[name] = env[name]   # this process's node too
    planner_cmd, sim_cmd = commands(args, config_dir())
    logs = out.parent / 'field_demo_planner.log', out.parent / 'field_demo_sim.log'
    clock = 'wall time' if args.real_time else 'sim time'
    print(f'field demo: starting the planner and the simulator ({clock}), '
          f'namespace {args.namespace}', flush=True)
    t0 = time.monotonic()
    observer = _Observer(args.namespace)
    procs = [start(planner_cmd, logs[0], env), start(sim_cmd, logs[1], env)]
    failure = None
    seen = 0
    ready = done = None
    try:
        while done is None and failure is None:
            observer.spin(0.05)
            observer.follow_track()
            for event in observer.events[seen:]:
                seen += 1
                kind = event['event']
                ready = event if kind == 'ready' else ready
                done = event if kind == 'field_done' else done
                if kind == 'failed':
                    failure = f'the simulator failed: {event["reason"]}'
                line = progress(event, ready)
                if line:
                    print(f'[{time.monotonic() - t0:5.1f} s] {line}', flush=True)
            for name, proc, log in zip(('planner', 'simulator'), procs, logs):
                if proc.poll() is not None and failure is None and done is None:
                    failure = f'the {name} exited with status {proc.returncode}:\n{tail(log)}'
            if time.monotonic() - t0 > args.timeout and failure is None and done is None:
                failure = f'no result within {args.timeout:g} s (see {logs[0]}, {logs[1]})'
        if done is not None:
            # The last poses and paths are still in flight.
            end = time.monotonic() + 0.3
            while time.monotonic() < end:
                observer.spin(0.05)
    finally:
        codes = [stop(proc) for proc in procs]
        observer.close()
    if failure is not None:
        print(f'field demo FAILED: {failure}', file=sys.stderr, flush=True)
        return 1
    results = [e for e in observer.events if e['event'] == 'turn']
    wall = time.monotonic() - t0
    print(flush=True)
    print(format_table(results))
    print(worst_line(results))
    lateral, heading = worst(results)
    kinds = sorted({r['turn'] for r in results})
    title = (f'{done["passes"]} passes, {len(results)} turns ({", ".join(kinds)}), model '
             f'{ready["model"]}: worst closing error {lateral * 1e3:.3g} mm, {heading:.2g} deg')
    plot_field(out, np.array(observer.track).reshape(-1, 2), observer.paths, results, title)
    print(f'{done["sim_time"]:.1f} s of field work simulated in {wall:.1f} s; '
          f'the field: {out}', flush=True)
    bad = [(log.name, code) for log, code in zip(logs, codes) if code != 0]
    if bad:
        print(f'field demo FAILED: a process did not exit cleanly: {bad}', file=sys.stderr)
        return 1
    return 0


def main(argv=None) -> int:
    """Run the field demo from the command line; return the exit status."""
    args = parse_args(argv)
    try:
        return run(args)
    except KeyboardInterrupt:
        print('field demo: interrupted; both processes stopped', file=sys.stderr)
        return 130


if __name__ == '__main__':
    raise SystemExit(main())
