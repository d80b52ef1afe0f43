<?xml version="1.0"?>
<package format="2">
  <name>xystage_driver</name>
  <version>0.1.0</version>
  <description>Owns the XY stage's device and its 20 kHz sample loop: a plant simulator of the paper's
    stage (default) or an NI-6221 DAQ through comedilib, the safety layer, and the ROS driver nodelet.</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>eigen</build_depend>
  <build_export_depend>eigen</build_export_depend>
  <build_depend>libcomedi-dev</build_depend>
  <depend>libpng-dev</depend>
  <exec_depend>libcomedi0</exec_depend>
  <depend>diagnostic_updater</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>rosgraph_msgs</depend>
  <depend>roscpp</depend>
  <depend>sensor_msgs</depend>
  <depend>std_msgs</depend>
  <depend>xystage_msgs</depend>
  <depend>xystage_params</depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rosbag</test_depend>
  <test_depend>rospy</test_depend>
  <!-- The rostests in test/ start the driver through launch/driver.launch and config/ of xystage_bringup, which
       is not declared here: it exec_depends on this package, and catkin refuses the cycle. -->

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
