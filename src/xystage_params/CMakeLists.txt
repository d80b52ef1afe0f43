cmake_minimum_required(VERSION 3.10)
project(xystage_params)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS roscpp xmlrpcpp)
find_package(yaml-cpp REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_params xystage_params_ros
  CATKIN_DEPENDS roscpp xmlrpcpp
)

include_directories(include)

# ROS-free and header-only: config_error.h (what a config struct's validate() throws, number parsing); the
# driver's and the model's cores need only the include folder.

# The loader: a parameter tree (XmlRpcValue, no master needed) with key -> field bindings, sources and
# defaults, and the same tree read from YAML files without a master (yaml_params.h: the CLI tools and tests).
# No roscpp: the model's ROS-free core and its CLI tools link it.
add_library(xystage_params src/param_tree.cpp src/yaml_params.cpp)
target_include_directories(xystage_params SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(xystage_params ${xmlrpcpp_LIBRARIES} yaml-cpp)

# The one function that fetches the tree from the master.
add_library(xystage_params_ros src/ros_param_tree.cpp)
target_include_directories(xystage_params_ros SYSTEM PUBLIC ${catkin_INCLUDE_DIRS})
target_link_libraries(xystage_params_ros xystage_params ${catkin_LIBRARIES})

install(TARGETS xystage_params xystage_params_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # No master: the tree is built in the test.
  catkin_add_gtest(test_param_tree test/test_param_tree.cpp test/test_yaml_params.cpp)
  target_include_directories(test_param_tree SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_param_tree xystage_params GTest::gtest_main)
endif()
