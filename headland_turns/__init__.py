"""
headland_turns: smooth headland turns for tractors, and the steering that drives them.

- ``core``   the mathematics and the state machines: numpy and scipy, no ROS
- ``ros``    the nodes and their adapters: where rclpy and the messages begin
- ``tools``  the command-line tools: plan, sweep, report, plots, the field demo
"""

__version__ = '0.1.0'
