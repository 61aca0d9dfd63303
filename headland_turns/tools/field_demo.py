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
The field demo (``make run``): the planner and the simulated tractor work a small field.

``python -m headland_turns.tools.field_demo`` starts the planner and the ``field_sim``
simulator as two processes with the parameter files in ``config/``, in sim
time by default (the simulator publishes ``/clock``, the planner runs with
``use_sim_time``), so the field is worked faster than real time and the result
does not depend on the machine's load.  It prints a progress line per turn,
then a table per turn (type, side, width, duration, and the lateral and heading
error where the next pass starts) and ``worst closing error: <m> m, <deg> deg``,
writes a top view of the field (planned turns and the driven track) as a PNG,
stops both processes with Ctrl-C (SIGINT) and exits 0, or 1 if anything
failed.  The processes' logs go beside the PNG.  Options override the files.

``--compare`` works the field twice, one run after the other (the simulator
owns the global ``/clock``, so two fields cannot share a domain at once):
with the time-indexed stream and with the odometry-indexed one
(``follow.odometry``), under the same disturbances (``--speed-scale``,
``--lag``, ``--slip``, ``--start-offset``, ``--gnss``; ``--compensate`` tells both planners
the lag), and draws both side by side.  A
time-indexed turn that never reaches the next pass is a result there, not a
failure; the odometry-indexed run must work the whole field.

``--field FILE`` works a whole WGS84 GeoJSON field (``config/fields/``): the
simulator lays its swaths (``core.field_plan``: projection, swaths along the
AB line clipped to the headland-shrunk boundary, their order), publishes the
field's edge and each next pass's start, and the planner turns from every
pass end to it.  ``--headland-angle DEG`` does the same on a rectangular
field whose headland edges run at DEG to the passes.  The table then gives,
per turn, the clearance of the swept areas (tractor and implement, measured
on the driven track) to the field and its obstacles, and the closing error
at the next pass (reference point; for a trailed implement its axle too);
the PNG shows the boundary, obstacles, swaths, swept areas, track and any
violation; the run is recorded as a rosbag2 MCAP bag beside the PNG
(``tools.whole_field``).
"""

import argparse
import math
import os
import pathlib
import signal
import struct
import subprocess
import sys
import time
from dataclasses import dataclass, field

import matplotlib

matplotlib.use('Agg')

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.qos import (  # noqa: E402
    DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy)

from geometry_msgs.msg import PoseStamped  # noqa: E402
from nav_msgs.msg import Path  # noqa: E402
from std_msgs.msg import String  # noqa: E402

from headland_turns.ros import interface  # noqa: E402
from headland_turns.core.plan import TURN_KINDS  # noqa: E402
from headland_turns.core.sensors import SensorModel  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[2]
#: Time for a stopped process's departure to be discovered by the others, s.
SETTLE = 0.3


def config_dir() -> pathlib.Path:
    """Return the directory of planner.yaml and field_sim.yaml (source tree, else installed)."""
    here = ROOT / 'config'
    if (here / 'field_sim.yaml').is_file():
        return here
    from ament_index_python.packages import get_package_share_directory
    return pathlib.Path(get_package_share_directory('headland_turns')) / 'config'


def parse_args(argv=None):
    """Parse the command line; every option left out keeps the parameter files' value."""
    p = argparse.ArgumentParser(prog='python -m headland_turns.tools.field_demo',
                                description=__doc__.split('\n\n')[0].strip())
    p.add_argument('--passes', type=int, help='straight passes (default: field_sim.yaml, 6)')
    p.add_argument('--pass-length', type=float, help='length of each pass, m')
    p.add_argument('--turn', choices=TURN_KINDS, help='turn type (default: planner.yaml)')
    p.add_argument('--width', type=float, help='working width, m')
    p.add_argument('--model', choices=('I', 'II'), help='steering model of planner and tractor')
    p.add_argument('--lag', type=float, help='steering actuator time constant, s (0: ideal)')
    p.add_argument('--max-rate', type=float, help='steering actuator rate limit, rad/s')
    p.add_argument('--speed-scale', type=float,
                   help='the tractor drives at this times the commanded speed (default 1)')
    p.add_argument('--slip', type=float,
                   help='fraction of the wheels\' curvature lost to sideways slip (default 0)')
    p.add_argument('--start-offset', type=float,
                   help='the tractor is this far left of the pass end it reports, m')
    p.add_argument('--gnss', action='store_true',
                   help='odom through an RTK-GNSS-like receiver: 2 cm, 0.2 deg, 10 Hz, '
                        '0.1 s late (the simulator\'s sensor.*; the planner is not told)')
    p.add_argument('--seed', type=int, default=0, help='seed of the sensor noise (default 0)')
    p.add_argument('--compensate', action='store_true',
                   help='tell the planner the actuator lag (vehicle.steering_lag := --lag): '
                   'it streams the lag\'s inverse')
    mode = p.add_mutually_exclusive_group()
    mode.add_argument('--follow', action='store_true',
                      help='odometry-indexed setpoints (follow.odometry) instead of time')
    mode.add_argument('--compare', action='store_true',
                      help='work the field twice, time- and odometry-indexed, and draw both '
                      'side by side (for example with --speed-scale 0.7 --lag 0.2)')
    p.add_argument('--real-time', action='store_true',
                   help='use the wall clock instead of sim time (takes the simulated time)')
    p.add_argument('--rtf', type=float, help='sim time: at most this many times real time')
    p.add_argument('--out', default='out/field_demo.png', help='PNG of the field (default: '
                   '%(default)s); the logs go beside it')
    p.add_argument('--namespace', default='/field_demo', help='namespace of both nodes')
    p.add_argument('--timeout', type=float, default=None,
                   help='give up after this many s (default 120; a whole field: 1800)')
    whole = p.add_mutually_exclusive_group()
    whole.add_argument('--field', help='work this WGS84 GeoJSON field whole (e.g. '
                       'config/fields/lublin_oblique.geojson)')
    whole.add_argument('--headland-angle', type=float, metavar='DEG',
                       help='work a rectangular 150 m x 80 m field whose headland edges run '
                       'at DEG to the passes (90: square)')
    p.add_argument('--working-width', type=float, default=8.0,
                   help='with a field: distance between swaths, m (default %(default)s)')
    p.add_argument('--headland', type=float, default=12.0,
                   help='with a field: headland width, m (default %(default)s)')
    p.add_argument('--ab-line', default='', help="with a field: the AB line 'xa,ya,xb,yb', m, "
                   'local frame (default the longest edge)')
    p.add_argument('--first-swath', type=int, default=0, help='with a field: first swath')
    p.add_argument('--swaths', type=int, default=0,
                   help='with a field: swaths worked (default 0: all)')
    p.add_argument('--implement', choices=('none', 'mounted', 'trailed'), default='mounted',
                   help='with a field: the implement (default %(default)s)')
    p.add_argument('--implement-width', type=float,
                   help='with a field: implement width, m (default the working width)')
    p.add_argument('--implement-offset', type=float, default=1.5,
                   help='mounted: its centre behind the reference point, m (default 1.5)')
    p.add_argument('--drawbar', type=float, default=3.0,
                   help='trailed: hitch to the implement\'s axle, m (default 3)')
    p.add_argument('--pass-speed', type=float,
                   help='speed on the passes, m/s (default field_sim.yaml: the turns\' '
                   '2.094); the turns keep the planner\'s speed')
    p.add_argument('--record', help='with a field: the rosbag2 bag directory (default beside '
                   'the PNG, <name>_bag)')
    args = p.parse_args(argv)
    whole_field = args.field is not None or args.headland_angle is not None
    if args.timeout is None:
        args.timeout = 1800.0 if whole_field else 120.0
    if whole_field and args.compare:
        p.error('--compare works the small field; not with --field or --headland-angle')
    for name in ('passes', 'pass_length', 'width', 'lag', 'max_rate', 'rtf', 'timeout',
                 'speed_scale', 'slip', 'pass_speed'):
        value = getattr(args, name)
        if value is not None and not (math.isfinite(value) and value >= 0):
            p.error(f'--{name.replace("_", "-")} must be a finite number >= 0, got {value!r}')
    if args.speed_scale == 0.0:
        p.error('--speed-scale must be > 0: a tractor that does not move never turns')
    if args.start_offset is not None and not math.isfinite(args.start_offset):
        p.error(f'--start-offset must be a finite number, got {args.start_offset!r}')
    return args


def _float(value) -> str:
    # A ROS parameter typed double must be written as one: 8 would be an integer.
    return repr(float(value))


def commands(args, config: pathlib.Path, follow: bool | None = None) -> tuple:
    """
    Return the planner's and the simulator's command lines.

    ``follow`` (default ``args.follow``) turns on the odometry-indexed stream;
    ``args.compensate`` tells the planner the actuator's lag.
    """
    follow = args.follow if follow is None else follow
    sim_time = 'false' if args.real_time else 'true'
    planner = [sys.executable, '-m', 'headland_turns.ros.planner', '--ros-args',
               '--params-file', str(config / 'planner.yaml'), '-r', f'__ns:={args.namespace}',
               '-p', f'use_sim_time:={sim_time}']
    sim = [sys.executable, '-m', 'headland_turns.ros.field_sim', '--ros-args',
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
    if follow:
        planner += ['-p', 'follow.odometry:=true']
    if args.compensate:
        planner += ['-p', f'vehicle.steering_lag:={_float(args.lag or 0.0)}']
    for name, value in (('field.passes', args.passes), ('field.pass_length', args.pass_length),
                        ('field.speed', getattr(args, 'pass_speed', None)),
                        ('actuator.time_constant', args.lag),
                        ('actuator.max_rate', args.max_rate),
                        ('disturbance.speed_scale', args.speed_scale),
                        ('disturbance.slip', args.slip),
                        ('disturbance.start_offset', args.start_offset),
                        ('sim.real_time_factor', args.rtf)) + _gnss(args):
        if value is not None:
            text = (str(int(value)) if name in ('field.passes', 'sensor.seed')
                    else _float(value))
            sim += ['-p', f'{name}:={text}']
    for item in shared:
        planner += ['-p', item]
        sim += ['-p', item]
    if getattr(args, 'field_file', None):
        planner, sim = _field_commands(args, planner, sim)
    return planner, sim


def _field_commands(args, planner: list, sim: list) -> tuple:
    """Add a whole field's parameters: the simulator's swaths, the planner's implement."""
    sim = sim + ['-p', f'field.file:={args.field_file}',
                 '-p', f'field.working_width:={_float(args.working_width)}',
                 '-p', f'field.headland:={_float(args.headland)}',
                 '-p', f'field.first_swath:={int(args.first_swath)}',
                 '-p', f'field.swaths:={int(args.swaths)}',
                 '-p', 'field.frame_id:=map']
    if args.ab_line:
        sim += ['-p', f'field.ab_line:={args.ab_line}']
    planner = planner + ['-p', f'turn.width:={_float(args.working_width)}',
                         '-p', f'implement.type:={args.implement}']
    if args.implement != 'none':
        planner += ['-p', f'implement.width:={_float(implement_width(args))}',
                    '-p', f'implement.offset:={_float(args.implement_offset)}',
                    '-p', f'implement.drawbar:={_float(args.drawbar)}']
    return planner, sim


def implement_width(args) -> float:
    """Return the implement's width, m: as given, else the working width."""
    return args.implement_width if args.implement_width is not None else args.working_width


def _gnss(args) -> tuple:
    """Return the simulator's sensor parameters of ``--gnss`` (core.sensors' RTK figures)."""
    if not args.gnss:
        return ()
    rtk = SensorModel.rtk(args.seed)
    return (('sensor.position_sigma', rtk.position_sigma),
            ('sensor.heading_sigma', rtk.heading_sigma),
            ('sensor.speed_sigma', rtk.speed_sigma),
            ('sensor.yaw_rate_sigma', rtk.yaw_rate_sigma),
            ('sensor.rate', rtk.rate), ('sensor.latency', rtk.latency),
            ('sensor.seed', rtk.seed))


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
    # The child writes to its own copy of the descriptor: ours closes at once.
    with open(log_path, 'w', encoding='utf-8') as log:
        return subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT,
                                preexec_fn=_default_sigint)


def stop(proc, timeout=15.0) -> int:
    """
    Stop ``proc`` with Ctrl-C (SIGINT); return its exit status.

    One that has not exited after ``timeout`` s is asked for its threads'
    stacks (SIGUSR1, into its log) and killed: its status is then -9.
    """
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.send_signal(signal.SIGUSR1)
            time.sleep(1.0)
            proc.kill()
            proc.wait()
    return proc.returncode


def tail(path: pathlib.Path, lines=15) -> str:
    """Return the last ``lines`` lines of a log file."""
    try:
        return '\n'.join(path.read_text(encoding='utf-8', errors='replace').splitlines()[-lines:])
    except OSError:
        return ''


@dataclass
class FieldRun:
    """
    One working of the field: its turns, the driven track, and how it ended.

    ``results`` are the simulator's ``turn`` events (closing errors).
    ``missed`` is the turn of its ``failed`` event that never reached the
    start line of the next pass (its miss is where the planner's stream
    ended), ``missed_reason`` the event's reason.  ``failure`` says why the run
    itself broke (a process exited, a timeout, the planner refused), and is
    None when the simulator got to an end.
    """

    mode: str
    results: list = field(default_factory=list)
    missed: interface.MissedPass | None = None
    missed_reason: str = ''
    failure: str | None = None
    track: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    paths: list = field(default_factory=list)
    ready: interface.SimReady | None = None
    done: interface.SimFieldDone | None = None
    wall: float = 0.0
    codes: tuple = ()
    stamped: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    pass_ends: dict = field(default_factory=dict)

    def closing(self) -> list:
        """Return (turn number, lateral m, heading rad, reached) per turn, the missed one last."""
        rows = [(r.turn_number, r.lateral_error, r.heading_error, True) for r in self.results]
        if self.missed is not None and self.missed.miss:
            miss = self.missed.miss
            rows.append((self.missed.turn_number, miss.lateral, miss.heading, False))
        return rows


def format_table(results) -> str:
    """Build the per-turn table: type, side, width, duration, lateral and heading error."""
    head = (f'{"turn":>4}  {"type":<16} {"side":<5} {"width":>7} {"duration":>9} '
            f'{"lateral":>10} {"heading":>11}')
    lines = [head, f'{"":>4}  {"":<16} {"":<5} {"[m]":>7} {"[s]":>9} {"[mm]":>10} {"[deg]":>11}']
    for r in results:
        lines.append(f'{r.turn_number:>4}  {r.turn:<16} {r.side:<5} '
                     f'{r.width:>7.2f} {r.duration:>9.2f} '
                     f'{r.lateral_error * 1e3:>+10.3f} '
                     f'{math.degrees(r.heading_error):>+11.5f}')
    return '\n'.join(lines)


def missed_line(missed: interface.MissedPass | None) -> str:
    """Return the line for a turn that never reached the next pass ('' for none)."""
    if not missed:
        return ''
    line = (f'{missed.turn_number:>4}  {missed.turn:<16} {missed.side:<5} '
            f'{missed.width:>7.2f} {missed.duration:>9.2f}  never reached the next pass')
    miss = missed.miss
    if miss:
        line += (f'; where the stream ended: {miss.lateral:+.3f} m off its line, '
                 f'{math.degrees(miss.heading):+.2f} deg')
    return line


def worst(results) -> tuple:
    """Return the largest |lateral error| (m) and |heading error| (deg) over the turns."""
    lateral = max((abs(r.lateral_error) for r in results), default=0.0)
    heading = max((abs(r.heading_error) for r in results), default=0.0)
    return lateral, math.degrees(heading)


def worst_line(results, missed=None) -> str:
    """Return the summary line, ``worst closing error: <m> m, <deg> deg``."""
    if missed:
        return f'worst closing error: none, turn {missed.turn_number} missed the next pass'
    lateral, heading = worst(results)
    return f'worst closing error: {lateral:.6f} m, {heading:.5f} deg'


def _draw_field(ax, run, title):
    """Draw one run's top view: planned turns, driven track, pass ends, next-pass starts."""
    for i, xy in enumerate(run.paths):
        ax.plot(xy[:, 0], xy[:, 1], '-', color='tab:orange', lw=4, alpha=0.45,
                label='planned turns (turn_path)' if i == 0 else None)
    track = run.track
    if len(track):
        ax.plot(track[:, 0], track[:, 1], 'k-', lw=1.0, label='driven track (sim_pose)')
        ax.plot(track[0, 0], track[0, 1], 'o', color='tab:green', ms=7, label='start')
    ends = run.results + ([run.missed] if run.missed else [])
    for i, r in enumerate(ends):
        px, py, _ = r.pass_end
        sx, sy, _ = r.next_pass_start
        ax.plot(px, py, 's', color='tab:blue', ms=5, label='pass end' if i == 0 else None)
        ax.plot(sx, sy, 'x', color='tab:red', ms=8, mew=2,
                label='next pass starts' if i == 0 else None)
        ax.annotate(f'{r.turn_number}', (px, py), textcoords='offset points',
                    xytext=(6, -12), fontsize=9, color='tab:blue')
    ax.set(aspect='equal', xlabel='x [m] (odom)', ylabel='y [m] (odom)', title=title)
    ax.grid(True, alpha=0.3)


def _draw_errors(lat, head, runs):
    """
    Bar the closing errors per turn, a bar per run; a hatched bar never reached the pass.

    One run: signed errors.  Several: their sizes on a log scale, because the
    modes differ by orders of magnitude.
    """
    several = len(runs) > 1
    width = 0.8 / len(runs)
    numbers = sorted({row[0] for run in runs for row in run.closing()})
    for k, run in enumerate(runs):
        rows = run.closing()
        x = np.array([row[0] for row in rows]) + (k - (len(runs) - 1) / 2) * width
        # One run: a colour per panel; several: a colour per run.
        panels = ((lat, [row[1] * 1e3 for row in rows], 'tab:purple'),
                  (head, [math.degrees(row[2]) for row in rows], 'tab:cyan'))
        for ax, values, colour in panels:
            if several:
                values, colour = np.abs(values), ('tab:red', 'tab:green')[k]
            bars = ax.bar(x, values, width=width, color=colour,
                          label=run.mode if several else None)
            for bar, row in zip(bars, rows):
                if not row[3]:
                    bar.set_hatch('//')
                    bar.set_edgecolor('k')
    for ax, what, unit in ((lat, 'lateral', 'mm'), (head, 'heading', 'deg')):
        ax.set(xlabel='turn', title=f'closing error: {what}',
               ylabel=f'|{what} error| [{unit}]' if several else f'{what} error [{unit}]')
        if several:
            ax.set_yscale('log')
            low, high = ax.get_ylim()
            ax.set_ylim(low, high * 100.0)   # headroom for the legend
            ax.legend(fontsize=8, loc='upper right', ncols=2)
        else:
            ax.axhline(0.0, color='k', lw=0.6)
        ax.set_xticks(numbers)
        ax.grid(True, axis='y', alpha=0.3)


def plot_field(path, runs, title):
    """Write the top view of each run side by side, and their closing errors below."""
    several = len(runs) > 1
    fig = plt.figure(figsize=(14 if several else 11, 8.5 if several else 7.5),
                     layout='constrained')
    grid = fig.add_gridspec(2, 2, height_ratios=[2.2, 1])
    if several:
        first = fig.add_subplot(grid[0, 0])
        axes = [first, fig.add_subplot(grid[0, 1], sharex=first, sharey=first)]
    else:
        axes = [fig.add_subplot(grid[0, :])]
    for ax, run in zip(axes, runs):
        _draw_field(ax, run, run_title(run) if several else title)
    if several:
        fig.suptitle(title)
    # The same handles in every view: one legend for all, above them.
    fig.legend(*axes[0].get_legend_handles_labels(), fontsize=8, loc='outside lower center',
               ncols=5)
    _draw_errors(fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1]), runs)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def run_title(run) -> str:
    """Return a run's two-line summary, for a plot title."""
    return f'{run.mode}:\n{len(run.results)} turns, {_outcome(run)}'


def _outcome(run) -> str:
    if run.missed:
        return f'turn {run.missed.turn_number} never reached the next pass'
    lateral, heading = worst(run.results)
    return f'worst closing error {_mm(lateral)}, {heading:.2g} deg'


def _mm(metres) -> str:
    """Return a length for people: mm below a metre, else m."""
    return f'{metres * 1e3:.3g} mm' if metres < 1.0 else f'{metres:.3g} m'


def _cdr_stamp(data: bytes) -> int | None:
    """Return the header stamp (ns) of a serialized message that starts with a Header."""
    # CDR: a 4-byte encapsulation header (its 2nd byte 1: little endian), then
    # Header.stamp's int32 sec and uint32 nanosec.
    if len(data) < 12:
        return None
    sec, nanosec = struct.unpack_from('<iI' if data[1] == 1 else '>iI', data, 4)
    return sec * 10**9 + nanosec


#: The bag's subscriptions: reliable and keep-all, volatile for the streams, transient-local
#: (a late joiner gets what was latched) for the latched topics and the events.
_RECORD = QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
_RECORD_LATCHED = QoSProfile(history=HistoryPolicy.KEEP_ALL,
                             reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)


class _Observer:
    """The runner's node: the simulator's events, its track and the planned turns."""

    def __init__(self, namespace, recorder=None):
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node('field_demo', namespace=namespace, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.events, self.track, self.paths = [], [], []
        self.node.create_subscription(
            String, interface.SIM_STATUS_TOPIC,
            lambda m: self.events.append(interface.read_status(m)), interface.EVENTS)
        self._paths = self.node.create_subscription(
            Path, interface.TURN_PATH, lambda m: self.paths.append(
                np.array([(p.pose.position.x, p.pose.position.y) for p in m.poses])),
            interface.PATH_RECORDER)
        self._track = None
        self._track_args = (PoseStamped, interface.SIM_POSE, interface.TRACK_RECORDER)
        self.stamped = []   # (t s, x, y, yaw) of every sim_pose
        self.recorder = recorder
        if recorder is not None:
            self._record_topics()

    def _record_topics(self):
        """
        Subscribe to what the bag keeps, each message as it came (serialized, raw).

        Every subscription is reliable and keeps all (``_RECORD``,
        ``_RECORD_LATCHED``): a recorder busy writing the bag queues what comes
        meanwhile instead of dropping the oldest of a bounded history, so the
        bag has every message it was sent (``whole_field`` checks the
        setpoints against the simulator's count).
        """
        from geometry_msgs.msg import PolygonStamped, TwistStamped
        from nav_msgs.msg import Odometry
        from std_msgs.msg import Float64, Float64MultiArray
        latched = events = paths = _RECORD_LATCHED
        stream = odom = _RECORD
        # (type, topic, its name in the bag, QoS, whether it starts with a Header)
        topics = [(PoseStamped, interface.PASS_END, 'geometry_msgs/msg/PoseStamped', stream, 1),
                  (PoseStamped, interface.NEXT_PASS_START, 'geometry_msgs/msg/PoseStamped',
                   latched, 1),
                  (PolygonStamped, interface.FIELD_BOUNDARY,
                   'geometry_msgs/msg/PolygonStamped', latched, 1),
                  (Path, interface.TURN_PATH, 'nav_msgs/msg/Path', paths, 1),
                  (String, interface.TURN_STATUS_TOPIC, 'std_msgs/msg/String', events, 0),
                  (String, interface.SIM_STATUS_TOPIC, 'std_msgs/msg/String', events, 0),
                  (TwistStamped, interface.REFERENCE, 'geometry_msgs/msg/TwistStamped', stream,
                   1),
                  (Float64MultiArray, interface.COMMANDS, 'std_msgs/msg/Float64MultiArray',
                   stream, 0),
                  (Odometry, interface.ODOM, 'nav_msgs/msg/Odometry', odom, 1)]
        topics += [(Float64, t, 'std_msgs/msg/Float64', stream, 0)
                   for t in interface.WHEEL_TOPICS.values()]
        for msg_type, topic, name, qos, stamped in topics:
            full = self.node.resolve_topic_name(topic)

            def keep(data, full=full, name=name, stamped=stamped):
                self.recorder.record(full, name, data, _cdr_stamp(data) if stamped else None)
            self.node.create_subscription(msg_type, topic, keep, qos, raw=True)

    def follow_track(self) -> bool:
        """
        Subscribe to sim_pose once the planner's turn_path is matched; tell whether done.

        The simulator (``sim.wait_for_observer``) drives only once sim_pose has
        a subscriber, so every turn_path and every pose arrive here.
        """
        if self._track is None and self._paths.get_publisher_count() > 0:
            msg_type, topic, qos = self._track_args
            self._track = self.node.create_subscription(msg_type, topic, self._on_pose, qos)
        return self._track is not None

    def _on_pose(self, m):
        p, q = m.pose.position, m.pose.orientation
        self.track.append((p.x, p.y))
        self.stamped.append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9, p.x, p.y,
                             2.0 * math.atan2(q.z, q.w)))

    def spin(self, seconds):
        """Process the next message, waiting at most ``seconds``."""
        self.executor.spin_once(timeout_sec=seconds)

    def spin_for(self, seconds):
        """Process messages for ``seconds``."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.spin(0.05)

    def close(self):
        """Destroy the node and shut its context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def _of(ready: interface.SimReady | None) -> str:
    """Return '/N', the number of turns of the field, once the simulator has said it."""
    return f'/{ready.passes - 1}' if ready is not None else ''


def progress(event: interface.Event, ready: interface.SimReady | None) -> str:
    """Return the progress line for a sim_status event ('' for none)."""
    match event:
        case interface.SimReady(actuator=interface.SimActuator(time_constant=lag,
                                                               max_rate=rate)):
            act = ', '.join(([f'actuator lag {lag:g} s'] if lag else [])
                            + ([f'rate limit {rate:g} rad/s'] if rate is not None else []))
            return (f'connected: model {event.model}, {event.passes} passes of '
                    f'{event.pass_length:g} m at {event.speed:.4g} m/s, '
                    f'{act or "ideal actuator"}, {event.clock} time'
                    + ''.join(f', {d}' for d in _disturbance_parts(event)))
        case interface.SimFailed(missed=interface.MissedPass() as missed):
            return (f'turn {missed.turn_number}{_of(ready)}: {missed.turn} to the '
                    f'{missed.side} never reached the next pass')
        case interface.SimTurn():
            line = (f'turn {event.turn_number}{_of(ready)}: {event.turn} to the '
                    f'{event.side}, closing error {event.lateral_error * 1e3:+.3f} mm, '
                    f'{math.degrees(event.heading_error):+.5f} deg')
            if ready is not None and event.max_setpoint_gap > 2.0 / ready.control_rate:
                line += (f'\n        (the stream stalled: a setpoint was held '
                         f'{event.max_setpoint_gap:.3f} s; wall time depends on the load)')
            return line
    return ''


def _catch_up(observer, done, longest: float = 60.0):
    """Spin until the track has reached the field's end (a busy observer lags behind)."""
    if done is None or not observer.stamped:
        return
    end = time.monotonic() + longest
    while time.monotonic() < end and observer.stamped[-1][0] < done.sim_time - 0.05:
        observer.spin(0.05)


def mode_name(follow: bool) -> str:
    """Name the stream: indexed by odometry progress (``follow``) or by time."""
    return 'odometry-indexed' if follow else 'time-indexed'


def work_field(args, follow: bool, logs: tuple, env: dict, recorder=None) -> FieldRun:
    """Start the planner and the simulator, follow the field to its end, stop both."""
    run = FieldRun(mode_name(follow))
    planner_cmd, sim_cmd = commands(args, config_dir(), follow)
    t0 = time.monotonic()
    observer = _Observer(args.namespace, recorder)
    procs = [start(planner_cmd, logs[0], env), start(sim_cmd, logs[1], env)]
    seen = 0
    try:
        while run.done is None and run.failure is None and run.missed is None:
            observer.spin(0.05)
            observer.follow_track()
            for event in observer.events[seen:]:
                seen += 1
                match event:
                    case interface.SimReady():
                        run.ready = event
                    case interface.SimFieldDone():
                        run.done = event
                    case interface.SimFailed(missed=None):
                        run.failure = f'the simulator failed: {event.reason}'
                    case interface.SimFailed():
                        run.missed, run.missed_reason = event.missed, event.reason
                line = progress(event, run.ready)
                if line:
                    print(f'[{time.monotonic() - t0:5.1f} s] {line}', flush=True)
            for name, proc, log in zip(('planner', 'simulator'), procs, logs):
                if proc.poll() is not None and run.failure is None and run.done is None:
                    run.failure = f'the {name} exited with status {proc.returncode}:\n{tail(log)}'
            if time.monotonic() - t0 > args.timeout and run.failure is None:
                run.failure = f'no result within {args.timeout:g} s (see {logs[0]}, {logs[1]})'
        if run.failure is None:
            observer.spin_for(0.3)   # the last poses and paths are still in flight
            _catch_up(observer, run.done)
    finally:
        codes = []
        for proc in procs:
            codes.append(stop(proc))
            # Let the others see it leave while they are alive: Fast DDS has
            # deadlocked destroying a participant during such a discovery.
            observer.spin_for(SETTLE)
        run.codes = tuple(codes)
        observer.close()
    run.results = [e for e in observer.events if isinstance(e, interface.SimTurn)]
    run.track = np.array(observer.track).reshape(-1, 2)
    run.stamped = np.array(observer.stamped).reshape(-1, 4)
    run.pass_ends = {e.pass_number: e.time for e in observer.events
                     if isinstance(e, interface.SimPassEnd)}
    run.paths = observer.paths
    run.wall = time.monotonic() - t0
    bad = [(log.name, code) for log, code in zip(logs, run.codes) if code != 0]
    if bad and run.failure is None:
        run.failure = (f'a process did not exit cleanly: {bad} (-9: it did not stop within '
                       f'15 s of Ctrl-C; its threads\' stacks are at the end of its log)')
    return run


def report(run):
    """Print a run's table, its missed turn if any, and its worst line."""
    print(format_table(run.results))
    if missed_line(run.missed):
        print(missed_line(run.missed))
    print(worst_line(run.results, run.missed), flush=True)


def run(args) -> int:
    """Run the demo; return the exit status."""
    if args.field is not None or args.headland_angle is not None:
        from headland_turns.tools.whole_field import run_whole_field
        return run_whole_field(args)
    out = pathlib.Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    modes = (False, True) if args.compare else (args.follow,)
    clock = 'wall time' if args.real_time else 'sim time'
    env = child_environment()
    for name in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'ROS_LOG_DIR', 'AMENT_PREFIX_PATH'):
        if name in env:
            os.environ[name] = env[name]   # this process's node too
    runs = []
    for follow in modes:
        tag = '_odometry' if args.compare and follow else '_time' if args.compare else ''
        logs = (out.parent / f'field_demo{tag}_planner.log',
                out.parent / f'field_demo{tag}_sim.log')
        print(f'field demo: starting the planner ({mode_name(follow)} stream) and the '
              f'simulator ({clock}), namespace {args.namespace}', flush=True)
        runs.append(work_field(args, follow, logs, env))
        if runs[-1].failure is not None:
            print(f'field demo FAILED: {runs[-1].failure}', file=sys.stderr, flush=True)
            return 1
    for run_ in runs:
        print(f'\n{run_.mode} stream:' if args.compare else '')
        report(run_)
    ready = runs[0].ready
    assert ready is not None, 'a field that ended well began with the simulator ready'
    if args.compare:
        title = (f'{ready.passes} passes, model {ready.model}, '
                 f'{disturbances(ready, args.compensate)}: time- vs '
                 f'odometry-indexed setpoints')
    else:
        kinds = sorted({r.turn for r in runs[0].results})
        title = (f'{ready.passes} passes, {len(runs[0].results)} turns '
                 f'({", ".join(kinds)}), model {ready.model}, {runs[0].mode}: '
                 f'{_outcome(runs[0])}')
    plot_field(out, runs, title)
    sim_time = sum(r.done.sim_time for r in runs if r.done)
    print(f'{sim_time:.1f} s of field work simulated in {sum(r.wall for r in runs):.1f} s; '
          f'the field: {out}', flush=True)
    # Compared, the time-indexed stream may miss: that is what the comparison shows.
    must_finish = runs[-1:] if args.compare else runs
    if any(r.missed for r in must_finish):
        print(f'field demo FAILED: {runs[-1].missed_reason}', file=sys.stderr, flush=True)
        return 1
    return 0


def _disturbance_parts(ready: interface.SimReady) -> list:
    """Return the simulator's disturbances of the plan, as phrases (speed, slip, offset)."""
    d = ready.disturbance
    parts = []
    if d.speed_scale != 1.0:
        parts.append(f'{d.speed_scale * 100:g} % of the planned speed')
    if d.slip:
        parts.append(f'{d.slip * 100:g} % slip')
    if d.start_offset:
        parts.append(f'{d.start_offset:g} m start offset')
    return parts


def disturbances(ready, told=False) -> str:
    """Return the actuator's lag (``told``: to the planner) and the disturbances as a phrase."""
    lag = ready.actuator.time_constant
    told = ' (told to the planner)' if told else ''
    parts = ([f'{lag:g} s steering lag{told}'] if lag else []) + _disturbance_parts(ready)
    return ', '.join(parts) or 'ideal machine'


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
