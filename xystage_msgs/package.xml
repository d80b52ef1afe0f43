<?xml version="1.0"?>
<package format="2">
  <name>xystage_msgs</name>
  <version>0.1.0</version>
  <description>The whole ROS interface of the xystage stack: stage state, lossless sample blocks,
    model services and the trajectory action. Every field is in SI units (m, V, s, N, Hz, kg, rad).</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>actionlib_msgs</depend>
  <depend>trajectory_msgs</depend>
  <depend>sensor_msgs</depend>
  <exec_depend>message_runtime</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
</package>
