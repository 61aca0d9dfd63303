"""
The life of a node process, shared by the console scripts.

``spin_node`` initialises rclpy, builds the node, spins until Ctrl-C (SIGINT),
SIGTERM or shutdown and shuts down cleanly; a node refused by its own
parameter validation exits with status 2 and the reason, not a traceback.
SIGUSR1 dumps every thread's stack to stderr.
"""

import faulthandler
import signal
import threading

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

#: Longest the executor waits before the main thread looks at the stop flag, s.
STOP_POLL = 0.25


def spin_node(node_class, label: str, args=None) -> int:
    """Run ``node_class()`` until Ctrl-C, SIGTERM or shutdown; return the exit status."""
    # Two ways out, so that one lost wake-up cannot keep the process alive.
    # rclpy's handler shuts the context down and wakes the executor; it then
    # calls these Python handlers, which only set a flag: a KeyboardInterrupt,
    # raised wherever the main thread happens to be, could leave a handle in
    # use and hang destroy_node().  Spinning in slices lets the main thread see
    # the flag even if rclpy's wake-up never comes (seen here about once in
    # twenty Ctrl-Cs, the executor still waiting 15 s later).
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda number, frame: stop.set())
    # kill -USR1 <pid> writes every thread's stack to stderr: what a process
    # that does not stop is doing (the field demo asks before it kills).
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    rclpy.init(args=args)
    try:
        node = node_class()
    except (ValueError, ParameterException) as exc:
        print(f'headland_turns {label}: invalid parameters: {exc}', flush=True)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=STOP_POLL)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
