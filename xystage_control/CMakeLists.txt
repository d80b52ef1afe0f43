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
  sensor_msgs
  xystage_driver
  xystage_msgs
  xystage_params
)
find_package(Eigen3 REQUIRED)
find_package(yaml-cpp REQUIRED)
# The hysteresis fit's non-negative least squares (Debian 12's Eigen 3.4.0 has no unsupported/Eigen/NNLS).
find_package(NLopt REQUIRED CONFIG PATHS /usr/lib/x86_64-linux-gnu/cmake/nlopt_cxx NO_DEFAULT_PATH)  # as xystage_model

generate_dynamic_reconfigure_options(cfg/Gains.cfg)

# The installed libraries, top layer first (the folders of src/ and include/xystage_control/, README "Layers").
set(XYSTAGE_CONTROL_LIBRARIES
  xystage_controller_nodelet
  xystage_control_identification
  xystage_control_learning
  xystage_control_supervision
  xystage_control_law
  xystage_control_trajectory
  xystage_control_hysteresis
  xystage_control_core
  xystage_control_imaging
)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${XYSTAGE_CONTROL_LIBRARIES}
  CATKIN_DEPENDS actionlib dynamic_reconfigure nodelet pluginlib roscpp sensor_msgs xystage_driver xystage_msgs xystage_params
  DEPENDS EIGEN3
)

include_directories(include ${catkin_INCLUDE_DIRS} ${EIGEN3_INCLUDE_DIRS})

# Of the driver the libraries below ros/ link only its ROS-free core (xystage_driver_LIBRARIES would bring roscpp and
# xystage_driver_params): the target in one catkin_make workspace, else the core's exported library file.
if(TARGET xystage_driver_core)
  set(XYSTAGE_DRIVER_CORE xystage_driver_core)
else()
  set(XYSTAGE_DRIVER_CORE ${xystage_driver_LIBRARIES})
  list(FILTER XYSTAGE_DRIVER_CORE INCLUDE REGEX "xystage_driver_core")
endif()

# ---- Library layers, bottom to top: each links only the layers below it. ----

# control/: PID, notch filter, loop and gain design, gain table, feedforward, path inversion.
add_library(xystage_control_core
  src/control/feedforward.cpp
  src/control/gain_acceptance.cpp
  src/control/gain_design.cpp
  src/control/gain_table.cpp
  src/control/loop_design.cpp
  src/control/notch_filter.cpp
  src/control/path_inversion.cpp
  src/control/pid.cpp
)
target_link_libraries(xystage_control_core ${XYSTAGE_DRIVER_CORE})

# imaging/: images from scans (detector samples binned by measured or reference position), trace-retrace shift, and
# their quality against the truth (grating pitch, registration against the driver's specimen rendered on the grid).
add_library(xystage_control_imaging src/imaging/scan_image.cpp src/imaging/scan_imager.cpp
  src/imaging/image_quality.cpp)
target_link_libraries(xystage_control_imaging ${XYSTAGE_DRIVER_CORE})

# hysteresis/: the Prandtl-Ishlinskii model and its inverse (run time; the fit is in identification/).
add_library(xystage_control_hysteresis src/hysteresis/prandtl_ishlinskii.cpp)

# trajectory/: request, settings and prepared move; the builder and its shapes (the IDENTIFY shape with the
# excitation signals it plays); hysteresis compensation of a move.
add_library(xystage_control_trajectory
  src/trajectory/circle_trajectory.cpp
  src/trajectory/excitation.cpp
  src/trajectory/hysteresis_compensation.cpp
  src/trajectory/identification_trajectory.cpp
  src/trajectory/linear_shapes.cpp
  src/trajectory/clamped_cubic_spline.cpp
  src/trajectory/path_trajectory.cpp
  src/trajectory/raster_trajectory.cpp
  src/trajectory/sine_trajectory.cpp
  src/trajectory/staircase_trajectory.cpp
  src/trajectory/step_trajectory.cpp
  src/trajectory/trajectory.cpp
  src/trajectory/trajectory_builder.cpp
  src/trajectory/triangle_trajectory.cpp
  src/trajectory/trigger_events.cpp
)
target_link_libraries(xystage_control_trajectory xystage_control_hysteresis xystage_control_core)

# law/: the control law the driver's 20 kHz loop calls, and its real-time hand-off.
add_library(xystage_control_law src/law/trajectory_control_law.cpp)
target_link_libraries(xystage_control_law xystage_control_trajectory xystage_control_core ${XYSTAGE_DRIVER_CORE})

# supervision/: move monitor, metrics, goal supervisor, the weak handle on the driver's loop, active-goal timeline,
# the preempt hold, the player of one move of a goal, and the plan of a scan goal's image.
add_library(xystage_control_supervision
  src/supervision/active_goal_timeline.cpp
  src/supervision/goal_player.cpp
  src/supervision/goal_supervisor.cpp
  src/supervision/loop_link.cpp
  src/supervision/metrics.cpp
  src/supervision/move_monitor.cpp
  src/supervision/preempt_hold.cpp
  src/supervision/scan_imaging.cpp
)
target_link_libraries(xystage_control_supervision xystage_control_law xystage_control_trajectory xystage_control_imaging
  ${XYSTAGE_DRIVER_CORE})

# learning/: iterative learning control (filter, run, store of YAML files) and the learning goal's pass loop.
add_library(xystage_control_learning
  src/learning/learned_store.cpp
  src/learning/learning_filter.cpp
  src/learning/learning_goal.cpp
  src/learning/learning_run.cpp
)
target_link_libraries(xystage_control_learning xystage_control_supervision xystage_control_trajectory
  xystage_control_core yaml-cpp)

# identification/: frequency-response estimation, the Sanathanan-Koerner fit, the hysteresis fit, plant/controller
# YAML output, run files, tuning.
add_library(xystage_control_identification
  src/identification/estimation.cpp
  src/identification/fit.cpp
  src/identification/fit_steps.cpp
  src/identification/hysteresis_file.cpp
  src/identification/hysteresis_fit.cpp
  src/identification/plant_report.cpp
  src/identification/run_files.cpp
  src/identification/tuning.cpp
)
target_link_libraries(xystage_control_identification xystage_control_trajectory xystage_control_hysteresis
  xystage_control_core yaml-cpp NLopt::nlopt_cxx)

# ros/ (top): the controller nodelet, its parameters and dynamic_reconfigure mapping, message conversion, the action
# servers. Its headers are private (src/ros/).
add_library(xystage_controller_nodelet
  src/ros/controller_config.cpp
  src/ros/reconfigure_mapping.cpp
  src/ros/startup_home.cpp
  src/ros/controller_nodelet.cpp
  src/ros/trajectory_messages.cpp
  src/ros/scan_image_messages.cpp
  src/ros/scan_image_publisher.cpp
)
# GCC 12 segfaulted in its strlen pass on this file's ros::Publisher::publish<M> about once in ten compiles (an
# internal compiler error); without the two optimisations that pass serves, it does not run.
set_source_files_properties(src/ros/scan_image_publisher.cpp PROPERTIES
  COMPILE_OPTIONS "-fno-optimize-strlen;-fno-printf-return-value")
target_link_libraries(xystage_controller_nodelet xystage_control_learning xystage_control_identification
  xystage_control_supervision xystage_control_law xystage_control_imaging ${catkin_LIBRARIES})
add_dependencies(xystage_controller_nodelet ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})

install(TARGETS ${XYSTAGE_CONTROL_LIBRARIES}
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# ---- testing/: the harnesses, one static library, never installed (headers in testing/include, not include/). ----
# SimulatedSession (the closed loop on the simulator stepped on the caller's thread), the paper's experiments as
# config/experiments.yaml defines them (its path fixed at build time: xystage_bringup's config/, in the source tree)
# and an open-loop identification run on the simulator.
add_library(xystage_control_testing STATIC
  src/testing/paper_experiments.cpp
  src/testing/simulated_run.cpp
  src/testing/simulated_session.cpp
)
target_include_directories(xystage_control_testing PUBLIC testing/include)
target_link_libraries(xystage_control_testing xystage_control_identification xystage_control_learning
  xystage_control_supervision xystage_control_law yaml-cpp)
target_compile_definitions(xystage_control_testing PRIVATE
  XYSTAGE_EXPERIMENTS_FILE="${CMAKE_CURRENT_SOURCE_DIR}/../config/experiments.yaml")

# ---- tools/: the command-line programs (ROS-free); each compiles the shared argument reader (a program
# folder holds no library). ----
# Run files -> plant.yaml, frf.csv, fit_report.txt.
add_executable(xystage_identify_fit src/tools/identify_fit_main.cpp src/tools/command_line.cpp)
target_link_libraries(xystage_identify_fit xystage_control_identification)
add_executable(xystage_tune src/tools/tune_main.cpp src/tools/command_line.cpp)
target_link_libraries(xystage_tune xystage_control_identification)
# Run files of an open-loop triangle -> hysteresis.yaml (Prandtl-Ishlinskii).
add_executable(xystage_identify_hysteresis src/tools/identify_hysteresis_main.cpp src/tools/command_line.cpp)
target_link_libraries(xystage_identify_hysteresis xystage_control_identification)

# ---- bench/: the benches on the simulator (not run by ctest). ----
# The Table VI comparison and the step/staircase/circle/cross-coupling figures.
add_executable(control_bench src/bench/control_bench.cpp)
# PATH and RASTER.
add_executable(path_bench src/bench/path_bench.cpp)
# Iterative learning control.
add_executable(ilc_bench src/bench/ilc_bench.cpp)
# Identification accuracy against the simulator's true plant, and the gain per amplitude.
add_executable(ident_bench src/bench/ident_bench.cpp)
# Hysteresis compensation: open-loop loop width before/after and the tracking errors.
add_executable(hysteresis_bench src/bench/hysteresis_bench.cpp src/bench/hysteresis_table.cpp
  src/bench/hysteresis_robustness.cpp)
# Image quality against the truth: measured-position and reference binning against line rate.
add_executable(imaging_bench src/bench/imaging_bench.cpp)
target_link_libraries(imaging_bench xystage_control_imaging)
foreach(bench control_bench path_bench ilc_bench ident_bench hysteresis_bench imaging_bench)
  target_link_libraries(${bench} xystage_control_testing)
endforeach()

install(TARGETS control_bench path_bench ilc_bench ident_bench hysteresis_bench imaging_bench xystage_identify_fit
  xystage_tune
  xystage_identify_hysteresis RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_imaging test/test_scan_image.cpp test/test_image_quality.cpp)
  target_link_libraries(test_imaging xystage_control_imaging GTest::gtest_main)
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
    test/test_scan_imaging.cpp
  )
  target_link_libraries(test_control_core xystage_control_testing GTest::gtest_main)
  # Identification core: excitation, estimation, fit (fast: short signals).
  catkin_add_gtest(test_identification
    test/test_excitation.cpp
    test/test_identification_fit.cpp
    test/test_identification_hammerstein.cpp
    test/test_hysteresis.cpp
    test/test_hysteresis_command.cpp
    src/tools/command_line.cpp
  )
  target_include_directories(test_identification PRIVATE src/tools)
  target_link_libraries(test_identification xystage_control_testing GTest::gtest_main)
  # The ROS side of the gain table: the generated GainsConfig names the same parameters (no ROS master needed).
  catkin_add_gtest(test_controller_config test/test_controller_config.cpp test/test_identification_files.cpp
    src/ros/controller_config.cpp src/ros/reconfigure_mapping.cpp)
  target_include_directories(test_controller_config PRIVATE src/ros)
  target_link_libraries(test_controller_config xystage_control_testing ${catkin_LIBRARIES} yaml-cpp GTest::gtest_main)
  # The READMEs' numbers are checked against what the controller computes (DocumentedNumbers).
  target_compile_definitions(test_controller_config PRIVATE XYSTAGE_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../config"
    XYSTAGE_SOURCE_ROOT="${CMAKE_CURRENT_SOURCE_DIR}/..")
  add_dependencies(test_controller_config ${PROJECT_NAME}_gencfg ${catkin_EXPORTED_TARGETS})
  # In-process integration: SimulatedStage + SteppedLoop (stepped LoopCore), all effects on, fixed seed.
  catkin_add_gtest(test_control_simulator test/test_control_simulator.cpp test/test_path_simulator.cpp
    test/test_trigger_events.cpp test/test_imaging_simulator.cpp)
  target_link_libraries(test_control_simulator xystage_control_testing GTest::gtest_main)
  # Iterative learning control: filter, rules, store, and passes on the simulator (short moves, ~10 s).
  catkin_add_gtest(test_learning test/test_learning.cpp test/test_learning_goal.cpp)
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
