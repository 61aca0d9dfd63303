# Parameters of the headland_turns planner node, loaded with
#   ros2 run headland_turns planner --ros-args --params-file config/planner.yaml
# The CLI (python -m headland_turns plan --config config/planner.yaml) reads the
# same file.  SI units, angles in radians.  Default machine: the paper's tractor
# (Boryga et al. 2025, section 3), model II (all-wheel steering).
/**:
  ros__parameters:
    vehicle:
      model: "II"              # "I": front-axle steering, "II": all-wheel steering
      rmin: 3.25               # minimum turning radius of the reference point, m
      ltf: 0.65                # reference point to front axle, m
      ltr: 0.8                 # reference point to rear axle, m
      btf: 1.65                # front track width, m
      btr: 0.8                 # rear track width, m
      max_steering_angle: 0.6  # largest wheel angle, rad (34.4 deg)
      max_steering_rate: 1.0   # largest wheel angle rate, rad/s (57.3 deg/s)
      steering_lag: 0.0        # first-order time constant of the steering actuators, s;
                               # the streamed angles become angle + lag * rate (0: none)
      joint_names: ["front_left_steering_joint", "front_right_steering_joint",
                    "rear_left_steering_joint", "rear_right_steering_joint"]
    turn:
      type: "auto"             # auto (shortest smooth turn within the limits), or the
                               # paper's u, omega, classic-u, classic-omega
      width: 16.0              # working width: distance between passes, m
      side: "alternate"        # left, right or alternate (flips every turn)
      speed: 2.0943951023931953  # 2 pi / 3 m/s, the paper's speed
      skip: 1                  # the next pass is this many working widths away
      max_depth: 0.0           # headland depth available past the pass end, m (0: no limit)
    stream:
      control_rate: 50.0       # steering setpoints per second, Hz
      path_spacing: 0.1        # distance between poses of turn_path, m
    follow:
      odometry: false          # index setpoints by the progress measured on odom, not by time
      odom_timeout: 0.5        # older odometry stops the turn, s
      max_offset: 1.0          # farther from the path stops the turn, m
      estimate_grip: false     # measure the grip from odom's yaw rate and steer by it (slip)
      grip_distance: 5.0       # the grip estimate forgets over this distance, m
