cmake_minimum_required(VERSION 3.10)
project(hfr_egomotion)

# scripts/ holds the source-tree commands (demo, test, …), not installed programs.
#catkin_lint: ignore uninstalled_script

if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
add_compile_options(-Wall -Wextra)

find_package(catkin REQUIRED COMPONENTS geometry_msgs nav_msgs rosbag roscpp sensor_msgs tf2_msgs)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(OpenMP REQUIRED)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES hfr_egomotion_core
  CATKIN_DEPENDS geometry_msgs nav_msgs rosbag roscpp sensor_msgs tf2_msgs
  DEPENDS EIGEN3 OpenCV
)

include_directories(include)
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# ROS-free core library: Eigen and OpenCV only.
add_library(hfr_egomotion_core
  src/core/basis_flow.cpp
  src/core/camera.cpp
  src/core/estimator.cpp
  src/core/evaluation.cpp
  src/core/geometry.cpp
  src/core/gradients.cpp
  src/core/renderer.cpp
  src/core/sequence_io.cpp
)
target_link_libraries(hfr_egomotion_core PUBLIC ${OpenCV_LIBS} PRIVATE OpenMP::OpenMP_CXX)

# Command-line tools.
add_executable(render_sequence src/tools/bag_writer.cpp src/tools/render_sequence.cpp)
target_include_directories(render_sequence SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(render_sequence hfr_egomotion_core ${catkin_LIBRARIES})

add_executable(make_basis src/tools/make_basis.cpp)
target_link_libraries(make_basis hfr_egomotion_core)

add_executable(run_sequence src/tools/run_sequence.cpp)
target_link_libraries(run_sequence hfr_egomotion_core)

install(TARGETS hfr_egomotion_core
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS make_basis render_sequence run_sequence
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/
  DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  catkin_add_gtest(test_core
    test/test_geometry.cpp
    test/test_gradients.cpp
    test/test_basis_flow.cpp
    test/test_renderer.cpp
    test/test_estimator.cpp
    test/test_sequence_io.cpp
    test/test_main.cpp
  )
  target_link_libraries(test_core hfr_egomotion_core)

  catkin_add_gtest(test_bag test/test_bag.cpp test/test_main.cpp src/tools/bag_writer.cpp)
  target_include_directories(test_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_bag hfr_egomotion_core ${catkin_LIBRARIES})

  find_package(rostest REQUIRED)
  add_rostest(test/replay_ground_truth.test DEPENDENCIES render_sequence)
endif()
