"""
The life of a node process, shared by the console scripts.

``spin_node`` initialises rclpy, builds the node, spins until Ctrl-C or
shutdown and shuts down cleanly; a node refused by its own parameter
validation exits with status 2 and the reason, not a traceback.
"""

import signal

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException


def spin_node(node_class, label: str, args=None) -> int:
    """Run ``node_class()`` until Ctrl-C or shutdown; return the exit status."""
    # rclpy's own handler shuts the context down on Ctrl-C, and spin() then
    # returns; Python's KeyboardInterrupt, raised wherever the main thread
    # happens to be, could leave a handle in use and hang destroy_node().
    signal.signal(signal.SIGINT, lambda signum, frame: None)
    rclpy.init(args=args)
    try:
        node = node_class()
    except (ValueError, ParameterException) as exc:
        print(f'headland_turns {label}: invalid parameters: {exc}', flush=True)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
