cmake_minimum_required(VERSION 3.10)
project(xystage_msgs)

find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs actionlib_msgs trajectory_msgs sensor_msgs)

# Every file in msg/, srv/ and action/ is part of the interface.
add_message_files(DIRECTORY msg)
add_service_files(DIRECTORY srv)
add_action_files(DIRECTORY action)

generate_messages(DEPENDENCIES std_msgs geometry_msgs actionlib_msgs trajectory_msgs sensor_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs actionlib_msgs trajectory_msgs sensor_msgs)

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # The generated interface imports and has its documented fields (python, no other node).
  add_rostest(test/msgs_interface.test)
endif()
