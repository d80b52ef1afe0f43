cmake_minimum_required(VERSION 3.10)
project(xystage_control)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS
  actionlib
  dynamic_reconfigure
  nodelet
  pluginlib
  roscpp
  xystage_driver
  xystage_msgs
  xystage_params
)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
# The hysteresis fit's non-negative least squares (Debian 12's Eigen 3.4.0 has no unsupported/Eigen/NNLS).
find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)  # as xystage_model

generate_dynamic_reconfigure_options(cfg/Gains.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_control_core xystage_controller_nodelet xystage_identification
  CATKIN_DEPENDS actionlib dynamic_reconfigure nodelet pluginlib roscpp xystage_driver xystage_msgs xystage_params
  DEPENDS EIGEN3
)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})

# ROS-free core: PID, notch, loop design, feedforward, trajectories, metrics, the control law, the gain table,
# goal supervision, the IDENTIFY builder, the weak handle on the driver's loop (LoopLink, with the active-goal timeline),
# the Prandtl-Ishlinskii model and its inverse (the builder's hysteresis compensation; its fit is in the library below)
# and iterative learning control (learning/, issue 14: its LearnedStore files are YAML, hence yaml-cpp here).
add_library(xystage_control_core
  src/active_goal_timeline.cpp
  src/feedforward.cpp
  src/gain_design.cpp
  src/gain_table.cpp
  src/goal_supervisor.cpp
  src/hysteresis_compensation.cpp
  src/identification/excitation.cpp
  src/identification/prandtl_ishlinskii.cpp
  src/identification_trajectory.cpp
  src/learning/learned_store.cpp
  src/learning/learning_filter.cpp
  src/learning/learning_run.cpp
  src/loop_design.cpp
  src/loop_link.cpp
  src/metrics.cpp
  src/move_monitor.cpp
  src/notch_filter.cpp
  src/path_inversion.cpp
  src/path_trajectory.cpp
  src/raster_trajectory.cpp
  src/pid.cpp
  src/trajectory.cpp
  src/trajectory_control_law.cpp
)
# Only the driver's ROS-free core: nothing from ros/ in the control math.
target_link_libraries(xystage_control_core ${xystage_driver_LIBRARIES} yaml-cpp)
add_dependencies(xystage_control_core ${catkin_EXPORTED_TARGETS})

# Plant identification (issue 12), ROS-free: frequency-response estimation, the Sanathanan-Koerner fit,
# plant/controller YAML output. The excitation signals (src/identification/excitation.cpp) are in the core above:
# TrajectoryBuilder builds the IDENTIFY goal from them, and the core cannot link this library (it links the core).
add_library(xystage_identification
  src/identification/command_line.cpp
  src/identification/estimation.cpp
  src/identification/fit.cpp
  src/identification/hysteresis_fit.cpp
  src/identification/plant_report.cpp
  src/identification/run_files.cpp
  src/identification/tuning.cpp
)
target_link_libraries(xystage_identification xystage_control_core yaml-cpp NLopt::nlopt_cxx)
add_dependencies(xystage_identification ${catkin_EXPORTED_TARGETS})

# Harness (not installed): an open-loop identification run on the ROS-free simulator, for ident_bench and the gtests.
add_library(xystage_identification_testing STATIC src/identification/simulated_run.cpp)
target_link_libraries(xystage_identification_testing xystage_identification)

# The ROS wrapper: controller nodelet (wiring), its parameters and dynamic_reconfigure mapping, message conversion.
add_library(xystage_controller_nodelet src/controller_nodelet.cpp src/controller_config.cpp src/trajectory_messages.cpp
  src/learning_goal.cpp)
# xystage_identification: readHysteresisFile (feedforward/hysteresis_file).
target_link_libraries(xystage_controller_nodelet xystage_control_core xystage_identification ${catkin_LIBRARIES})
add_dependencies(xystage_controller_nodelet ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})

install(TARGETS xystage_control_core xystage_controller_nodelet xystage_identification
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
# The harnesses' headers (simulated_session.h, paper_experiments.h, identification/simulated_run.h) stay in the source tree: their libraries are
# not installed either.
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION}
  PATTERN "simulated_session.h" EXCLUDE
  PATTERN "paper_experiments.h" EXCLUDE
  PATTERN "simulated_run.h" EXCLUDE)
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# Harness (not installed): SimulatedSession, the closed loop on the simulator stepped on the caller's thread, for
# control_bench and the integration tests.
add_library(xystage_control_testing STATIC src/simulated_session.cpp)
target_link_libraries(xystage_control_testing xystage_control_core)

# The paper's experiments as config/experiments.yaml defines them (the table experiment_suite reads too), for
# control_bench and the integration tests; static and not exported, so that the core needs no YAML. The table's
# path is fixed at build time: it lives in the source tree (xystage_bringup's config/).
add_library(xystage_paper_experiments STATIC src/paper_experiments.cpp)
target_link_libraries(xystage_paper_experiments xystage_control_core yaml-cpp)
target_compile_definitions(xystage_paper_experiments PRIVATE
  XYSTAGE_EXPERIMENTS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/../config/experiments.yaml")

# Bench: the Table VI comparison and the step/staircase/circle/cross-coupling figures (not run by ctest).
add_executable(control_bench src/control_bench.cpp)
target_link_libraries(control_bench xystage_paper_experiments xystage_control_testing)

# Bench: PATH and RASTER (issue 13) on the simulator (not run by ctest).
add_executable(path_bench src/path_bench.cpp)
target_link_libraries(path_bench xystage_paper_experiments xystage_control_testing)

# Bench: iterative learning control (issue 14) on the simulator (not run by ctest, not installed).
add_executable(ilc_bench src/ilc_bench.cpp)
target_link_libraries(ilc_bench xystage_paper_experiments xystage_control_testing)

# Identification CLIs (ROS-free): run files -> plant.yaml, frf.csv, fit_report.txt.
add_executable(xystage_identify_fit src/identification/identify_fit_main.cpp)
target_link_libraries(xystage_identify_fit xystage_identification)
add_executable(xystage_tune src/identification/tune_main.cpp)
target_link_libraries(xystage_tune xystage_identification)
# Run files of an open-loop triangle -> hysteresis.yaml (Prandtl-Ishlinskii, issue 14).
add_executable(xystage_identify_hysteresis src/identification/identify_hysteresis_main.cpp)
target_link_libraries(xystage_identify_hysteresis xystage_identification)

# Bench: identification accuracy against the simulator's true plant, and the gain per amplitude (not run by ctest).
add_executable(ident_bench src/identification/ident_bench.cpp)
target_link_libraries(ident_bench xystage_identification_testing xystage_paper_experiments xystage_control_testing)

# Bench: hysteresis compensation, open-loop loop width before/after and the tracking errors (not run by ctest).
add_executable(hysteresis_bench src/identification/hysteresis_bench.cpp)
target_link_libraries(hysteresis_bench xystage_identification_testing xystage_paper_experiments xystage_control_testing)

install(TARGETS control_bench path_bench ident_bench hysteresis_bench xystage_identify_fit xystage_tune
  xystage_identify_hysteresis RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_control_core
    test/test_pid.cpp
    test/test_loop_design.cpp
    test/test_feedforward.cpp
    test/test_trajectory.cpp
    test/test_metrics.cpp
    test/test_control_law.cpp
    test/test_held_axes.cpp
    test/test_paper_experiments.cpp
    test/test_goal_supervisor.cpp
    test/test_gain_table.cpp
    test/test_loop_link.cpp
    test/test_path_inversion.cpp
    test/test_path.cpp
    test/test_identification_trajectory.cpp
  )
  target_link_libraries(test_control_core xystage_paper_experiments GTest::gtest_main)
  # Identification core: excitation, estimation, fit (fast: short signals).
  catkin_add_gtest(test_identification
    test/test_excitation.cpp
    test/test_identification_fit.cpp
    test/test_hysteresis.cpp
  )
  target_link_libraries(test_identification xystage_identification_testing GTest::gtest_main)
  # The ROS side of the gain table: the generated GainsConfig names the same parameters (no ROS master needed).
  catkin_add_gtest(test_controller_config test/test_controller_config.cpp test/test_identification_files.cpp
    src/controller_config.cpp)
  target_include_directories(test_controller_config PRIVATE src)
  target_link_libraries(test_controller_config xystage_paper_experiments xystage_identification_testing
    ${catkin_LIBRARIES} yaml-cpp GTest::gtest_main)
  # The READMEs' numbers are checked against what the controller computes (DocumentedNumbers).
  target_compile_definitions(test_controller_config PRIVATE XYSTAGE_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../config"
    XYSTAGE_SOURCE_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/..")
  add_dependencies(test_controller_config ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})
  # In-process integration: SimulatedStage + SteppedLoop (stepped LoopCore), all effects on, fixed seed.
  catkin_add_gtest(test_control_simulator test/test_control_simulator.cpp test/test_path_simulator.cpp)
  target_link_libraries(test_control_simulator xystage_paper_experiments xystage_control_testing GTest::gtest_main)
  # Iterative learning control (issue 14): filter, rules, store, and passes on the simulator (short moves, ~10 s).
  catkin_add_gtest(test_learning test/test_learning.cpp test/test_learning_goal.cpp src/learning_goal.cpp)
  target_include_directories(test_learning PRIVATE src)
  target_link_libraries(test_learning xystage_control_testing GTest::gtest_main)
  # Stand-in driver manager for the controller nodelet's rostest (test/control_nodelet.test): a harness, not
  # installed (the target's name says it is a test's; the executable keeps its name).
  add_executable(test_fake_driver_manager test/fake_driver_manager.cpp)
  set_target_properties(test_fake_driver_manager PROPERTIES OUTPUT_NAME fake_driver_manager)
  target_link_libraries(test_fake_driver_manager ${catkin_LIBRARIES})
  add_dependencies(test_fake_driver_manager ${catkin_EXPORTED_TARGETS})
  find_package(rostest REQUIRED)
  add_rostest(test/control_nodelet.test)
endif()
