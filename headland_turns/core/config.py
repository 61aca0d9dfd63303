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
The one configuration path: the parameter table, parameter files, Settings.

The planner node, the field simulator and the command line all read their
machine and turn through this module, so one parameter file plans one turn
everywhere.  ``PARAMETERS`` is the only table of what the planner accepts
(name, default, description, range); the paper's tractor (Boryga et al. 2025,
section 3) lives only here, as its defaults.

- ``node_parameters`` picks a node's dotted names out of a parsed ROS 2
  parameter file (``node: {ros__parameters: {...}}``), as rclpy (Jazzy)
  does: every section naming the node (its own name or a wildcard such as
  ``/**``) applies, in file order, so the last one wins.
- ``with_defaults`` lays known names over the defaults and ignores the rest,
  as a node ignores parameters it does not declare.
- ``settings_from`` checks every value (type as ROS types it, range, meaning)
  into ``Settings``, or raises ValueError saying what was wrong and what is
  allowed; ``request`` and ``follow_options`` turn Settings into the core's
  inputs.

Pure: no rclpy, no message package, no file access (the caller parses YAML).
"""

from dataclasses import dataclass
import math
from typing import NamedTuple, TYPE_CHECKING

from headland_turns.core.follow import FollowOptions
from headland_turns.core.frames import LEVEL_TOLERANCE
from headland_turns.core.limits import angle_curvature_limit, curvature_bounds, SteeringLimits
from headland_turns.core.plan import plan_turn, SIDES, TURN_KINDS, TurnRequest
from headland_turns.core.request import OBJECTIVES
from headland_turns.core.steering import Vehicle
from headland_turns.core.tracking import FeedbackGains
from headland_turns.core.validation import require_choice, require_finite, require_positive

if TYPE_CHECKING:  # footprint imports shapely: only a node with an implement needs it
    from headland_turns.core.footprint import Machine

#: The planner node's name, whose section of a parameter file the CLI reads.
PLANNER_NODE = 'headland_planner'
#: The section every node reads.
WILDCARD = '/**'


class Parameter(NamedTuple):
    """One parameter: dotted name, default, description and (min, max) or None."""

    name: str
    default: object
    description: str
    bounds: tuple | None


_JOINTS = ['front_left_steering_joint', 'front_right_steering_joint',
           'rear_left_steering_joint', 'rear_right_steering_joint']

#: The planner's parameters.  Lengths in m, angles in rad, times in s.
PARAMETERS = tuple(Parameter(*p) for p in (
    ('vehicle.model', 'II', 'steering model: I (front axle) or II (all wheels)', None),
    ('vehicle.rmin', 3.25, 'minimum turning radius of the reference point, m', (0.1, 1000.0)),
    ('vehicle.ltf', 0.65, 'reference point to front axle (LTF), m', (0.001, 50.0)),
    ('vehicle.ltr', -1.0, 'reference point to rear axle (LTR), m; model I: 0 (its '
     'reference point is on the rear axle, which does not steer); -1: 0 for model I, '
     '0.8 for model II', (-1.0, 50.0)),
    ('vehicle.btf', 1.65, 'front track width (BTF), m', (0.001, 20.0)),
    ('vehicle.btr', 0.8, 'rear track width (BTR), m', (0.001, 20.0)),
    ('vehicle.max_steering_angle', 0.6, 'largest wheel steering angle, rad', (0.001, 1.5)),
    ('vehicle.max_steering_rate', 1.0, 'largest wheel steering rate, rad/s', (0.001, 50.0)),
    ('vehicle.joint_names', _JOINTS,
     'steering joints in the order fl, fr, rl, rr (model I: the first two are used)', None),
    ('turn.type', 'auto', 'turn: ' + ', '.join(TURN_KINDS)
     + " ('auto': the shortest smooth turn within the limits)", None),
    ('turn.width', 16.0, 'working width: distance between passes, m', (0.001, 10000.0)),
    ('turn.side', 'alternate', 'side of the next pass: left, right or alternate', None),
    ('turn.speed', 2.0 * math.pi / 3.0, 'turn speed, m/s', (0.001, 50.0)),
    ('turn.skip', 1, 'the next pass is this many working widths away', (1, 1000)),
    ('turn.max_depth', 0.0, 'headland depth available past the pass-end line, m (0: no limit)',
     (0.0, 10000.0)),
    ('stream.control_rate', 50.0, 'steering setpoints per second, Hz (with sim.publish_clock '
     'the field simulator waits for one per period)', (1.0, 1000.0)),
    ('stream.path_spacing', 0.1, 'distance between poses of turn_path, m', (0.001, 10.0)),
    ('pass_end.min_interval', 0.2,
     'pass ends closer together than this are refused (flood guard), s', (0.0, 3600.0)),
    ('pass_end.level_tolerance', LEVEL_TOLERANCE,
     'largest roll or pitch of a pass-end pose, rad', (0.0, 1.5)),
    ('base_frame', 'base_link', "the tractor's body frame: frame_id of the streamed "
     "setpoints, child_frame_id of the simulator's odom", None),
    ('vehicle.steering_lag', 0.0,
     'first-order time constant of the steering actuator, s: the streamed wheel angles '
     'become angle + lag * rate, which makes such an actuator follow the plan', (0.0, 5.0)),
    ('follow.odometry', False,
     'index the setpoints by the progress measured on odom, not by time', None),
    ('follow.odom_timeout', 0.5, 'odometry older than this stops the turn, s', (0.001, 60.0)),
    ('follow.max_offset', 1.0, 'farther than this from the path stops the turn, m',
     (0.001, 100.0)),
    ('follow.lookahead', 3.0, 'distance over which the feedback removes an offset, m',
     (0.1, 100.0)),
    ('follow.damping', 0.9, 'damping ratio of the feedback', (0.05, 10.0)),
    ('follow.max_correction', 0.1, 'largest curvature the feedback adds, 1/m', (0.0, 10.0)),
    ('follow.estimate_grip', False,
     'measure how much of the wheels\' curvature the machine drives (odom yaw rate over '
     'speed) and steer the wheels by it: for tyres that slip', None),
    ('follow.grip_distance', 5.0, 'distance over which the grip estimate forgets, m',
     (0.5, 1000.0)),
    ('follow.identify', True,
     'with follow.odometry: identify the steering lag and the grip online from odom\'s yaw '
     'rate over speed (the fix track\'s heading change if odom has no yaw rate), carry late '
     'fixes on to now and invert the identified lag (a machine the planner is not told '
     'about; vehicle.steering_lag is then the first guess; off: the told follower)', None),
    ('follow.govern_speed', True,
     'with follow.identify: slow the machine where the commands ahead would need more than '
     '0.9 of the steering rate limit (never faster again within a turn; reference and '
     'ackermann_cmd carry the speed)', None),
    ('follow.fix_smoothing', 0.3,
     'with follow.identify: time constant blending each new odom fix with the predicted '
     'pose, s (0: none; GNSS noise)', (0.0, 5.0)),
    ('follow.miss_lateral', 0.025,
     'closing error at the next pass the follower tolerates before it says, in '
     'turn_status, that it will miss: lateral, m', (0.001, 10.0)),
    ('follow.miss_heading', math.radians(0.3), 'the same for the heading, rad',
     (0.0001, 1.0)),
    ('turn.curvature_margin', 0.0,
     'plan turns no tighter than Rmin / (1 - margin), so that the feedback and the grip '
     'estimate have curvature to spare', (0.0, 0.5)),
    # 0.8: the follower adds up to follow.max_correction of curvature, whose
    # rate rides on the plan's, and the lag inversion streams angle + lag *
    # rate, which steers ahead of the plan; both need steering rate the plan
    # does not use.  Before the planner bounded the exact peak, its
    # conservative bound left auto turns at 80 to 82 % of the limit, and the
    # closed-loop tests were verified with that reserve: 0.8 keeps it, now
    # explicit and the same for every machine.
    ('turn.design_rate_fraction', 0.8,
     'fraction of vehicle.max_steering_rate that auto turns are planned to (0 < f <= 1), '
     'leaving the rest to the follower and the lag inversion; named turns (u, omega) are '
     "checked against the machine's full limit", (0.0, 1.0)),
    ('turn.objective', 'shortest',
     "what auto optimises: 'shortest' (the shortest turn within the limits) or 'gentlest' "
     '(the lowest peak steering rate within turn.max_length and turn.max_depth)', None),
    ('turn.max_length', 0.0, 'longest turn auto may plan, m (0: no limit)', (0.0, 100000.0)),
    ('implement.type', 'none', 'the implement whose swept area is checked against '
     'field_boundary: none, mounted or trailed', None),
    ('implement.width', 3.0, 'implement width across the heading, m', (0.01, 100.0)),
    ('implement.depth', 1.0, 'implement length along the heading, m', (0.01, 50.0)),
    ('implement.offset', 1.5, 'mounted: its centre behind the reference point, m',
     (-50.0, 50.0)),
    ('implement.drawbar', 3.0, 'trailed: hitch to the implement\'s axle, m', (0.01, 50.0)),
    ('implement.hitch', 0.5, 'trailed: hitch point behind the rear axle, m', (0.0, 20.0)),
    ('field.boundary_margin', 0.3, 'clearance every swept area keeps from field_boundary '
     '(and its obstacles), m', (0.0, 100.0)),
))

_BY_NAME = {p.name: p for p in PARAMETERS}
#: What implement.type may say.
IMPLEMENTS = ('none', 'mounted', 'trailed')
#: Name -> default of every planner parameter.
DEFAULTS = {p.name: p.default for p in PARAMETERS}
#: The machine's geometry, which the field simulator drives.
GEOMETRY = ('vehicle.model', 'vehicle.ltf', 'vehicle.ltr', 'vehicle.btf', 'vehicle.btr')


def parameters(names) -> tuple:
    """Return the table's entries for ``names``, in that order (KeyError for an unknown one)."""
    return tuple(_BY_NAME[n] for n in names)


# -- parameter files ------------------------------------------------------------


def _sections(tree, path=()):
    """Yield (node name, ros__parameters) of a parsed parameter file, in file order."""
    if not isinstance(tree, dict):
        raise ValueError(f'parameter file: {"/".join(path) or "the document"} must be a '
                         f'mapping of node names, got {tree!r}')
    for key, value in tree.items():
        if key == 'ros__parameters':
            if not isinstance(value, dict):
                raise ValueError(f'parameter file: ros__parameters of {"/".join(path)!r} must '
                                 f'be a mapping of names to values, got {value!r}')
            yield '/' + '/'.join(p.strip('/') for p in path), value
        else:
            # Nested keys are namespaces: {ns: {node: {ros__parameters: ...}}}.
            yield from _sections(value, path + (str(key),))


def flatten(tree: dict, prefix: str = '') -> dict:
    """Flatten nested mappings to dotted names: {'turn': {'width': 9.0}} -> {'turn.width': 9.0}."""
    out = {}
    for key, value in tree.items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            out.update(flatten(value, name + '.'))
        else:
            out[name] = value
    return out


def _matches(pattern: str, fqn: str) -> bool:
    """Tell whether a section key names node ``fqn``; ``*`` is one token, ``**`` any number."""
    def match(p, n):
        if not p:
            return not n
        if p[0] == '**':
            return any(match(p[1:], n[i:]) for i in range(len(n) + 1))
        return bool(n) and p[0] in ('*', n[0]) and match(p[1:], n[1:])
    return match([t for t in pattern.split('/') if t], [t for t in fqn.split('/') if t])


def node_parameters(document, node: str = PLANNER_NODE, namespace: str = '/') -> dict:
    """
    Return the dotted names a parsed parameter file gives node ``namespace``/``node``.

    ``document`` is the file as ``yaml.safe_load`` returns it.  As rclpy reads
    it, every section whose key names the node applies, in file order, a later
    one overriding an earlier one: the node's fully qualified name (``/ns/node``,
    or ``node`` in the root namespace, with or without the leading slash, or
    nested as ``ns: {node: ...}``) and wildcards, where ``*`` stands for one
    name and ``**`` for any number (``/**`` for every node).  Raises ValueError
    if the file is malformed or no section names the node, which in the CLI is
    a mistake (the node itself would take its defaults).
    """
    fqn = '/' + '/'.join(p for p in (namespace.strip('/'), node.strip('/')) if p)
    sections = list(_sections(document if document is not None else {}))
    applying = [flatten(p) for name, p in sections if _matches(name, fqn)]
    if not applying:
        found = ', '.join(name for name, _ in sections) or 'none'
        raise ValueError(f'parameter file has no section for {fqn} (sections: {found}); '
                         f'key it {WILDCARD} or {fqn}')
    values = {}
    for part in applying:
        values.update(part)
    return values


def with_defaults(overrides: dict) -> dict:
    """Return the defaults with the planner's names of ``overrides`` laid over them."""
    values = dict(DEFAULTS)
    values.update((k, v) for k, v in overrides.items() if k in _BY_NAME)
    return values


# -- validation -----------------------------------------------------------------


def check(name: str, value):
    """
    Return ``value`` if it has the type and range ROS would accept for ``name``.

    ROS types a parameter by its default and refuses another type, so 16 is
    not a working width (write 16.0), and it refuses a value outside the
    descriptor's range; the CLI refuses what the node refuses.
    """
    p = _BY_NAME[name]
    kind = type(p.default)
    if kind is list:
        ok = isinstance(value, (list, tuple)) and all(isinstance(x, str) for x in value)
        wanted = 'a list of strings'
    elif kind is float:
        ok = isinstance(value, float)
        wanted = 'a floating-point number' + (' (write it with a decimal point, e.g. '
                                              f'{float(value)!r})' if type(value) is int else '')
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
        wanted = 'a whole number'
    else:
        ok = isinstance(value, kind)
        wanted = {bool: 'true or false', str: 'a string'}[kind]
    if not ok:
        raise ValueError(f'{name} must be {wanted}, got {value!r}')
    if p.bounds is not None:
        if kind is float:
            require_finite(name, value)
        lo, hi = p.bounds
        if not lo <= value <= hi:
            raise ValueError(f'{name} must be within [{lo}, {hi}] ({p.description}), '
                             f'got {value!r}')
    return value


def check_all(values: dict, names=None):
    """Check the type and range of each of ``names`` (default all) in ``values``."""
    for name in (_BY_NAME if names is None else names):
        if name not in values:
            raise ValueError(f'parameter {name} is missing')
        check(name, values[name])


def vehicle_from(values: dict) -> Vehicle:
    """Return the machine's geometry (``vehicle.model``, LTF, LTR, BTF, BTR) of ``values``."""
    check_all(values, GEOMETRY)
    ltr = values['vehicle.ltr']
    if ltr < 0.0 and ltr != -1.0:
        raise ValueError(f'vehicle.ltr must be >= 0 m, or -1 for the model\'s own, got {ltr!r}')
    return Vehicle(values['vehicle.model'], values['vehicle.ltf'], None if ltr == -1.0 else ltr,
                   values['vehicle.btf'], values['vehicle.btr'])


@dataclass(frozen=True)
class Settings:
    """Validated parameter values, as the planner uses them for one turn."""

    vehicle: Vehicle
    rmin: float
    limits: SteeringLimits | None
    joint_names: tuple
    kind: str
    width: float
    side: str
    speed: float
    skip: int
    max_depth: float | None
    control_rate: float
    path_spacing: float
    min_interval: float
    level_tolerance: float
    base_frame: str
    steering_lag: float
    follow: bool
    odom_timeout: float
    max_offset: float
    gains: FeedbackGains
    estimate_grip: bool
    grip_distance: float
    curvature_margin: float
    kappa_max: float
    design_rate_fraction: float = 1.0
    objective: str = 'shortest'
    max_length: float | None = None
    identify: bool = True
    govern_speed: bool = True
    fix_smoothing: float = 0.0
    machine: 'Machine | None' = None
    boundary_margin: float = 0.0
    miss_lateral: float = 0.025
    miss_heading: float = math.radians(0.3)


def settings_from(values: dict, limited: bool = True, trial: bool = True) -> Settings:
    """
    Validate parameter ``values`` (name -> value) into Settings, or raise ValueError.

    ``limited=False`` plans without the steering limits (the CLI's
    ``--no-limits``: the paper's turns as printed); the node always has them.
    ``trial`` plans the first turn, so that a width the turn cannot reach is
    refused at the node's start-up, not at its first pass end; the CLI, which
    plans at once, turns it off.
    """
    check_all(values)
    v = values
    vehicle = vehicle_from(v)
    rmin = require_positive('vehicle.rmin', v['vehicle.rmin'])
    joints = tuple(v['vehicle.joint_names'] or ())
    steered = len(vehicle.steered_wheels)
    if (len(joints) not in (steered, 4) or len(set(joints)) != len(joints)
            or not all(isinstance(j, str) and j.strip() for j in joints)):
        allowed = ('4 distinct names' if steered == 4
                   else '2 or 4 distinct names (model I uses the first two)')
        raise ValueError(f'vehicle.joint_names must give the steering joints in the order fl, '
                         f'fr, rl, rr: {allowed}, got {list(joints)!r}')
    if not str(v['base_frame']).strip():
        raise ValueError('base_frame must name the frame of the setpoints, e.g. base_link')
    side = require_choice('turn.side', v['turn.side'], SIDES + ('alternate',))
    limits = (SteeringLimits(v['vehicle.max_steering_angle'], v['vehicle.max_steering_rate'])
              if limited else None)
    settings = Settings(
        vehicle=vehicle, rmin=rmin,
        limits=limits,
        joint_names=joints[:steered],
        kind=require_choice('turn.type', v['turn.type'], TURN_KINDS),
        width=require_positive('turn.width', v['turn.width']),
        side=side,
        speed=require_positive('turn.speed', v['turn.speed']),
        skip=v['turn.skip'],
        max_depth=float(v['turn.max_depth']) or None,
        control_rate=require_positive('stream.control_rate', v['stream.control_rate']),
        path_spacing=require_positive('stream.path_spacing', v['stream.path_spacing']),
        min_interval=float(v['pass_end.min_interval']),
        level_tolerance=float(v['pass_end.level_tolerance']),
        base_frame=str(v['base_frame']),
        steering_lag=float(v['vehicle.steering_lag']),
        follow=bool(v['follow.odometry']),
        odom_timeout=require_positive('follow.odom_timeout', v['follow.odom_timeout']),
        max_offset=require_positive('follow.max_offset', v['follow.max_offset']),
        gains=FeedbackGains(v['follow.lookahead'], v['follow.damping'],
                            v['follow.max_correction']),
        estimate_grip=bool(v['follow.estimate_grip']),
        grip_distance=require_positive('follow.grip_distance', v['follow.grip_distance']),
        identify=bool(v['follow.identify']),
        govern_speed=bool(v['follow.govern_speed']),
        machine=None if v['implement.type'] == 'none' else machine_from(v, vehicle),
        boundary_margin=float(v['field.boundary_margin']),
        fix_smoothing=float(v['follow.fix_smoothing']),
        miss_lateral=float(v['follow.miss_lateral']),
        miss_heading=float(v['follow.miss_heading']),
        curvature_margin=_margin(v['turn.curvature_margin']),
        kappa_max=curvature_bounds(rmin, v['turn.speed'], vehicle, limits).kappa_max,
        design_rate_fraction=_design_fraction(v['turn.design_rate_fraction']),
        objective=require_choice('turn.objective', v['turn.objective'], OBJECTIVES),
        max_length=float(v['turn.max_length']) or None)
    if settings.objective == 'gentlest' and settings.kind == 'auto' and not (
            settings.max_length or settings.max_depth):
        raise ValueError("turn.objective 'gentlest' needs a budget: turn.max_length or "
                         'turn.max_depth > 0 (without one the gentlest turn is infinitely long)')
    if trial:
        # A trial plan refuses a width the chosen turn cannot reach within the
        # limits, now rather than at the next pass end.
        turn = plan_turn(request(settings, first_side(settings)))
        _check_message_sizes(turn, settings)
    return settings


def first_side(settings: Settings) -> str:
    """Return the side of the first turn: ``turn.side``, or left when it alternates."""
    return 'left' if settings.side == 'alternate' else settings.side


def _design_fraction(value) -> float:
    f = require_finite('turn.design_rate_fraction', value)
    if not 0.0 < f <= 1.0:
        raise ValueError(f'turn.design_rate_fraction must be within (0, 1] (the share of '
                         f'vehicle.max_steering_rate that turns are planned to), got {value!r}')
    return f


def _margin(value) -> float:
    margin = require_finite('turn.curvature_margin', value)
    if not 0.0 <= margin <= 0.5:
        raise ValueError(f'turn.curvature_margin must be within [0, 0.5] (a fraction of the '
                         f'curvature 1/Rmin kept in reserve), got {value!r}')
    return margin


#: Largest turn_path and steering/trajectory a turn may produce: beyond these
#: building the messages would stall the node's only executor for seconds.
MAX_PATH_POSES = 100_000
MAX_TRAJECTORY_POINTS = 200_000


def _check_message_sizes(turn, s):
    poses = turn.length / s.path_spacing
    if poses > MAX_PATH_POSES:
        raise ValueError(f'turn_path would have {poses:,.0f} poses (length {turn.length:.6g} m '
                         f'/ stream.path_spacing {s.path_spacing:g} m), over {MAX_PATH_POSES:,}; '
                         f'raise stream.path_spacing')
    points = turn.duration * s.control_rate
    if points > MAX_TRAJECTORY_POINTS:
        raise ValueError(f'steering/trajectory would have {points:,.0f} points (duration '
                         f'{turn.duration:.6g} s * stream.control_rate {s.control_rate:g} Hz), '
                         f'over {MAX_TRAJECTORY_POINTS:,}; lower the control rate or raise '
                         f'the speed')


def request(settings: Settings, side: str) -> TurnRequest:
    """Build the core's turn request for ``settings`` towards ``side``."""
    s = settings
    # The machine's Rmin stays its curvature limit (kappa_max); only the plan
    # keeps the margin.
    return TurnRequest(s.kind, s.width, s.rmin / (1.0 - s.curvature_margin), s.speed, side,
                       skip=s.skip, max_depth=s.max_depth, vehicle=s.vehicle, limits=s.limits,
                       design_rate_fraction=s.design_rate_fraction, objective=s.objective,
                       max_length=s.max_length)


def machine_from(values: dict, vehicle: Vehicle) -> 'Machine':
    """Return the footprint of ``values``: the body about ``vehicle``'s axles, the implement."""
    from headland_turns.core.footprint import machine_for, Mounted, Trailed
    v = values
    kind = require_choice('implement.type', v['implement.type'], IMPLEMENTS)
    if kind == 'mounted':
        return machine_for(vehicle, Mounted(v['implement.width'], v['implement.offset'],
                                            v['implement.depth']))
    if kind == 'trailed':
        return machine_for(vehicle, Trailed(v['implement.width'], v['implement.drawbar'],
                                            v['implement.hitch'], v['implement.depth']))
    return machine_for(vehicle)


def follow_options(settings: Settings) -> FollowOptions:
    """Build the core follower's options from the planner's ``settings``."""
    s = settings
    # The node follows within the steering limits: its settings always have them.
    assert s.limits is not None, 'the follower needs the steering limits (limited=True)'
    # Odometry's orientation must be as level as a pass end's.
    limits = s.limits
    # The identifying follower may correct up to what the wheels can reach
    # (their angle limit), not only to Rmin, the plan's radius: a machine that
    # slips 10 % cannot drive a 1/Rmin arc with its wheels held at 1/Rmin.
    kappa_max = s.kappa_max
    if s.follow and s.identify and limits.max_angle is not None:
        reach = angle_curvature_limit(s.vehicle, limits.max_angle)
        kappa_max = max(kappa_max, min(reach, 0.99 * s.vehicle.max_curvature()))
    # Every streamed command stays within the machine's steering rate: the plan
    # keeps (1 - turn.design_rate_fraction) of it for the corrections.
    return FollowOptions(
        vehicle=s.vehicle, speed=s.speed, control_rate=s.control_rate,
        max_angle=limits.max_angle, kappa_max=kappa_max, steering_lag=s.steering_lag,
        odom_timeout=s.odom_timeout, odometry=s.follow, max_offset=s.max_offset,
        level_tolerance=s.level_tolerance, gains=s.gains, estimate_grip=s.estimate_grip,
        grip_distance=s.grip_distance, identify=s.follow and s.identify,
        max_rate=limits.max_rate, miss_lateral=s.miss_lateral, miss_heading=s.miss_heading,
        fix_smoothing=s.fix_smoothing if s.identify else 0.0, govern_speed=s.govern_speed)
