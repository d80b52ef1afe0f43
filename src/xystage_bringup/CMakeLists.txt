cmake_minimum_required(VERSION 3.10)
project(xystage_bringup)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED COMPONENTS actionlib rosbag roscpp std_msgs topic_tools trajectory_msgs xystage_msgs)
catkin_python_setup()
catkin_package(CATKIN_DEPENDS actionlib roscpp std_msgs topic_tools trajectory_msgs xystage_msgs)

# The C++ action client shown in the README, compiled so that the example cannot rot (test/system/stage_client.test runs it).
add_executable(trajectory_client_example examples/trajectory_client_example.cpp)
target_include_directories(trajectory_client_example SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(trajectory_client_example ${catkin_LIBRARIES})
add_dependencies(trajectory_client_example ${catkin_EXPORTED_TARGETS})

# The PATH example (a trajectory_msgs/JointTrajectory in a PATH goal), likewise compiled and run by the tests.
add_executable(path_client_example examples/path_client_example.cpp)
target_include_directories(path_client_example SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(path_client_example ${catkin_LIBRARIES})
add_dependencies(path_client_example ${catkin_EXPORTED_TARGETS})

# rosbag record without its 100-message subscriber queue: lockstep recordings keep every sample.
add_executable(lossless_recorder src/lossless_recorder.cpp)
target_include_directories(lossless_recorder SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(lossless_recorder ${catkin_LIBRARIES})
add_dependencies(lossless_recorder ${catkin_EXPORTED_TARGETS})

install(TARGETS trajectory_client_example path_client_example lossless_recorder RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

# launch/ and config/ are links to the repository's top-level folders (so that $(find xystage_bringup) resolves
# them in the devel space): install the folders they point at, as real files, not the links.
foreach(linked_folder launch config)
  get_filename_component(linked_folder_real "${CMAKE_CURRENT_SOURCE_DIR}/${linked_folder}" REALPATH)
  #catkin_lint: ignore_once external_directory (the folder this package owns through its link)
  install(DIRECTORY ${linked_folder_real}/ DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/${linked_folder}
    PATTERN ".gitkeep" EXCLUDE)
endforeach()
# stage_client reads package://xystage_bringup/examples/path_figure8.csv; the example sources go along.
install(DIRECTORY urdf rviz web examples DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

# The boot unit (README, "Deploying to the stage computer") runs the install space's env.sh: the prefix is
# written into the installed copy.
configure_file(systemd/xystage.service.in ${CMAKE_CURRENT_BINARY_DIR}/systemd/xystage.service @ONLY)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/systemd/xystage.service
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/systemd)

# driver.launch runs it by path, $(find xystage_bringup)/scripts/namespace_guard, while roslaunch parses the file.
install(PROGRAMS scripts/namespace_guard DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}/scripts)
# Every user program (rosrun xystage_bringup <name>), one per line.
catkin_install_python(PROGRAMS
  scripts/stage_client
  scripts/stage_config
  scripts/stage_firewall
  scripts/stage_report
  scripts/experiment_suite
  scripts/stage_identify
  scripts/stage_viz
  scripts/live_view
  scripts/live_view_screenshot
  scripts/plot_identification
  scripts/plot_line_rate
  scripts/plot_scan_image
  scripts/namespace_guard
  scripts/stage_rt_check
  examples/trajectory_client_example.py
  examples/path_client_example.py
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # System tests of the whole stack live in the top-level test/ folder (linked here), one folder per family
  # with each .test file beside its script: system/, reliability/, comedi/ (the tests that start several
  # packages' nodes together). A package's own rostests are in its test/ and registered by it.
  file(GLOB_RECURSE XYSTAGE_SYSTEM_TESTS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} FOLLOW_SYMLINKS
    ${CMAKE_CURRENT_SOURCE_DIR}/test/*.test)
  foreach(system_test ${XYSTAGE_SYSTEM_TESTS})
    add_rostest(${system_test})
  endforeach()
  # Package tests of the user tools (no stack needed): tests/.
  add_rostest(tests/report_synthetic.test)
  add_rostest(tests/experiments_table.test)
  add_rostest(tests/viz_markers.test)
  add_rostest(tests/stage_client_args.test)
  add_rostest(tests/live_view_core.test)
  add_rostest(tests/live_view_image_core.test)
  add_rostest(tests/count_results.test)
  add_rostest(tests/identify_files.test)
  add_rostest(tests/config_dir.test)
  add_rostest(tests/launch_params.test)
  add_rostest(tests/firewall.test)
  add_rostest(tests/imaging_core.test)
  add_rostest(tests/image_goals.test)
  # Tests that kill and restart their own ROS master (on a free port): plain scripts, since rostest owns its
  # master and ends the test when it dies. The script writes JUnit XML like a rostest.
  catkin_run_tests_target("reliability" "master_loss" "reliability-master_loss.xml"
    COMMAND "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/reliability/reliability_master.py --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/reliability-master_loss.xml"
    DEPENDENCIES tests)
  # Two machines on one link (network namespaces, veth, TEST-NET-1), with and without stage_firewall: a plain
  # script too (it runs its own stack in the stage namespace). Needs root, ip and nft; skips without them.
  # A device the driver cannot open ends the whole stack (roslaunch on its own master port, twice).
  catkin_run_tests_target("comedi" "refused_ends_stack" "comedi-refused_ends_stack.xml"
    COMMAND "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/comedi/comedi_refused_ends_stack.py --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/comedi-refused_ends_stack.xml"
    DEPENDENCIES tests)
  # The readiness check: 1 s runs of the loop (simulator, and the fake board-timed), about 8 s.
  catkin_run_tests_target("comedi" "stage_rt_check" "comedi-stage_rt_check.xml"
    COMMAND "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/comedi/stage_rt_check_runs.py --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/comedi-stage_rt_check.xml"
    DEPENDENCIES tests)
  catkin_run_tests_target("security" "firewall_two_hosts" "security-firewall_two_hosts.xml"
    COMMAND "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/security/firewall_two_hosts.py --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/security-firewall_two_hosts.xml"
    DEPENDENCIES tests)
  # The install space from a clean clone of HEAD, run with only its setup.bash (builds the whole stack once
  # more: 1-2 min with a warm ccache, about 4 min without; 3 min in all). Starts its own master on a free port.
  get_filename_component(XYSTAGE_SOURCE_ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." REALPATH)
  catkin_run_tests_target("install_space" "deploy" "install_space-deploy.xml"
    COMMAND "/usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/test/install_space/install_space_test.py --source ${XYSTAGE_SOURCE_ROOT} --gtest_output=xml:${CATKIN_TEST_RESULTS_DIR}/${PROJECT_NAME}/install_space-deploy.xml"
    DEPENDENCIES tests)
endif()
