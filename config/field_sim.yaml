# Parameters of the headland_turns field simulator (a kinematic tractor), loaded
# after the planner's file, which gives it the vehicle and the control rate:
#   ros2 run headland_turns field_sim --ros-args \
#     --params-file config/planner.yaml --params-file config/field_sim.yaml
# SI units, angles in radians.  `make run` (python -m headland_turns.tools.field_demo)
# starts the planner and this simulator with these two files.  None of these
# names is the planner's, so a wildcard is safe, and a later `-p name:=value`
# on the command line still overrides them (a node-specific key would not).
/**:
  ros__parameters:
    sim:
      rate: 200.0              # integration steps per second of simulated time, Hz
      publish_clock: true      # own the time: publish /clock, step in lockstep with the
                               # planner (run it with use_sim_time:=true); false: wall time
      real_time_factor: 0.0    # with publish_clock: at most this many times real time
                               # (0: as fast as the planner answers)
      setpoint_timeout: 10.0   # with publish_clock: longest wait for a setpoint, s (real),
                               # then the last one is held (a stopped planner)
      publish_rate: 50.0       # odom and sim_pose messages per simulated second, Hz
      wait_for_observer: false # also wait for a sim_pose subscriber before driving
    actuator:
      time_constant: 0.0       # first-order lag of every steered wheel, s (0: ideal)
      max_rate: 0.0            # steering rate limit of every wheel, rad/s (0: none)
    field:
      passes: 6                # straight passes, with a turn between each two
      pass_length: 30.0        # m
      speed: 2.0943951023931953  # on the passes, m/s (2 pi / 3, the paper's speed)
      start_x: 0.0             # start of the first pass, m
      start_y: 30.0
      start_yaw: -1.5707963267948966  # direction of the first pass, rad (-y; the first
                                      # turn, to the left, moves the field on along +x)
      frame_id: "odom"         # fixed frame of odom, sim_pose and pass_end
