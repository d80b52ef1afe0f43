<?xml version="1.0"?>
<package format="2">
  <name>xystage_control</name>
  <version>0.1.0</version>
  <description>Per-axis inversion-based feedforward (Eqs. 39-42) plus discrete PID (Eq. 44) for the XY stage's
    20 kHz loop, trajectory generation, validation and metrics (ROS-free core), and the controller nodelet
    with the Trajectory action server and dynamic_reconfigure gains.</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>xystage_driver</depend>
  <depend>xystage_params</depend>
  <depend>xystage_msgs</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>actionlib</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>yaml-cpp</depend>
  <depend>nlopt</depend>
  <build_depend>eigen</build_depend>
  <build_export_depend>eigen</build_export_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>actionlib</test_depend>
  <test_depend>std_msgs</test_depend>
  <!-- test/control_nodelet.test starts the controller through launch/controller.launch and config/ of
       xystage_bringup, which is not declared here: bringup test_depends on this package for the system tests,
       and catkin refuses the cycle. -->

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
