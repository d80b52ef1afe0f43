<?xml version="1.0"?>
<package format="2">
  <name>xystage_params</name>
  <version>0.1.0</version>
  <description>The one parameter loader of xystage: maps rosparam keys to the fields of ROS-free config
    structs, accepts YAML 1.1 number-strings (3.206e4), refuses wrong types, logs every default it used with
    its value, and turns a config struct's ConfigError (a field path) into an error naming the full key and
    the file it came from.</description>
  <maintainer email="xystage@example.org">xystage developers</maintainer>
  <license>BSD-3-Clause</license>

  <buildtool_depend>catkin</buildtool_depend>
  <depend>roscpp</depend>
  <depend>xmlrpcpp</depend>
  <depend>yaml-cpp</depend>
  <test_depend>gtest</test_depend>
</package>
