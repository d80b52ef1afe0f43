<?xml version="1.0"?>
<package format="2">
  <name>xystage_bringup</name>
  <version>0.1.0</version>
  <description>Stack-level package of xystage: owns the repository's top-level launch/, config/ and test/
    folders (through relative links) so that roslaunch, $(find) and rostest can resolve them; the stage's
    URDF, rviz config, web page and boot unit; the user tools (stage_client, stage_config, stage_report,
    experiment_suite, stage_viz, live_view).</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>actionlib</depend>
  <depend>rosbag</depend>
  <depend>roscpp</depend>
  <depend>std_msgs</depend>
  <depend>topic_tools</depend>
  <depend>trajectory_msgs</depend>
  <depend>xystage_msgs</depend>
  <exec_depend>actionlib_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>dynamic_reconfigure</exec_depend>
  <exec_depend>geometry_msgs</exec_depend>
  <exec_depend>nodelet</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-tornado</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>robot_state_publisher</exec_depend>
  <exec_depend>rospy</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>visualization_msgs</exec_depend>
  <exec_depend>xystage_driver</exec_depend>
  <test_depend>rostest</test_depend>
  <test_depend>xystage_control</test_depend>
</package>
