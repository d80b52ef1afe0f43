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
  <test_depend>gtest</test_depend>
</package>
