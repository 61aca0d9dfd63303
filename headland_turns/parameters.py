"""
The planner node's parameters: declarations with descriptors, and validation.

``PARAMETERS`` is the single list of what the node accepts (name, default,
description, range); ``declare_all`` declares them on a node and
``settings_from`` turns a dict of values into validated ``Settings``,
raising ValueError with what was wrong and what is allowed.  The set-parameters
callback of the node uses the same function, so a run-time change is checked
exactly as a start-up value is.  Defaults are the paper's tractor.
"""

from dataclasses import dataclass
import math

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

from headland_turns.core.follow import FollowOptions
from headland_turns.core.frames import LEVEL_TOLERANCE
from headland_turns.core.limits import curvature_bounds, SteeringLimits
from headland_turns.core.plan import plan_turn, SIDES, TURN_KINDS, TurnRequest
from headland_turns.core.steering import Vehicle
from headland_turns.core.tracking import FeedbackGains
from headland_turns.core.validation import require_choice, require_finite, require_positive

_JOINTS = ['front_left_steering_joint', 'front_right_steering_joint',
           'rear_left_steering_joint', 'rear_right_steering_joint']

#: (name, default, description, (min, max) or None).  Lengths in m, angles in rad.
PARAMETERS = (
    ('vehicle.model', 'II', 'steering model: I (front axle) or II (all wheels)', None),
    ('vehicle.rmin', 3.25, 'minimum turning radius of the reference point, m', (0.1, 1000.0)),
    ('vehicle.ltf', 0.65, 'reference point to front axle (LTF), m', (0.001, 50.0)),
    ('vehicle.ltr', 0.8, 'reference point to rear axle (LTR), m', (0.001, 50.0)),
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
    ('stream.control_rate', 50.0, 'steering setpoints per second, Hz', (1.0, 1000.0)),
    ('stream.path_spacing', 0.1, 'distance between poses of turn_path, m', (0.001, 10.0)),
    ('pass_end.min_interval', 0.2,
     'pass ends closer together than this are refused (flood guard), s', (0.0, 3600.0)),
    ('pass_end.level_tolerance', LEVEL_TOLERANCE,
     'largest roll or pitch of a pass-end pose, rad', (0.0, 1.5)),
    ('base_frame', 'base_link', 'frame_id of the streamed setpoints', None),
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
    ('turn.curvature_margin', 0.0,
     'plan turns no tighter than Rmin / (1 - margin), so that the feedback and the grip '
     'estimate have curvature to spare', (0.0, 0.5)),
)


@dataclass(frozen=True)
class Settings:
    """Validated parameter values, as the node uses them for one turn."""

    vehicle: Vehicle
    rmin: float
    limits: SteeringLimits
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


def descriptor(name, description, bounds) -> ParameterDescriptor:
    """Build the descriptor of one parameter: its description and its range, if any."""
    d = ParameterDescriptor(name=name, description=description)
    if isinstance(bounds, tuple) and isinstance(bounds[0], int):
        d.integer_range = [IntegerRange(from_value=bounds[0], to_value=bounds[1], step=1)]
    elif bounds is not None:
        d.floating_point_range = [FloatingPointRange(from_value=float(bounds[0]),
                                                     to_value=float(bounds[1]), step=0.0)]
    return d


def declare_all(node, parameters=PARAMETERS):
    """Declare every (name, default, description, range) of ``parameters`` on ``node``."""
    for name, default, description, bounds in parameters:
        node.declare_parameter(name, default, descriptor(name, description, bounds))


def settings_from(values: dict) -> Settings:
    """Validate parameter ``values`` (name -> value) into Settings, or raise ValueError."""
    v = values
    vehicle = Vehicle(v['vehicle.model'], v['vehicle.ltf'], v['vehicle.ltr'],
                      v['vehicle.btf'], v['vehicle.btr'])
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
    limits = SteeringLimits(v['vehicle.max_steering_angle'], v['vehicle.max_steering_rate'])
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
        curvature_margin=_margin(v['turn.curvature_margin']),
        kappa_max=curvature_bounds(rmin, v['turn.speed'], vehicle, limits).kappa_max)
    # A trial plan refuses a width the chosen turn cannot reach within the
    # limits, now rather than at the next pass end.
    turn = plan_turn(request(settings, 'left' if side == 'alternate' else side))
    _check_message_sizes(turn, settings)
    return settings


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
                       skip=s.skip, max_depth=s.max_depth, vehicle=s.vehicle, limits=s.limits)


def follow_options(settings: Settings) -> FollowOptions:
    """Build the core follower's options from the node's ``settings``."""
    s = settings
    # Odometry's orientation must be as level as a pass end's.
    return FollowOptions(
        vehicle=s.vehicle, speed=s.speed, control_rate=s.control_rate,
        max_angle=s.limits.max_angle, kappa_max=s.kappa_max, steering_lag=s.steering_lag,
        odometry=s.follow, odom_timeout=s.odom_timeout, max_offset=s.max_offset,
        level_tolerance=s.level_tolerance, gains=s.gains, estimate_grip=s.estimate_grip,
        grip_distance=s.grip_distance)
