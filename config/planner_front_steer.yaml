# A second example machine: a front-axle-steered (model I) row-crop tractor
# with a 2.6 m wheelbase.  In model I the rear axle does not steer, so the
# reference point sits on it: LTF is the wheelbase and LTR is 0.
/**:
  ros__parameters:
    vehicle:
      model: "I"
      rmin: 4.5
      ltf: 2.6
      ltr: 0.0
      btf: 1.8
      btr: 1.8
      max_steering_angle: 0.75
      max_steering_rate: 0.5
      joint_names: ["front_left_steering_joint", "front_right_steering_joint"]
    turn:
      type: "auto"
      width: 18.0
      side: "alternate"
      speed: 2.5
      skip: 1
      max_depth: 0.0
    stream:
      control_rate: 50.0
      path_spacing: 0.1
