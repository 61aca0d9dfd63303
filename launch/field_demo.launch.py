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
Launch the planner and the field simulator together (ROS 2 Jazzy launch_ros API).

    ros2 launch headland_turns field_demo.launch.py
    ros2 launch headland_turns field_demo.launch.py use_sim_time:=false \
        actuator_lag:=0.1 namespace:=tractor1
    ros2 launch headland_turns field_demo.launch.py follow:=true \
        actuator_lag:=0.2 steering_lag:=0.2

With ``use_sim_time:=true`` (the default) the simulator publishes ``/clock``
and steps in lockstep with the planner, which follows it; with ``false`` both
run on the wall clock.  The simulator reads the planner's parameter file too,
for the vehicle and the control rate.  ``python -m headland_turns.tools.field_demo``
(``make run``) does the same without launch and prints the closing errors.
"""

import os

from ament_index_python.packages import get_package_share_directory
from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node
from launch_ros.parameter_descriptions import ParameterValue


def generate_launch_description():
    """Describe the planner and the simulator, their parameter files, namespace and clock."""
    config = os.path.join(get_package_share_directory('headland_turns'), 'config')
    namespace = LaunchConfiguration('namespace')
    params_file = LaunchConfiguration('params_file')
    sim_time = ParameterValue(LaunchConfiguration('use_sim_time'), value_type=bool)
    return LaunchDescription([
        DeclareLaunchArgument('namespace', default_value='field_demo',
                              description='namespace of both nodes and their topics'),
        DeclareLaunchArgument('params_file',
                              default_value=os.path.join(config, 'planner.yaml'),
                              description='planner parameter file (vehicle, turn, stream)'),
        DeclareLaunchArgument('sim_params_file',
                              default_value=os.path.join(config, 'field_sim.yaml'),
                              description='simulator parameter file (sim, actuator, field)'),
        DeclareLaunchArgument('use_sim_time', default_value='true',
                              description='the simulator owns the time and publishes /clock'),
        DeclareLaunchArgument('actuator_lag', default_value='0.0',
                              description='steering actuator time constant, s (0: ideal)'),
        DeclareLaunchArgument('steering_lag', default_value='0.0',
                              description='the lag the planner inverts (vehicle.steering_lag), '
                              's: set it to actuator_lag'),
        DeclareLaunchArgument('follow', default_value='false',
                              description='odometry-indexed setpoints (follow.odometry)'),
        Node(
            package='headland_turns',
            executable='planner',
            name='headland_planner',
            namespace=namespace,
            parameters=[params_file, {
                'use_sim_time': sim_time,
                'follow.odometry': ParameterValue(LaunchConfiguration('follow'),
                                                  value_type=bool),
                'vehicle.steering_lag': ParameterValue(LaunchConfiguration('steering_lag'),
                                                       value_type=float)}],
            output='screen',
            emulate_tty=True,
        ),
        Node(
            package='headland_turns',
            executable='field_sim',
            name='field_sim',
            namespace=namespace,
            parameters=[params_file, LaunchConfiguration('sim_params_file'),
                        {'sim.publish_clock': sim_time,
                         'actuator.time_constant': ParameterValue(
                             LaunchConfiguration('actuator_lag'), value_type=float)}],
            output='screen',
            emulate_tty=True,
        ),
    ])
