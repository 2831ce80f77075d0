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

find_package(catkin REQUIRED COMPONENTS
  cv_bridge
  diagnostic_updater
  geometry_msgs
  image_transport
  message_generation
  nav_msgs
  nodelet
  pluginlib
  rosbag
  roscpp
  sensor_msgs
  std_msgs
  std_srvs
  tf2_msgs
  tf2_ros
)
find_package(Eigen3 REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS calib3d core features2d imgcodecs imgproc optflow video)
find_package(OpenMP REQUIRED)

add_message_files(FILES GradientLevel.msg SpatioTemporalGradients.msg)
generate_messages(DEPENDENCIES std_msgs)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  CATKIN_DEPENDS
    cv_bridge diagnostic_updater geometry_msgs image_transport message_runtime nav_msgs nodelet
    pluginlib rosbag roscpp sensor_msgs std_msgs std_srvs tf2_msgs tf2_ros
  DEPENDS EIGEN3 OpenCV
)

include_directories(include)
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# ROS-free core library: Eigen and OpenCV only.
add_library(hfr_egomotion_core
  src/core/baselines.cpp
  src/core/basis_flow.cpp
  src/core/camera.cpp
  src/core/dataset_readers.cpp
  src/core/depth_filter.cpp
  src/core/estimator.cpp
  src/core/evaluation.cpp
  src/core/geometry.cpp
  src/core/gradients.cpp
  src/core/learner.cpp
  src/core/moment_accumulation.cpp
  src/core/moment_kernel_generic.cpp
  src/core/renderer.cpp
  src/core/sequence_io.cpp
)
target_link_libraries(hfr_egomotion_core PUBLIC ${OpenCV_LIBS} PRIVATE OpenMP::OpenMP_CXX)
# The per-frame loops (filters, accumulation) vectorise at -O3 (measured: pyramid 1.5 -> 0.6 ms
# per 512x512 frame); still no -march, so one binary runs on any x86-64 or ARM.
set_source_files_properties(src/core/depth_filter.cpp src/core/gradients.cpp src/core/estimator.cpp src/core/moment_accumulation.cpp
  src/core/moment_kernel_generic.cpp PROPERTIES COMPILE_OPTIONS "-O3")
# On x86-64 the per-frame kernels (accumulation, pyramid filters) are also built for AVX2 and
# AVX-512F, each in its own translation unit with its own flags, and chosen at run time from
# what the CPU reports (include/hfr_egomotion/simd.h): one binary, the widest vectors the
# robot's CPU has.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(hfr_egomotion_core PRIVATE src/core/moment_kernel_avx2.cpp src/core/moment_kernel_avx512.cpp)
  set_source_files_properties(src/core/moment_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-O3;-mavx2;-mfma")
  set_source_files_properties(src/core/moment_kernel_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-O3;-mavx512f;-mavx2;-mfma;-mprefer-vector-width=512")
  target_compile_definitions(hfr_egomotion_core PRIVATE HFR_EGOMOTION_X86_KERNELS)
endif()

# Nodelets: thin ROS glue around the core (src/nodelets), and the same classes as nodes.
add_library(${PROJECT_NAME}_nodelets
  src/nodelets/bag_camera_nodelet.cpp
  src/nodelets/egomotion_nodelet.cpp
  src/nodelets/egomotion_ros.cpp
  src/nodelets/gradient_nodelet.cpp
  src/nodelets/gradient_ros.cpp
  src/nodelets/image_checks.cpp
)
target_include_directories(${PROJECT_NAME}_nodelets SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_core ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_generate_messages_cpp)

foreach(node gradient_node egomotion_node)
  add_executable(${node} src/nodes/${node}.cpp)
  target_include_directories(${node} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(${node} ${catkin_LIBRARIES})
endforeach()

# Command-line tools.
add_executable(render_sequence src/tools/bag_writer.cpp src/tools/render_sequence.cpp)
target_include_directories(render_sequence SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(render_sequence hfr_egomotion_core ${catkin_LIBRARIES})

add_executable(sequence_to_bag src/tools/bag_writer.cpp src/tools/sequence_to_bag.cpp)
target_include_directories(sequence_to_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(sequence_to_bag hfr_egomotion_core ${catkin_LIBRARIES})

add_executable(make_basis src/tools/make_basis.cpp)
target_link_libraries(make_basis hfr_egomotion_core)

add_executable(run_sequence src/tools/run_sequence.cpp src/tools/learn_source.cpp)
target_include_directories(run_sequence SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(run_sequence hfr_egomotion_core ${catkin_LIBRARIES})

add_executable(learn_basis src/tools/learn_basis.cpp src/tools/learn_source.cpp)
target_include_directories(learn_basis SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(learn_basis hfr_egomotion_core ${catkin_LIBRARIES})

add_executable(benchmark src/tools/benchmark.cpp)
target_link_libraries(benchmark hfr_egomotion_core)

add_executable(evaluate src/tools/evaluate.cpp)
target_link_libraries(evaluate hfr_egomotion_core)

install(TARGETS ${PROJECT_NAME}_core ${PROJECT_NAME}_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS benchmark egomotion_node evaluate gradient_node learn_basis make_basis render_sequence run_sequence sequence_to_bag
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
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
    test/test_robustness.cpp
    test/test_learner.cpp
    test/test_dataset_readers.cpp
    test/test_depth_filter.cpp
    test/test_main.cpp
  )
  target_link_libraries(test_core hfr_egomotion_core)

  catkin_add_gtest(test_allocation test/test_allocation.cpp test/test_main.cpp)
  target_link_libraries(test_allocation ${PROJECT_NAME}_core)

  catkin_add_gtest(test_bag test/test_bag.cpp test/test_main.cpp src/tools/bag_writer.cpp)
  target_include_directories(test_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_bag hfr_egomotion_core ${catkin_LIBRARIES})

  catkin_add_gtest(test_image_checks test/test_image_checks.cpp test/test_main.cpp)
  target_include_directories(test_image_checks SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_image_checks ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES})

  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch/egomotion.launch)
  roslaunch_add_file_check(launch/replay.launch)
  roslaunch_add_file_check(launch/learn_basis.launch bag:=drive.bag out:=basis.json)
  find_package(rostest REQUIRED)
  add_rostest(test/replay_ground_truth.test DEPENDENCIES render_sequence)
  add_rostest(test/chain.test DEPENDENCIES render_sequence make_basis ${PROJECT_NAME}_nodelets)
  add_rostest(test/bad_input.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/bad_input_30hz.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
endif()
