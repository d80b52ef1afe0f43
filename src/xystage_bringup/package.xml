<?xml version="1.0"?>
<package format="2">
  <name>xystage_bringup</name>
  <version>0.1.0</version>
  <description>Stack-level package of xystage: owns the repository's top-level launch/, config/ and test/
    folders (through relative links) so that roslaunch, $(find) and rostest can resolve them.</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <exec_depend>xystage_msgs</exec_depend>
  <exec_depend>xystage_driver</exec_depend>
  <test_depend>rostest</test_depend>
</package>
