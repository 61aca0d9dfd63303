<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>headland_turns</name>
  <version>0.1.0</version>
  <description>
    Smooth headland turns for autonomous tractors (U-turn and Omega-turn with
    trigonometric transition curves, Boryga et al. 2025) and the per-wheel
    steering setpoints that drive them.
  </description>
  <maintainer email="dev@headland-turns.invalid">headland_turns developers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>std_msgs</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nav_msgs</exec_depend>
  <exec_depend>sensor_msgs</exec_depend>
  <exec_depend>trajectory_msgs</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>std_srvs</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>rcl_interfaces</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-scipy</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-shapely</exec_depend>
  <!-- The whole-field demo: WGS84 fields (pyproj) and its rosbag2 recording (rosbags,
       which has no rosdep key: requirements.txt pins it). -->
  <exec_depend>python3-pyproj</exec_depend>
  <!-- Optional at run time: published only when importable. -->
  <exec_depend>ackermann_msgs</exec_depend>
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>

  <test_depend>ament_flake8</test_depend>
  <test_depend>ament_pep257</test_depend>
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <test_depend>python3-mpmath</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
