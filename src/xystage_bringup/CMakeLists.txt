cmake_minimum_required(VERSION 3.10)
project(xystage_bringup)

find_package(catkin REQUIRED)
catkin_package()

install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # System tests of the whole stack live in the top-level test/ folder (linked here).
  file(GLOB XYSTAGE_SYSTEM_TESTS RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/test/*.test)
  foreach(system_test ${XYSTAGE_SYSTEM_TESTS})
    add_rostest(${system_test})
  endforeach()
endif()

catkin_install_python(PROGRAMS scripts/check_interface.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
