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
Launch the headland_turns planner with a parameter file (ROS 2 Jazzy launch_ros API).

    ros2 launch headland_turns planner.launch.py
    ros2 launch headland_turns planner.launch.py namespace:=tractor1 \
        params_file:=/path/to/my_tractor.yaml use_sim_time:=true
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node


def generate_launch_description():
    """Describe the planner node, its parameter file, namespace and clock."""
    default_params = os.path.join(get_package_share_directory('headland_turns'),
                                  'config', 'planner.yaml')
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='',
                              description='namespace of the planner and its topics'),
        DeclareLaunchArgument('params_file', default_value=default_params,
                              description='parameter file (vehicle, turn, stream)'),
        DeclareLaunchArgument('use_sim_time', default_value='false',
                              description='follow /clock instead of the wall clock'),
        Node(
            package='headland_turns',
            executable='planner',
            name='headland_planner',
            namespace=LaunchConfiguration('namespace'),
            parameters=[LaunchConfiguration('params_file'),
                        {'use_sim_time': LaunchConfiguration('use_sim_time')}],
            output='screen',
            emulate_tty=True,
        ),
    ])
