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

"""ament_python packaging of headland_turns."""

from glob import glob

from setuptools import find_packages, setup

package_name = 'headland_turns'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
        ('share/' + package_name + '/config/fields', glob('config/fields/*.geojson')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools', 'numpy', 'scipy', 'PyYAML', 'matplotlib'],
    extras_require={
        'test': ['pytest', 'hypothesis', 'mpmath', 'flake8', 'pydocstyle'],
    },
    zip_safe=True,
    maintainer='headland_turns developers',
    maintainer_email='dev@headland-turns.invalid',
    description='Smooth headland turns and per-wheel steering setpoints for tractors.',
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'planner = headland_turns.ros.planner:main',
            'field_sim = headland_turns.ros.field_sim:main',
        ],
    },
)
