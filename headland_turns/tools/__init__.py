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
The command-line tools of headland_turns, for people at a terminal.

- ``cli``         ``python -m headland_turns plan | sweep | algorithm1``
- ``sweep``       auto against the paper's turns over a range of working widths
- ``report``      summaries and profile tables of a planned turn
- ``plotting``    the figure sheets
- ``field_demo``  the planner and the simulated tractor on a field (``make run``)
"""
