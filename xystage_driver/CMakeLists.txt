cmake_minimum_required(VERSION 3.10)
project(xystage_driver)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(catkin REQUIRED)
find_package(Eigen3 REQUIRED)
find_package(Threads REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES xystage_driver_core
  DEPENDS EIGEN3
)

include_directories(include ${EIGEN3_INCLUDE_DIRS})

# ROS-free core: plant models, simulator, device interface, sample loop, loop registry.
add_library(xystage_driver_core
  src/linear_plant.cpp
  src/loop_registry.cpp
  src/plant_effects.cpp
  src/simulated_stage.cpp
  src/loop_timing.cpp
  src/sample_loop.cpp
)
target_link_libraries(xystage_driver_core Threads::Threads)

install(TARGETS xystage_driver_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/ DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_linear_plant test/test_linear_plant.cpp)
  target_link_libraries(test_linear_plant xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_plant_effects test/test_plant_effects.cpp)
  target_link_libraries(test_plant_effects xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_simulated_stage test/test_simulated_stage.cpp)
  target_link_libraries(test_simulated_stage xystage_driver_core GTest::gtest_main)
  catkin_add_gtest(test_sample_loop test/test_sample_loop.cpp)
  target_link_libraries(test_sample_loop xystage_driver_core GTest::gtest_main)
endif()
