"""
The ROS 2 side of headland_turns: everything that imports rclpy or a message package.

- ``planner``     the planner node: pass ends in, turn_path and steering setpoints out
- ``field_sim``   the simulated tractor node: a field worked in sim time, in lockstep
- ``parameters``  parameter descriptors over the core's one parameter table
- ``messages``    core types to ROS messages
- ``interface``   topic names, QoS profiles, and the events on turn_status and sim_status
- ``entry``       a node's ``main()``: init, spin, and a shutdown that always ends

The mathematics and the state machines live in ``headland_turns.core``.
"""
