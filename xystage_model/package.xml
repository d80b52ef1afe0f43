<?xml version="1.0"?>
<package format="2">
  <name>xystage_model</name>
  <version>0.1.0</version>
  <description>Stiffness-matrix model of the XY stage's compliant mechanism (Lai, Gu and Zhu 2012,
    Sec. III-IV): hinge compliance, global stiffness and mass matrices for any topology given as data,
    statics, modes, output stiffness, design checks and NLopt design optimisation, served by the model node.</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>eigen</build_depend>
  <build_export_depend>eigen</build_export_depend>
  <depend>nlopt</depend>
  <depend>roscpp</depend>
  <depend>roslib</depend>
  <depend>xystage_msgs</depend>
  <depend>xystage_params</depend>
  <depend>geometry_msgs</depend>
  <exec_depend>xystage_bringup</exec_depend>
  <test_depend>gtest</test_depend>
  <test_depend>rostest</test_depend>
  <test_depend>rospy</test_depend>
  <test_depend>roslaunch</test_depend>
</package>
