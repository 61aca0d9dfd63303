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
The life of a node process, shared by the console scripts.

``spin_node`` initialises rclpy, builds the node, spins until Ctrl-C (SIGINT),
SIGTERM or shutdown and shuts down cleanly; a node refused by its own
parameter validation exits with status 2 and the reason, not a traceback.
SIGUSR1 dumps every thread's stack to stderr.  ``run_node`` is a console
script's whole life: it spins, then ends the process at once.

Why the signals are ours, not rclpy's: rclpy's own handler shuts the context
down from the signal, wherever the main thread is.  A callback then running
(the simulator publishing odometry, the planner building a wait set) raised
``RCLError: publisher's context is invalid`` and the process exited 1 with a
traceback, in 17 of 20 Ctrl-Cs of a planner and a simulator seen here; a
wake-up it lost kept a process in ``rcl_wait``.  Here a signal only sets a
flag, the main thread sees it between callbacks (at most ``STOP_POLL``
later), and the teardown runs in order on a valid context.
"""

import ctypes
import faulthandler
import gc
import os
import signal
import sys
import threading

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.signals import SignalHandlerOptions

#: Longest the executor waits before the main thread looks at the stop flag, s.
STOP_POLL = 0.25
#: Longest the teardown may take before the process is ended anyway, s.
TEARDOWN_DEADLINE = 3.0
#: Longest the callback running at a signal may take to return, s.
STOP_DEADLINE = 3.0


def _stop_on_signals() -> threading.Event:
    stop = threading.Event()

    def handler(number, frame):
        if stop.is_set():
            # A second Ctrl-C: whatever is keeping the first from working,
            # show it and go now.
            faulthandler.dump_traceback(all_threads=True)
            _exit(128 + number)
        stop.set()
        # A callback that never returns would keep the main loop from seeing
        # the flag: bound that too (the teardown re-arms its own deadline).
        faulthandler.dump_traceback_later(STOP_DEADLINE, exit=True)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, handler)
    # kill -USR1 <pid> writes every thread's stack to stderr: what a process
    # that does not stop is doing (the field demo asks before it kills).
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    return stop


def executor_for(node):
    """
    Return the executor to spin ``node`` with: rclpy's EventsExecutor on the wall clock.

    Measured side by side (bench/bench_node.py, bench/bench_cpu.py): its
    dispatch is in C++, so a pass end reaches the planner's callback and its
    path leaves sooner (p50 and p99) than with SingleThreadedExecutor, which
    rebuilds its wait set in Python at every wake-up, and a 100 Hz stream
    costs less CPU.  On sim time the SingleThreadedExecutor: the lockstep with
    the simulator's /clock is what the sim-time tests hold, on that executor.
    """
    sim_time = node.get_parameter('use_sim_time').value
    return SingleThreadedExecutor() if sim_time else EventsExecutor()


def spin_node(node_class, label: str, args=None, executor_class=SingleThreadedExecutor) -> int:
    """
    Run ``node_class()`` until Ctrl-C, SIGTERM or shutdown; return the exit status.

    ``executor_class`` is there for ``bench/bench_cpu.py``, which measures the
    executors side by side; ``None`` is ``executor_for(node)``.
    """
    stop = _stop_on_signals()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = node_class()
    except (ValueError, ParameterException) as exc:
        print(f'headland_turns {label}: invalid parameters: {exc}', flush=True)
        rclpy.try_shutdown()
        return 2
    executor = executor_for(node) if executor_class is None else executor_class()
    executor.add_node(node)
    # What the imports and the node built lives as long as the process: out
    # of the collector's sight, a full collection in a callback (a pass end's
    # path) walks only what the callbacks made since, not every module object.
    gc.freeze()
    try:
        while not stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=STOP_POLL)
    except ExternalShutdownException:
        pass
    finally:
        _teardown(executor, node)
    return 0


def run_node(node_class, label: str, args=None, executor_class=SingleThreadedExecutor):
    """Spin ``node_class()`` as ``spin_node`` does, then end the process with its status."""
    status = spin_node(node_class, label, args, executor_class)
    # The node is destroyed and rclpy shut down (its log flushed) by now.
    # What is left is the interpreter's finalisation, which with Fast DDS's
    # static state takes about 0.9 s of a loaded 2-core machine against
    # 0.2 s for the whole stop without it, and runs with no watchdog.
    _exit(status)


def _exit(status: int):
    """End the process at once, with Python's and C's output buffers written."""
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):   # a closed pipe or stream: nothing to save
            pass
    ctypes.CDLL(None).fflush(None)      # rcutils may log through C's stdout
    os._exit(status)


def _teardown(executor, node):
    """Destroy the node and shut rclpy down, within TEARDOWN_DEADLINE whatever happens."""
    # Destroying the DDS participant can deadlock inside Fast DDS while it
    # handles a peer's departure (seen in rcl_node_fini with the GIL held), where
    # no Python timer runs: this C-level watchdog prints every stack and ends
    # the process.  Whatever the node had to say is published before this.
    sys.stdout.flush()
    faulthandler.dump_traceback_later(TEARDOWN_DEADLINE, exit=True)
    try:
        executor.shutdown(timeout_sec=TEARDOWN_DEADLINE)
        node.destroy_node()
        rclpy.try_shutdown()
    finally:
        faulthandler.cancel_dump_traceback_later()
