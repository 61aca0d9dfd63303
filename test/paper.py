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

"""The paper's data (Boryga et al. 2025, section 3), shared by the tests."""

import math

from headland_turns.core.steering import Vehicle

RMIN = 3.25
SPEED = 2.0 * math.pi / 3.0
VEHICLE_II = Vehicle('II', ltf=0.65, ltr=0.8, btf=1.65, btr=0.8)
VEHICLE_I = Vehicle('I', ltf=0.65, btf=1.65, btr=0.8)
