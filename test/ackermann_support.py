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
Make ackermann_msgs importable for the tests, building it when no registry has it.

The node publishes ``ackermann_cmd`` only when ackermann_msgs imports.  On a
real Jazzy machine it comes from the distribution; here it is generated from
its two message definitions by ``tools/build_ackermann_msgs.sh`` into a prefix
beside the venv, once, and then loaded into this process.  The dynamic loader
reads LD_LIBRARY_PATH only at start-up, so the typesupport libraries are
preloaded with ctypes; subprocesses get the variables in their environment.
"""

import ctypes
import os
import pathlib
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _prepend(var, value):
    parts = [p for p in os.environ.get(var, '').split(os.pathsep) if p]
    if value not in parts:
        os.environ[var] = os.pathsep.join([value] + parts)


def ensure_ackermann_msgs() -> str:
    """Return how ackermann_msgs was found ('installed' or the prefix built)."""
    try:
        import ackermann_msgs.msg  # noqa: F401
        return 'installed'
    except ImportError:
        pass
    prefix = pathlib.Path(os.environ.get('HEADLAND_ACKERMANN_PREFIX',
                                         pathlib.Path(sys.prefix) / 'ackermann_msgs_prefix'))
    if not (prefix / 'env.sh').exists():
        env = dict(os.environ, VIRTUAL_ENV=sys.prefix)
        subprocess.run(['bash', str(ROOT / 'tools' / 'build_ackermann_msgs.sh'), str(prefix)],
                       check=True, env=env, stdout=subprocess.DEVNULL, timeout=600)
    site = prefix / 'lib' / f'python{sys.version_info[0]}.{sys.version_info[1]}' / 'site-packages'
    _prepend('AMENT_PREFIX_PATH', str(prefix))
    _prepend('PYTHONPATH', str(site))
    _prepend('LD_LIBRARY_PATH', str(prefix / 'lib'))
    sys.path.insert(0, str(site))
    for lib in sorted((prefix / 'lib').glob('libackermann_msgs__*.so')):
        ctypes.CDLL(str(lib), mode=ctypes.RTLD_GLOBAL)
    import ackermann_msgs.msg  # noqa: F401, F811
    return str(prefix)
