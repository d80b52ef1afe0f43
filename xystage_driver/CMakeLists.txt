cmake_minimum_required(VERSION 3.10)
project(xystage_driver)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS
  diagnostic_updater
  nodelet
  pluginlib
  rosgraph_msgs
  roscpp
  sensor_msgs
  std_msgs
  xystage_msgs
  xystage_params
)
find_package(Eigen3 REQUIRED)
find_package(Threads REQUIRED)
# libpng: the simulator's image specimen (a grey-scale PNG under the stage).
find_package(PNG REQUIRED)

# comedilib (libcomedi-dev) is optional: without it the comedi backend is left out of the build.
find_path(COMEDI_INCLUDE_DIR comedilib.h)
find_library(COMEDI_LIBRARY comedi)
if(COMEDI_INCLUDE_DIR AND COMEDI_LIBRARY)
  set(XYSTAGE_HAVE_COMEDI TRUE)
  message(STATUS "xystage_driver: comedi backend enabled (${COMEDI_LIBRARY})")
else()
  set(XYSTAGE_HAVE_COMEDI FALSE)
  message(WARNING "xystage_driver: comedilib not found, building without the comedi backend")
endif()

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_driver_core xystage_driver_params
  CATKIN_DEPENDS diagnostic_updater nodelet rosgraph_msgs roscpp sensor_msgs std_msgs xystage_msgs xystage_params
  DEPENDS EIGEN3 PNG
)

include_directories(include ${EIGEN3_INCLUDE_DIRS} ${xystage_params_INCLUDE_DIRS})

# The layers (docs/architecture.md, "Layers"): nodes/ and bench/ (programs) over ros/ over the ROS-free core
# (include/xystage_driver/ and src/) over handoff/; testing/ is header-only.

# ROS-free core: plant models, simulator, device interface and backends, sample loop, loop registry.
set(CORE_SOURCES
  src/aux_inputs.cpp
  src/comedi_config.cpp
  src/detector.cpp
  src/device_factory.cpp
  src/device_limits.cpp
  src/driver_config.cpp
  src/fault_injecting_device.cpp
  src/heartbeat.cpp
  src/linear_plant.cpp
  src/loop_registry.cpp
  src/loop_timing.cpp
  src/plant_effects.cpp
  src/loop_config.cpp
  src/loop_core.cpp
  src/master_watch.cpp
  src/network_exposure.cpp
  src/pacer.cpp
  src/png_image.cpp
  src/safety_filter.cpp
  src/sample_drain.cpp
  src/sample_loop.cpp
  src/scan_pacer.cpp
  src/simulated_stage.cpp
  src/specimen.cpp
)
if(XYSTAGE_HAVE_COMEDI)
  list(APPEND CORE_SOURCES src/comedi_conversion.cpp src/comedi_cycle_io.cpp src/comedi_device.cpp
       src/comedi_guard.cpp src/comedi_scan_reader.cpp src/comedi_signals.cpp)
endif()
add_library(xystage_driver_core ${CORE_SOURCES})
# Of xystage_params the core uses only the header-only, ROS-free config_error.h.
target_link_libraries(xystage_driver_core Threads::Threads PNG::PNG)
if(XYSTAGE_HAVE_COMEDI)
  target_compile_definitions(xystage_driver_core PRIVATE XYSTAGE_HAVE_COMEDI)
  target_include_directories(xystage_driver_core PRIVATE ${COMEDI_INCLUDE_DIR})
  target_link_libraries(xystage_driver_core ${COMEDI_LIBRARY})
endif()

# ros/: the driver's parameter mapping (ros_params.cpp), also used by the controller for nominal_plant/ and stage/.
# It maps a ParamTree (xystage_params, no roscpp); the nodelet and the guard fetch the tree from the master.
add_library(xystage_driver_params src/ros/ros_params.cpp)
target_include_directories(xystage_driver_params SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(xystage_driver_params xystage_driver_core xystage_params)
add_dependencies(xystage_driver_params ${catkin_EXPORTED_TARGETS})

# ros/: the nodelet and its parts (publisher and /clock, commands, loss handlers, recorder following,
# diagnostics, the master probe).
add_library(xystage_driver_nodelet
  src/ros/controller_loss_handler.cpp
  src/ros/driver_clock.cpp
  src/ros/driver_commands.cpp
  src/ros/driver_diagnostics.cpp
  src/ros/driver_nodelet.cpp
  src/ros/master_loss_handler.cpp
  src/ros/recorder_follower.cpp
  src/ros/ros_master_checker.cpp
  src/ros/ros_sample_publisher.cpp
)
target_include_directories(xystage_driver_nodelet SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(xystage_driver_nodelet xystage_driver_params xystage_driver_core ${catkin_LIBRARIES})
add_dependencies(xystage_driver_nodelet ${catkin_EXPORTED_TARGETS})

# nodes/: the nodelet as a stand-alone node, and the comedi guard process.
add_executable(driver_node nodes/driver_node.cpp)
target_include_directories(driver_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(driver_node ${catkin_LIBRARIES})
add_dependencies(driver_node ${catkin_EXPORTED_TARGETS})

# The guard process of the comedi bring-up (outputs to rest when the loop's heartbeat stops): comedi_guard.h.
if(XYSTAGE_HAVE_COMEDI)
  add_executable(comedi_guard nodes/comedi_guard_main.cpp)
  target_include_directories(comedi_guard SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_include_directories(comedi_guard PRIVATE ${COMEDI_INCLUDE_DIR})
  target_link_libraries(comedi_guard xystage_driver_params xystage_driver_core ${catkin_LIBRARIES})
  add_dependencies(comedi_guard ${catkin_EXPORTED_TARGETS})
  install(TARGETS comedi_guard RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

# bench/: the loop benchmark (run by hand, not by ctest): see docs/benchmarks-driver.md.
add_executable(loop_bench bench/loop_bench.cpp bench/comedi_budget.cpp)
target_link_libraries(loop_bench xystage_driver_core ${CMAKE_DL_LIBS})
if(XYSTAGE_HAVE_COMEDI)
  target_compile_definitions(loop_bench PRIVATE XYSTAGE_HAVE_COMEDI)
  target_include_directories(loop_bench PRIVATE ${COMEDI_INCLUDE_DIR})
endif()

install(TARGETS xystage_driver_core xystage_driver_params xystage_driver_nodelet
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS driver_node loop_bench
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
# testing/ (SteppedLoop, for tests and harnesses) is not part of the installed interface.
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION}
  PATTERN "testing" EXCLUDE)
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_linear_plant test/test_linear_plant.cpp)
  target_link_libraries(test_linear_plant xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_plant_effects test/test_plant_effects.cpp)
  target_link_libraries(test_plant_effects xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_simulated_stage test/test_simulated_stage.cpp)
  target_link_libraries(test_simulated_stage xystage_driver_core GTest::gtest_main)
  # The simulator's specimen and detector, the aux input rules; the aux inputs through the stage and the loop.
  catkin_add_gtest(test_detector test/test_detector.cpp)
  target_link_libraries(test_detector xystage_driver_core PNG::PNG GTest::gtest_main)
  catkin_add_gtest(test_aux_inputs test/test_aux_inputs.cpp)
  target_link_libraries(test_aux_inputs xystage_driver_core GTest::gtest_main)
  # The README's table of the hysteresis model's gain against amplitude.
  catkin_add_gtest(test_hysteresis_gain test/test_hysteresis_gain.cpp)
  target_link_libraries(test_hysteresis_gain xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_sample_loop test/test_sample_loop.cpp)
  target_link_libraries(test_sample_loop xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_safety_filter test/test_safety_filter.cpp)
  target_link_libraries(test_safety_filter xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_handoff test/test_handoff.cpp)
  target_link_libraries(test_handoff xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_pacer test/test_pacer.cpp)
  target_link_libraries(test_pacer xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_scan_pacer test/test_scan_pacer.cpp)
  target_link_libraries(test_scan_pacer xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_loop_core test/test_loop_core.cpp)
  target_link_libraries(test_loop_core xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_loop_estop test/test_loop_estop.cpp)
  target_link_libraries(test_loop_estop xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_recording_gate test/test_recording_gate.cpp)
  target_link_libraries(test_recording_gate xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_controller_watch test/test_controller_watch.cpp)
  target_link_libraries(test_controller_watch xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_master_watch test/test_master_watch.cpp)
  target_link_libraries(test_master_watch xystage_driver_core GTest::gtest_main)
  # Who can reach the process's ports (/proc, getifaddrs, the nf_tables query; the query's case needs root).
  catkin_add_gtest(test_network_exposure test/test_network_exposure.cpp)
  target_link_libraries(test_network_exposure xystage_driver_core GTest::gtest_main)
  catkin_add_gmock(test_loop_call_order test/test_loop_call_order.cpp)
  target_link_libraries(test_loop_call_order xystage_driver_core GTest::gmock_main)
  # The parameter layer against the shipped config/ (xystage_bringup's, in the source tree) and malformed
  # entries: the files are read with xystage_params' YAML reader, no master needed.
  catkin_add_gtest(test_ros_params test/test_ros_params.cpp)
  target_include_directories(test_ros_params SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_ros_params xystage_driver_params ${catkin_LIBRARIES} GTest::gtest_main)
  target_compile_definitions(test_ros_params PRIVATE XYSTAGE_CONFIG_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../config")
  # Every rule of the config structs refuses naming its field (ROS-free).
  catkin_add_gtest(test_driver_config test/test_driver_config.cpp)
  target_link_libraries(test_driver_config xystage_driver_core GTest::gtest_main)
  # rostests of the driver nodelet alone (launch/driver.launch with the stack's config/, both of
  # xystage_bringup): refused parameters, comedi without a board, open-loop commands and faults, lossless bags.
  find_package(rostest REQUIRED)
  add_rostest(test/driver_bad_params.test)
  add_rostest(test/driver_comedi_missing.test)
  add_rostest(test/driver_faults.test)
  add_rostest(test/driver_record.test)
  if(XYSTAGE_HAVE_COMEDI)
    catkin_add_gtest(test_comedi_device test/test_comedi_device.cpp)
    target_include_directories(test_comedi_device PRIVATE ${COMEDI_INCLUDE_DIR})
    target_link_libraries(test_comedi_device xystage_driver_core ${COMEDI_LIBRARY} GTest::gtest_main)
    # The fake NI-6221 (test/fake_comedi/README.md): a shared library that shadows libcomedi's functions when
    # it comes first (LD_PRELOAD for the launch-level tests, link order for the gtest). Never installed.
    add_library(xystage_fake_comedi SHARED EXCLUDE_FROM_ALL test/fake_comedi/fake_board.cpp
                test/fake_comedi/fake_comedi.cpp test/fake_comedi/fake_comedi_io.cpp
                test/fake_comedi/fake_comedi_command.cpp)
    target_include_directories(xystage_fake_comedi PRIVATE ${COMEDI_INCLUDE_DIR})
    target_link_libraries(xystage_fake_comedi xystage_driver_core)
    add_dependencies(tests xystage_fake_comedi)
    catkin_add_gtest(test_comedi_fake test/test_comedi_fake.cpp)
    target_include_directories(test_comedi_fake PRIVATE ${COMEDI_INCLUDE_DIR} test)
    # the fake first: its comedi_* definitions win over libcomedi's (which xystage_driver_core needs)
    target_link_libraries(test_comedi_fake -Wl,--no-as-needed xystage_fake_comedi
                          xystage_driver_core GTest::gtest_main)
    # The per-cycle I/O (insn lists against per-channel calls) and the fake's instruction lists.
    catkin_add_gtest(test_comedi_cycle_io test/test_comedi_cycle_io.cpp)
    target_include_directories(test_comedi_cycle_io PRIVATE ${COMEDI_INCLUDE_DIR} test)
    target_link_libraries(test_comedi_cycle_io -Wl,--no-as-needed xystage_fake_comedi
                          xystage_driver_core GTest::gtest_main)
    # Hardware-timed sampling on the fake's scan clock: exact scans, backlog accounting, overflow, a CPU hog.
    catkin_add_gtest(test_comedi_hardware_timing test/test_comedi_hardware_timing.cpp)
    target_include_directories(test_comedi_hardware_timing PRIVATE ${COMEDI_INCLUDE_DIR} test)
    target_link_libraries(test_comedi_hardware_timing -Wl,--no-as-needed xystage_fake_comedi
                          xystage_driver_core GTest::gtest_main)
    # Aux inputs, trigger lines (every edge at its sample) and the e-stop on the fake board.
    catkin_add_gtest(test_comedi_signals test/test_comedi_signals.cpp)
    target_include_directories(test_comedi_signals PRIVATE ${COMEDI_INCLUDE_DIR} test)
    target_link_libraries(test_comedi_signals -Wl,--no-as-needed xystage_fake_comedi
                          xystage_driver_core GTest::gtest_main)
    catkin_add_gtest(test_comedi_guard test/test_comedi_guard.cpp)
    target_include_directories(test_comedi_guard PRIVATE ${COMEDI_INCLUDE_DIR} test)
    target_link_libraries(test_comedi_guard -Wl,--no-as-needed xystage_fake_comedi
                          xystage_driver_core GTest::gtest_main)
  endif()
endif()
