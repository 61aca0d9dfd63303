<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<!--
  Local rebuild of the ackermann_msgs interface package (Ackermann steering
  drive commands). No package registry ships it for ROS 2 Jazzy on PyPI, so
  tools/build_ackermann_msgs.sh generates it from the .msg files here.
-->
<package format="3">
  <name>ackermann_msgs</name>
  <version>2.0.2</version>
  <description>Messages for commanding robots with Ackermann steering (locally generated).</description>
  <maintainer email="dev@headland-turns.invalid">headland_turns developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>

  <depend>std_msgs</depend>

  <exec_depend>rosidl_default_runtime</exec_depend>

  <member_of_group>rosidl_interface_packages</member_of_group>

  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
