cmake_minimum_required(VERSION 3.10)
project(xystage_params)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS roscpp xmlrpcpp)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_params
  CATKIN_DEPENDS roscpp xmlrpcpp
)

include_directories(include)

# ROS-free and header-only: config_error.h (what a config struct's validate() throws, number parsing); the
# driver's and the model's cores need only the include folder.

# The loader: a parameter tree (XmlRpcValue, no master needed) with key -> field bindings, sources and
# defaults; plus the one function that fetches the tree from the master.
add_library(xystage_params src/param_tree.cpp src/ros_param_tree.cpp)
target_include_directories(xystage_params SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(xystage_params ${catkin_LIBRARIES})

install(TARGETS xystage_params
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # No master: the tree is built in the test.
  catkin_add_gtest(test_param_tree test/test_param_tree.cpp)
  target_link_libraries(test_param_tree xystage_params GTest::gtest_main)
endif()
