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
Test environment: DDS on loopback only, a domain of this run's own, logs in the tree.

These are set before any test imports rclpy, and subprocesses inherit them.
"""

import faulthandler
import os
import pathlib
import sys

import pytest
from hypothesis import settings

ROOT = pathlib.Path(__file__).resolve().parents[1]

os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
# A domain of this run's own, so that concurrent runs don't cross-talk, and one
# for each pytest-xdist worker (gw0, gw1, ...), whose namespaces would otherwise
# collide (each counts its own from 1): the domains 1..101 that Linux leaves
# DDS the ports of, split into one band per worker.
_WORKER = os.environ.get('PYTEST_XDIST_WORKER', '')
_WORKERS = max(1, int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1') or 1))
_BAND = 101 // _WORKERS
os.environ.setdefault('ROS_DOMAIN_ID', str(os.getpid() % _BAND + 1))
if _WORKER.startswith('gw'):
    os.environ['ROS_DOMAIN_ID'] = str((int(os.environ['ROS_DOMAIN_ID']) - 1) % _BAND + 1
                                      + _BAND * (int(_WORKER[2:]) % _WORKERS))
os.environ.setdefault('ROS_LOG_DIR', str(ROOT / 'log' / 'ros'))
os.environ.setdefault('AMENT_PREFIX_PATH', sys.prefix)
os.environ.setdefault('MPLBACKEND', 'Agg')
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# CI (.ci/run sets CI=true) draws the same examples every run: the property
# tests' time is then the same on every clean machine, and a failure found there
# is reproduced by running again.  A local run draws new examples each time and
# keeps exploring.
settings.register_profile('ci', derandomize=True, database=None)
if os.environ.get('CI'):
    settings.load_profile('ci')

# Before any test imports headland_turns.ros.planner, so that its optional
# ackermann_cmd publisher exists and is tested for real.
from ackermann_support import ensure_ackermann_msgs  # noqa: E402

ACKERMANN = ensure_ackermann_msgs()

# A deadlock inside the DDS library can hold the GIL, where no Python timeout
# runs: this C-level watchdog prints every thread's stack and exits, so that a
# hung run fails in half an hour with the evidence instead of hanging CI.
faulthandler.dump_traceback_later(1800, exit=True)


@pytest.fixture(scope='module')
def ros():
    """Give a test module one rclpy context with a background executor."""
    from ros_harness import RosFixture
    fixture = RosFixture()
    yield fixture
    fixture.close()


#: The files that take longest, longest first: pytest-xdist (with
#: --no-loadscope-reorder, as make test runs it; by default it puts the files
#: with the most tests first) hands files out in collection order, so starting
#: these first keeps one worker from running the longest alone at the end
#: while the other idles (the suite's wall time).
LONGEST_FIRST = ('test_field_demo.py', 'test_shutdown.py', 'test_whole_field.py',
                 'test_follow_untold.py', 'test_field_sim.py', 'test_closed_loop.py',
                 'test_follow_closed_loop.py', 'test_auto.py', 'test_headland.py',
                 'test_cli.py', 'test_follow.py', 'test_tracking.py', 'test_sweep.py',
                 'test_node_subprocess.py', 'test_mypy.py', 'test_auto_exact.py',
                 'test_colcon.py')


def pytest_collection_modifyitems(items):
    """Mark tests using the ``ros`` fixture ``ros``; put the longest files first."""
    for item in items:
        if 'ros' in getattr(item, 'fixturenames', ()):
            item.add_marker(pytest.mark.ros)
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    # sort is stable: within a file, and among the other files, the order stays.
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
