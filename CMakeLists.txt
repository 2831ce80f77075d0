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
  dynamic_reconfigure
  geometry_msgs
  image_transport
  message_filters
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
# Each layer links only the OpenCV modules it needs: the runtime (what the robot runs) core and
# imgproc; reading sequences imgcodecs; learning dense flow (video: DIS; optflow: TV-L1); the
# baselines features2d, calib3d and video.
find_package(OpenCV REQUIRED COMPONENTS calib3d core features2d imgcodecs imgproc optflow video)
find_package(OpenMP REQUIRED)

add_message_files(FILES CameraMotion.msg GradientLevel.msg SpatioTemporalGradients.msg)
generate_messages(DEPENDENCIES geometry_msgs std_msgs)
# The egomotion nodelet's parameters that are safe to change while running.
generate_dynamic_reconfigure_options(cfg/Egomotion.cfg)

catkin_package(
  INCLUDE_DIRS include
  LIBRARIES
    ${PROJECT_NAME}_runtime ${PROJECT_NAME}_data ${PROJECT_NAME}_learning ${PROJECT_NAME}_evaluation
    ${PROJECT_NAME}_depth ${PROJECT_NAME}_dds ${PROJECT_NAME}_nodelets ${PROJECT_NAME}_depth_nodelets
    ${PROJECT_NAME}_dds_nodelets ${PROJECT_NAME}_replay_nodelets
  CATKIN_DEPENDS
    cv_bridge diagnostic_updater dynamic_reconfigure geometry_msgs image_transport message_filters message_runtime
    nav_msgs nodelet
    pluginlib rosbag roscpp sensor_msgs std_msgs std_srvs tf2_msgs tf2_ros
  DEPENDS EIGEN3 OpenCV
)

include_directories(include)
include_directories(SYSTEM ${EIGEN3_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})

# Layers (doc/design.md): one library per folder, dependencies one way:
#   runtime <- data <- learning;  runtime <- evaluation;  runtime <- nodelets (ROS);  tools -> all.
# runtime: what runs on the robot, ROS-free, Eigen and OpenCV core/imgproc only.
add_library(${PROJECT_NAME}_runtime
  src/runtime/basis_flow.cpp
  src/runtime/camera.cpp
  src/runtime/camera_input.cpp
  src/runtime/analytic_basis.cpp
  src/runtime/depth_filter.cpp
  src/runtime/estimator.cpp
  src/runtime/geometry.cpp
  src/runtime/gradients.cpp
  src/runtime/moment_accumulation.cpp
  src/runtime/moment_kernel_generic.cpp
  src/runtime/parameters.cpp
  src/runtime/pipeline.cpp
  src/runtime/rectification.cpp
)
target_link_libraries(${PROJECT_NAME}_runtime PUBLIC opencv_core opencv_imgproc PRIVATE OpenMP::OpenMP_CXX)
# The per-frame loops (filters, accumulation) vectorise at -O3 (measured: pyramid 1.5 -> 0.6 ms
# per 512x512 frame); still no -march, so one binary runs on any x86-64 or ARM.
set_source_files_properties(src/runtime/depth_filter.cpp src/runtime/gradients.cpp src/runtime/estimator.cpp
  src/runtime/moment_accumulation.cpp src/runtime/moment_kernel_generic.cpp PROPERTIES COMPILE_OPTIONS "-O3")
# On x86-64 the per-frame kernels (accumulation, pyramid filters) are also built for AVX2 and
# AVX-512F, each in its own translation unit with its own flags, and chosen at run time from
# what the CPU reports (include/hfr_egomotion/runtime/simd.h): one binary, the widest vectors
# the robot's CPU has.
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(${PROJECT_NAME}_runtime PRIVATE src/runtime/moment_kernel_avx2.cpp src/runtime/moment_kernel_avx512.cpp)
  set_source_files_properties(src/runtime/moment_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-O3;-mavx2;-mfma")
  set_source_files_properties(src/runtime/moment_kernel_avx512.cpp
    PROPERTIES COMPILE_OPTIONS "-O3;-mavx512f;-mavx2;-mfma;-mprefer-vector-width=512")
  target_compile_definitions(${PROJECT_NAME}_runtime PRIVATE HFR_EGOMOTION_X86_KERNELS)
endif()

# data: sequence formats, dataset readers, the synthetic scene renderer.
add_library(${PROJECT_NAME}_data src/data/dataset_readers.cpp src/data/renderer.cpp src/data/sequence_io.cpp src/data/street.cpp)
target_link_libraries(${PROJECT_NAME}_data PUBLIC ${PROJECT_NAME}_runtime opencv_imgcodecs PRIVATE OpenMP::OpenMP_CXX)

# learning: basis flows from image sequences with known motion (dense flow: DIS, TV-L1).
add_library(${PROJECT_NAME}_learning src/learning/learner.cpp)
target_link_libraries(${PROJECT_NAME}_learning PUBLIC ${PROJECT_NAME}_data opencv_video opencv_optflow)

# evaluation: scores against ground truth, the covariance calibration, the baselines.
add_library(${PROJECT_NAME}_evaluation src/evaluation/baselines.cpp src/evaluation/depth_evaluation.cpp
  src/evaluation/evaluation.cpp)
target_link_libraries(${PROJECT_NAME}_evaluation PUBLIC ${PROJECT_NAME}_runtime opencv_calib3d opencv_features2d
  opencv_video)

# depth: the dense depth stages (translational flow by DIS or TV-L1, or the direct measurement;
# the per-pixel inverse-depth filter), ROS-free; the egomotion chain does not link it (it needs OpenCV's video module).
add_library(${PROJECT_NAME}_depth src/depth/depth_config.cpp src/depth/depth_pipeline.cpp
  src/depth/direct_measurement.cpp src/depth/epipolar_refinement.cpp src/depth/inverse_depth_map.cpp
  src/depth/translational_flow.cpp)
target_link_libraries(${PROJECT_NAME}_depth PUBLIC ${PROJECT_NAME}_runtime opencv_video opencv_optflow)
# -fno-math-errno: sqrt without errno, so that the per-pixel rows vectorise (nothing reads errno).
set_source_files_properties(src/depth/direct_measurement.cpp src/depth/epipolar_refinement.cpp
  src/depth/inverse_depth_map.cpp src/depth/translational_flow.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno")
# The epipolar refinement's patch kernel also for AVX2 with FMA on x86-64, chosen at run time as
# the runtime's kernels are (simd.h).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
  target_sources(${PROJECT_NAME}_depth PRIVATE src/depth/epipolar_kernel_avx2.cpp)
  set_source_files_properties(src/depth/epipolar_kernel_avx2.cpp PROPERTIES COMPILE_OPTIONS "-O3;-mavx2;-mfma")
  target_compile_definitions(${PROJECT_NAME}_depth PRIVATE HFR_EGOMOTION_X86_KERNELS)
endif()

# dds: the Fast DDS link to ROS 2 (doc/dds.md), ROS-free. The ROS 2 message types of idl/ are
# compiled by fastddsgen at build time (-typeros2: ROS 2's type names); the participant is
# loopback-only by default, built in code (participant.h).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)
set(HFR_IDL_NAMES ros2_builtin_interfaces ros2_std_msgs ros2_geometry_msgs ros2_nav_msgs ros2_tf2_msgs
  ros2_sensor_msgs)
set(HFR_DDS_GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/dds_types)
set(HFR_IDL_FILES)
set(HFR_DDS_GEN_SOURCES)
foreach(n ${HFR_IDL_NAMES})
  list(APPEND HFR_IDL_FILES ${PROJECT_SOURCE_DIR}/idl/${n}.idl)
  list(APPEND HFR_DDS_GEN_SOURCES ${HFR_DDS_GEN_DIR}/${n}.cxx ${HFR_DDS_GEN_DIR}/${n}PubSubTypes.cxx)
endforeach()
add_custom_command(OUTPUT ${HFR_DDS_GEN_SOURCES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${HFR_DDS_GEN_DIR}
  COMMAND ${FASTDDSGEN} -replace -typeros2 -cs -d ${HFR_DDS_GEN_DIR} -I ${PROJECT_SOURCE_DIR}/idl ${HFR_IDL_FILES}
    > ${HFR_DDS_GEN_DIR}.log
  DEPENDS ${HFR_IDL_FILES}
  COMMENT "fastddsgen: the ROS 2 message types of idl/")
set_source_files_properties(${HFR_DDS_GEN_SOURCES} PROPERTIES GENERATED TRUE COMPILE_OPTIONS "-w")
add_library(${PROJECT_NAME}_dds ${HFR_DDS_GEN_SOURCES} src/dds/dds_config.cpp src/dds/frontend_config.cpp
  src/dds/participant.cpp)
# The generated headers live in the build tree (made by the command above).
#catkin_lint: ignore_once missing_directory external_interface_path
target_include_directories(${PROJECT_NAME}_dds SYSTEM PUBLIC ${HFR_DDS_GEN_DIR})
target_link_libraries(${PROJECT_NAME}_dds PUBLIC ${PROJECT_NAME}_runtime fastrtps fastcdr)

# ros: the chain's nodelets (thin glue around the runtime), and the replay-only nodelets in a
# library of their own; the same classes as nodes.
add_library(${PROJECT_NAME}_nodelets
  src/ros/egomotion_nodelet.cpp
  src/ros/egomotion_ros.cpp
  src/ros/gradient_nodelet.cpp
  src/ros/gradient_ros.cpp
  src/ros/image_checks.cpp
  src/ros/parameters.cpp
)
target_include_directories(${PROJECT_NAME}_nodelets SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_runtime ${catkin_LIBRARIES})
add_dependencies(${PROJECT_NAME}_nodelets ${PROJECT_NAME}_generate_messages_cpp ${PROJECT_NAME}_gencfg)

# The depth stages' nodelets in a library of their own (they link the depth library, OpenCV's
# video module and PCL; the egomotion chain's library links none of them). PCL (through pcl_ros)
# is included by depth_map_nodelet.cpp alone: its headers are slow to compile.
find_package(pcl_ros REQUIRED)
find_package(pcl_conversions REQUIRED)
add_library(${PROJECT_NAME}_depth_nodelets src/ros/depth_map_nodelet.cpp src/ros/depth_parameters.cpp
  src/ros/translational_flow_nodelet.cpp)
add_dependencies(${PROJECT_NAME}_depth_nodelets ${PROJECT_NAME}_generate_messages_cpp)
target_include_directories(${PROJECT_NAME}_depth_nodelets SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
set_source_files_properties(src/ros/depth_map_nodelet.cpp PROPERTIES INCLUDE_DIRECTORIES
  "${pcl_ros_INCLUDE_DIRS};${pcl_conversions_INCLUDE_DIRS}")
target_link_libraries(${PROJECT_NAME}_depth_nodelets ${PROJECT_NAME}_depth ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES}
  ${pcl_ros_LIBRARIES})

# The DDS bridge's nodelet in a library of its own (it links Fast DDS; the chain's does not).
add_library(${PROJECT_NAME}_dds_nodelets src/ros/dds_bridge_nodelet.cpp)
target_include_directories(${PROJECT_NAME}_dds_nodelets SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_dds_nodelets ${PROJECT_NAME}_dds ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES})

add_library(${PROJECT_NAME}_replay_nodelets src/ros/bag_camera_nodelet.cpp)
target_include_directories(${PROJECT_NAME}_replay_nodelets SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(${PROJECT_NAME}_replay_nodelets ${catkin_LIBRARIES})

foreach(node gradient_node egomotion_node translational_flow_node depth_map_node dds_bridge_node)
  add_executable(${node} src/ros/nodes/${node}.cpp)
  target_include_directories(${node} SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(${node} ${catkin_LIBRARIES})
endforeach()

# tools: command-line programs over every layer.
add_executable(render_sequence src/tools/bag_writer.cpp src/tools/render_sequence.cpp)
target_include_directories(render_sequence SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(render_sequence ${PROJECT_NAME}_data ${catkin_LIBRARIES})

add_executable(sequence_to_bag src/tools/bag_writer.cpp src/tools/sequence_to_bag.cpp)
target_include_directories(sequence_to_bag SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(sequence_to_bag ${PROJECT_NAME}_data ${catkin_LIBRARIES})

add_executable(make_basis src/tools/make_basis.cpp)
target_link_libraries(make_basis ${PROJECT_NAME}_data)

add_executable(run_sequence src/tools/run_sequence.cpp src/tools/learn_source.cpp)
target_include_directories(run_sequence SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(run_sequence ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation ${catkin_LIBRARIES})

add_executable(learn_basis src/tools/learn_basis.cpp src/tools/learn_source.cpp)
target_include_directories(learn_basis SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(learn_basis ${PROJECT_NAME}_learning ${catkin_LIBRARIES})

add_executable(dds_echo src/tools/dds_echo.cpp)
target_link_libraries(dds_echo ${PROJECT_NAME}_dds)
add_executable(dds_play src/tools/dds_play.cpp)
target_include_directories(dds_play SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(dds_play ${PROJECT_NAME}_dds ${catkin_LIBRARIES})
add_executable(egomotion_dds src/tools/egomotion_dds.cpp)
target_link_libraries(egomotion_dds ${PROJECT_NAME}_dds)
add_executable(dds_bridge_latency src/tools/dds_bridge_latency.cpp)
target_include_directories(dds_bridge_latency SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(dds_bridge_latency ${PROJECT_NAME}_dds ${catkin_LIBRARIES})

add_executable(evaluate_depth src/tools/evaluate_depth.cpp)
target_link_libraries(evaluate_depth ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation ${PROJECT_NAME}_depth)

# The depth map's PCL cloud is timed in benchmark_cloud.cpp, the benchmark's only PCL unit.
add_executable(benchmark src/tools/benchmark.cpp src/tools/benchmark_cloud.cpp)
set_source_files_properties(src/tools/benchmark_cloud.cpp PROPERTIES INCLUDE_DIRECTORIES "${pcl_ros_INCLUDE_DIRS}")
target_link_libraries(benchmark ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation ${PROJECT_NAME}_depth pcl_common
  pcl_filters)
target_compile_definitions(benchmark PRIVATE HFR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

add_executable(parameter_table src/tools/parameter_table.cpp)
target_include_directories(parameter_table SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_link_libraries(parameter_table ${PROJECT_NAME}_depth_nodelets ${PROJECT_NAME}_dds_nodelets ${PROJECT_NAME}_nodelets ${PROJECT_NAME}_evaluation ${catkin_LIBRARIES})

add_executable(evaluate src/tools/evaluate.cpp)
target_link_libraries(evaluate ${PROJECT_NAME}_learning ${PROJECT_NAME}_evaluation)

install(TARGETS ${PROJECT_NAME}_runtime ${PROJECT_NAME}_data ${PROJECT_NAME}_learning ${PROJECT_NAME}_evaluation
    ${PROJECT_NAME}_depth ${PROJECT_NAME}_dds
    ${PROJECT_NAME}_nodelets ${PROJECT_NAME}_depth_nodelets ${PROJECT_NAME}_dds_nodelets ${PROJECT_NAME}_replay_nodelets
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_GLOBAL_BIN_DESTINATION})
install(TARGETS benchmark dds_bridge_latency dds_bridge_node dds_echo dds_play egomotion_dds depth_map_node egomotion_node evaluate evaluate_depth gradient_node learn_basis make_basis parameter_table render_sequence
    run_sequence sequence_to_bag translational_flow_node
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nodelet_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(DIRECTORY include/${PROJECT_NAME}/
  DESTINATION ${CATKIN_PACKAGE_INCLUDE_DESTINATION})
install(DIRECTORY config launch rviz
  DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  # One gtest binary per layer (test/<layer>/); the runtime's tests render their scenes with the
  # data layer and score them with the evaluation layer.
  catkin_add_gtest(test_runtime
    test/runtime/test_basis_flow.cpp
    test/runtime/test_depth_filter.cpp
    test/runtime/test_estimator.cpp
    test/runtime/test_geometry.cpp
    test/runtime/test_gradients.cpp
    test/runtime/test_parameters.cpp
    test/runtime/test_pipeline.cpp
    test/runtime/test_rectification.cpp
    test/runtime/test_robustness.cpp
    test/test_main.cpp
  )
  target_link_libraries(test_runtime ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation opencv_calib3d)
  target_compile_definitions(test_runtime PRIVATE HFR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

  # The allocation test replaces operator new for its whole process: a binary of its own, and
  # none in the sanitizer build (scripts/test --sanitize), where AddressSanitizer replaces it.
  if(NOT CMAKE_CXX_FLAGS MATCHES "sanitize=address")
    catkin_add_gtest(test_runtime_allocation test/runtime/test_allocation.cpp test/test_main.cpp)
    target_link_libraries(test_runtime_allocation ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation)
  endif()

  catkin_add_gtest(test_data
    test/data/test_dataset_readers.cpp
    test/data/test_renderer.cpp
    test/data/test_sequence_io.cpp
    test/test_main.cpp
  )
  target_link_libraries(test_data ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation)

  catkin_add_gtest(test_dds test/dds/test_dds.cpp test/test_main.cpp)
  target_link_libraries(test_dds ${PROJECT_NAME}_dds)
  target_compile_definitions(test_dds PRIVATE HFR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config"
    HFR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  catkin_add_gtest(test_depth test/depth/test_depth.cpp test/test_main.cpp)
  target_link_libraries(test_depth ${PROJECT_NAME}_depth ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation)
  target_compile_definitions(test_depth PRIVATE HFR_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

  catkin_add_gtest(test_learning test/learning/test_learner.cpp test/test_main.cpp)
  target_link_libraries(test_learning ${PROJECT_NAME}_learning ${PROJECT_NAME}_evaluation)

  catkin_add_gtest(test_evaluation test/evaluation/test_evaluation.cpp test/test_main.cpp)
  target_link_libraries(test_evaluation ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation)

  catkin_add_gtest(test_ros test/ros/test_image_checks.cpp test/ros/test_reconfigure.cpp test/test_main.cpp)
  add_dependencies(test_ros ${PROJECT_NAME}_gencfg)
  target_include_directories(test_ros SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_ros ${PROJECT_NAME}_nodelets ${catkin_LIBRARIES})

  catkin_add_gtest(test_tools test/tools/test_bag.cpp test/test_main.cpp src/tools/bag_writer.cpp)
  target_include_directories(test_tools SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
  target_link_libraries(test_tools ${PROJECT_NAME}_data ${PROJECT_NAME}_evaluation ${catkin_LIBRARIES})

  find_package(roslaunch REQUIRED)
  roslaunch_add_file_check(launch/egomotion.launch)
  roslaunch_add_file_check(launch/replay.launch)
  roslaunch_add_file_check(launch/learn_basis.launch bag:=drive.bag out:=basis.json)
  find_package(rostest REQUIRED)
  add_rostest(test/replay_ground_truth.test DEPENDENCIES render_sequence)
  add_rostest(test/chain.test DEPENDENCIES render_sequence make_basis ${PROJECT_NAME}_nodelets
    ${PROJECT_NAME}_replay_nodelets)
  add_rostest(test/bad_input.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/bad_input_30hz.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/bad_params.test DEPENDENCIES egomotion_node ${PROJECT_NAME}_nodelets)
  add_rostest(test/bag_loop.test DEPENDENCIES render_sequence ${PROJECT_NAME}_nodelets)
  add_rostest(test/late_transform.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/schedule_from_bounds.test DEPENDENCIES ${PROJECT_NAME}_nodelets)
  add_rostest(test/malformed_input.test DEPENDENCIES render_sequence make_basis ${PROJECT_NAME}_nodelets)
  add_rostest(test/load_cycles.test DEPENDENCIES ${PROJECT_NAME}_nodelets ${PROJECT_NAME}_depth_nodelets
    ${PROJECT_NAME}_dds_nodelets)
  add_rostest(test/dds_bridge.test DEPENDENCIES render_sequence dds_echo ${PROJECT_NAME}_nodelets
    ${PROJECT_NAME}_dds_nodelets)
  add_rostest(test/depth_chain.test DEPENDENCIES render_sequence ${PROJECT_NAME}_nodelets ${PROJECT_NAME}_depth_nodelets)
endif()
