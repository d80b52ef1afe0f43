cmake_minimum_required(VERSION 3.10)
project(xystage_control)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS xystage_driver)
find_package(Eigen3 REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_control_core
  CATKIN_DEPENDS xystage_driver
  DEPENDS EIGEN3
)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})

# ROS-free core: PID, notch, loop design, feedforward, trajectories, metrics, the control law.
add_library(xystage_control_core
  src/feedforward.cpp
  src/loop_design.cpp
  src/metrics.cpp
  src/move_monitor.cpp
  src/notch_filter.cpp
  src/pid.cpp
  src/simulated_session.cpp
  src/trajectory.cpp
  src/trajectory_control_law.cpp
)
target_link_libraries(xystage_control_core ${catkin_LIBRARIES})
add_dependencies(xystage_control_core ${catkin_EXPORTED_TARGETS})

install(TARGETS xystage_control_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

# Bench: the Table VI comparison and the step/staircase/circle/cross-coupling figures (not run by ctest).
add_executable(control_bench src/control_bench.cpp)
target_link_libraries(control_bench xystage_control_core)

install(TARGETS control_bench RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_control_core
    test/test_pid.cpp
    test/test_loop_design.cpp
    test/test_feedforward.cpp
    test/test_trajectory.cpp
    test/test_metrics.cpp
    test/test_control_law.cpp
  )
  target_link_libraries(test_control_core xystage_control_core GTest::gtest_main)
  # In-process integration: SimulatedStage + SampleLoop (manual pacing), all effects on, fixed seed.
  catkin_add_gtest(test_control_simulator test/test_control_simulator.cpp)
  target_link_libraries(test_control_simulator xystage_control_core GTest::gtest_main)
endif()
