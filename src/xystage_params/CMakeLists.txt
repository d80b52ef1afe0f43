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

# ros/: the one function that fetches the tree from the master.
add_library(xystage_params_ros src/ros/ros_param_tree.cpp)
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

  # The layer test of the whole tree (docs/architecture.md, "Layers"; src/scripts/check_layers.py): every
  # #include and add_library of the packages below against the layer table, then the test's own rules on
  # synthetic trees. Registered here, in the bottom package, since it reads every package. Nothing to build.
  set(XYSTAGE_LAYERED_PACKAGES xystage_msgs xystage_params xystage_model xystage_driver xystage_bringup)
  set(layer_packages "")
  foreach(package ${XYSTAGE_LAYERED_PACKAGES})
    set(layer_packages "${layer_packages} --package ${package}")
  endforeach()
  set(XYSTAGE_SCRIPTS ${CMAKE_CURRENT_SOURCE_DIR}/../scripts)
  catkin_run_tests_target("layers" "tree" "layers-tree.xml"
    COMMAND "/usr/bin/python3 ${XYSTAGE_SCRIPTS}/check_layers.py --root ${CMAKE_CURRENT_SOURCE_DIR}/../..${layer_packages} --junit ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/layers-tree.xml")
  catkin_run_tests_target("layers" "rules" "layers-rules.xml"
    COMMAND "/usr/bin/python3 ${XYSTAGE_SCRIPTS}/test_check_layers.py --junit ${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/layers-rules.xml")
endif()
