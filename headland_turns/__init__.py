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
headland_turns: smooth headland turns for tractors, and the steering that drives them.

- ``core``   the mathematics and the state machines: numpy and scipy, no ROS
- ``ros``    the nodes and their adapters: where rclpy and the messages begin
- ``tools``  the command-line tools: plan, sweep, report, plots, the field demo
"""

__version__ = '0.1.0'
