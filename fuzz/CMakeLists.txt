# The libFuzzer harnesses (scripts/fuzz builds this with clang 14 into .ws/fuzz): the package's
# sources the harnesses reach, compiled with AddressSanitizer, UndefinedBehaviorSanitizer and
# libFuzzer's coverage instrumentation; the system's libraries (OpenCV, roscpp's serialization,
# Fast CDR) as they are.
cmake_minimum_required(VERSION 3.16)
project(hfr_egomotion_fuzz CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(ROOT ${CMAKE_CURRENT_SOURCE_DIR}/..)
set(HFR_DDS_TYPES "" CACHE PATH "fastddsgen's output for idl/ (the catkin build's dds_types folder)")

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenMP REQUIRED)
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)

set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
add_compile_options(${SANITIZERS} -fsanitize=fuzzer-no-link -O1 -g)
add_link_options(${SANITIZERS})
include_directories(${ROOT}/include ${ROOT}/src/ros ${HFR_DDS_TYPES})
include_directories(SYSTEM ${OpenCV_INCLUDE_DIRS})

# The runtime (the generic per-frame kernels: no AVX dispatch), the data readers, the depth and
# DDS front end configs, the camera input check for sensor_msgs.
add_library(hfr_fuzz_core STATIC
  ${ROOT}/src/runtime/basis_flow.cpp ${ROOT}/src/runtime/camera.cpp ${ROOT}/src/runtime/camera_input.cpp
  ${ROOT}/src/runtime/analytic_basis.cpp ${ROOT}/src/runtime/depth_filter.cpp ${ROOT}/src/runtime/estimator.cpp
  ${ROOT}/src/runtime/geometry.cpp ${ROOT}/src/runtime/gradients.cpp ${ROOT}/src/runtime/moment_accumulation.cpp
  ${ROOT}/src/runtime/moment_kernel_generic.cpp ${ROOT}/src/runtime/parameters.cpp ${ROOT}/src/runtime/pipeline.cpp
  ${ROOT}/src/runtime/rectification.cpp
  ${ROOT}/src/data/dataset_readers.cpp ${ROOT}/src/data/sequence_io.cpp
  ${ROOT}/src/depth/depth_config.cpp ${ROOT}/src/dds/dds_config.cpp ${ROOT}/src/dds/frontend_config.cpp
  ${ROOT}/src/ros/image_checks.cpp)
target_link_libraries(hfr_fuzz_core PUBLIC Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs OpenMP::OpenMP_CXX)

add_library(hfr_fuzz_dds_types STATIC ${HFR_DDS_TYPES}/ros2_builtin_interfaces.cxx ${HFR_DDS_TYPES}/ros2_std_msgs.cxx
  ${HFR_DDS_TYPES}/ros2_sensor_msgs.cxx ${HFR_DDS_TYPES}/ros2_sensor_msgsPubSubTypes.cxx)
target_link_libraries(hfr_fuzz_dds_types PUBLIC fastcdr fastrtps)

foreach(h camera_message basis_file sequence config dds_camera)
  add_executable(fuzz_${h} fuzz_${h}.cpp)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${h} hfr_fuzz_core)
endforeach()
target_link_libraries(fuzz_camera_message roscpp_serialization rostime cpp_common)
target_link_libraries(fuzz_dds_camera hfr_fuzz_dds_types)

# The camera harnesses' binary seeds (fuzz/corpus: written by hand with this after a change to
# the message layouts). Instrumented like the rest, not a fuzzer.
add_executable(make_seeds make_seeds.cpp)
target_link_libraries(make_seeds hfr_fuzz_dds_types roscpp_serialization rostime cpp_common)
