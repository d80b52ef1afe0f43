cmake_minimum_required(VERSION 3.10)
project(xystage_model)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS geometry_msgs roscpp roslib xystage_msgs xystage_params)
find_package(Eigen3 REQUIRED)
find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)
find_package(benchmark QUIET)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_model_core xystage_model_ros
  CATKIN_DEPENDS geometry_msgs roscpp xystage_msgs xystage_params
  DEPENDS EIGEN3
)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})

# The top-level config/ (owned by xystage_bringup) holds the stage geometry and model YAML; the CLI,
# the benchmark and the tests read them from the source tree unless told otherwise.
set(XYSTAGE_CONFIG_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../config)

# The layers (docs/architecture.md, "Layers"): nodes/ over ros/ over the ROS-free core (include/xystage_model/
# and src/); tools/ and bench/ are programs over the core.

# ROS-free core: hinge compliance, assembly, statics, modes, design checks, optimisation, and the mapping of
# the configuration onto the stack's parameter loader (xystage_params, which also reads the YAML files).
add_library(xystage_model_core
  src/config.cpp
  src/design.cpp
  src/design_config.cpp
  src/design_guards.cpp
  src/design_optimizer.cpp
  src/elastic.cpp
  src/mechanism.cpp
  src/stage_model.cpp
)
target_link_libraries(xystage_model_core NLopt::nlopt_cxx xystage_params)
add_dependencies(xystage_model_core ${catkin_EXPORTED_TARGETS})

# ros/: the model's values as messages and back.
add_library(xystage_model_ros src/ros/ros_conversions.cpp)
target_link_libraries(xystage_model_ros xystage_model_core ${catkin_LIBRARIES})
add_dependencies(xystage_model_ros ${catkin_EXPORTED_TARGETS})

# nodes/: the model node, a thin roscpp wrapper serving the model.
add_executable(model_node nodes/model_node.cpp)
target_link_libraries(model_node xystage_model_ros xystage_model_core ${catkin_LIBRARIES})
add_dependencies(model_node ${catkin_EXPORTED_TARGETS})

# tools/: the paper comparison, Tables II-IV and Eq. (35) beside the model's values.
add_executable(paper_tables tools/paper_tables.cpp)
# It finds config/ through ROS (ros::package::getPath("xystage_bringup")), so the installed program reads the
# installed files, or $XYSTAGE_CONFIG_DIR.
target_include_directories(paper_tables SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(paper_tables xystage_model_core ${catkin_LIBRARIES})

# bench/: benchmarks (built, never run by ctest): rosrun xystage_model bench_model
if(benchmark_FOUND)
  add_executable(bench_model bench/bench_model.cpp)
  target_link_libraries(bench_model xystage_model_core benchmark::benchmark)
  target_compile_definitions(bench_model PRIVATE XYSTAGE_CONFIG_DIR="${XYSTAGE_CONFIG_DIR}")
  install(TARGETS bench_model RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

install(TARGETS xystage_model_core xystage_model_ros
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS model_node paper_tables RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
catkin_install_python(PROGRAMS scripts/generate_stage_geometry.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # launch/model.launch lives in the top-level launch/ (owned by xystage_bringup, outside any package
  # directory, which roslaunch_add_file_check cannot resolve); test/model_services.test exercises it.
  find_package(rostest REQUIRED)
  add_rostest(test/model_services.test)
  add_rostest(test/model_bad_params.test)
  catkin_add_gtest(test_model_core
    test/test_elastic.cpp
    test/test_closed_form.cpp
    test/test_paper.cpp
    test/test_design.cpp
    test/test_design_guards.cpp
    test/test_config.cpp
  )
  target_link_libraries(test_model_core xystage_model_core GTest::gtest_main)
  target_compile_definitions(test_model_core PRIVATE XYSTAGE_CONFIG_DIR="${XYSTAGE_CONFIG_DIR}")
endif()
