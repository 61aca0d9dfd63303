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
scipy's scalar solvers and quadrature, imported when a turn is first solved for.

``import scipy.optimize`` (and ``scipy.integrate``, which imports it) costs
about a second of CPU: it brings in scipy.linalg and scipy.sparse.  The
simulator and the tools that never solve for a turn should not pay that at
start-up; the planner pays it once, as it starts (``load``).  These forward to
scipy's ``brentq``, ``minimize_scalar`` and ``quad`` unchanged; the import
inside costs well under a microsecond once the module is loaded.
"""

import importlib
from typing import Any


def load() -> None:
    """
    Import scipy's solvers now: for a node that plans, before it is ready.

    A process that will solve should pay the import at start-up, not in its
    first pass end's callback (where it is a second's latency, and a Ctrl-C
    that comes meanwhile waits for the import to finish).
    """
    for module in ('scipy.optimize', 'scipy.integrate', 'scipy.spatial.transform'):
        importlib.import_module(module)


def brentq(f: Any, a: float, b: float, **options: Any) -> Any:
    """Find a root of ``f`` in the bracket [a, b]: ``scipy.optimize.brentq``."""
    from scipy.optimize import brentq as solve
    return solve(f, a, b, **options)


def minimize_scalar(f: Any, **options: Any) -> Any:
    """Minimise a scalar function: ``scipy.optimize.minimize_scalar``."""
    from scipy.optimize import minimize_scalar as solve
    return solve(f, **options)


def quad(f: Any, a: float, b: float, **options: Any) -> Any:
    """Integrate ``f`` over [a, b]: ``scipy.integrate.quad``."""
    from scipy.integrate import quad as integrate
    return integrate(f, a, b, **options)
