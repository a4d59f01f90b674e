# exoctl C++ core: a plain CMake library a C++ user can embed without Python.
#   cmake -S cpp -B build/cpp -DCMAKE_PREFIX_PATH=<pinocchio prefix> -DEXOCTL_BUILD_TESTS=ON
# and -DMUJOCO_DIR=<MuJoCo folder> for exoctl::models (examples/device_runner/CMakeLists.txt).
cmake_minimum_required(VERSION 3.22)
project(exoctl_core LANGUAGES CXX)

option(EXOCTL_BUILD_TESTS "Build the GoogleTest suite" OFF)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(pinocchio REQUIRED)

# Unity builds, one batch per target: pinocchio's headers parsed once per target, not per file
# (the top-level CMakeLists.txt says why). -DCMAKE_UNITY_BUILD=OFF compiles file by file.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()
if(NOT DEFINED CMAKE_UNITY_BUILD_BATCH_SIZE)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 0)
endif()

add_library(exoctl_core STATIC
  src/admittance.cpp
  src/baselines.cpp
  src/certify.cpp
  src/controller_factories.cpp
  src/controllers.cpp
  src/dynamics.cpp
  src/fusion.cpp
  src/kinematics.cpp
  src/levant_differentiator.cpp
  src/log_layout.cpp
  src/output_stage.cpp
  src/pipeline.cpp
  src/safety.cpp
  src/sliding_mode.cpp
  src/step.cpp
  src/task_pid.cpp
  src/task_space.cpp
  src/time_base_generator.cpp
  src/velocity_observer.cpp)
add_library(exoctl::core ALIAS exoctl_core)
target_compile_features(exoctl_core PUBLIC cxx_std_17)
target_include_directories(exoctl_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
# The OpenMP-based targets are not needed.
target_link_libraries(exoctl_core PUBLIC pinocchio::pinocchio_default)
# Lets tests forbid heap allocation inside update() (Eigen::internal::set_is_malloc_allowed);
# costs nothing where no allocation happens.
target_compile_definitions(exoctl_core PUBLIC EIGEN_RUNTIME_NO_MALLOC)
set_target_properties(exoctl_core PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(exoctl_core PRIVATE -Wall -Wextra)

# The device runtime (protocol codec, link bookkeeping, logger ring): the core plus POSIX threads,
# no MuJoCo.
find_package(Threads REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of the device protocol
add_library(exoctl_device STATIC device/src/can.cpp device/src/canopen.cpp device/src/canopen_drive.cpp device/src/clock.cpp device/src/hardware_endpoint.cpp device/src/netft.cpp device/src/endpoint.cpp device/src/link_monitor.cpp device/src/protocol.cpp
  device/src/row_ring.cpp device/src/runner.cpp device/src/udp.cpp)
add_library(exoctl::device ALIAS exoctl_device)
target_include_directories(exoctl_device PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/device/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(exoctl_device PUBLIC exoctl_core Threads::Threads PRIVATE ZLIB::ZLIB)
set_target_properties(exoctl_device PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(exoctl_device PRIVATE -Wall -Wextra)

# The controllers' pinocchio model built from MuJoCo's compiled model (exoctl/models/robot_model.hpp):
# the core takes a pinocchio::Model and never links MuJoCo, so this library is its own. MuJoCo is a
# folder with include/mujoco/mujoco.h and libmujoco.so* (a MuJoCo release, or the `mujoco` wheel's
# package folder: the Python build passes that one), given as MUJOCO_DIR; without it, no
# exoctl::models.
set(MUJOCO_DIR "" CACHE PATH "MuJoCo: the folder with include/mujoco and libmujoco.so")
if(MUJOCO_DIR)
  file(GLOB MUJOCO_LIBRARY "${MUJOCO_DIR}/libmujoco.so*" "${MUJOCO_DIR}/lib/libmujoco.so*")
  list(SORT MUJOCO_LIBRARY)
  list(GET MUJOCO_LIBRARY 0 MUJOCO_LIBRARY)
  if(NOT EXISTS "${MUJOCO_LIBRARY}" OR NOT EXISTS "${MUJOCO_DIR}/include/mujoco/mujoco.h")
    message(FATAL_ERROR "MUJOCO_DIR=${MUJOCO_DIR}: no libmujoco.so* or include/mujoco/mujoco.h there")
  endif()
  add_library(mujoco::mujoco SHARED IMPORTED GLOBAL)
  set_target_properties(mujoco::mujoco PROPERTIES IMPORTED_LOCATION "${MUJOCO_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${MUJOCO_DIR}/include")
  add_library(exoctl_models STATIC models/src/robot_model.cpp)
  add_library(exoctl::models ALIAS exoctl_models)
  target_include_directories(exoctl_models PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/models/include> $<INSTALL_INTERFACE:include>)
  target_link_libraries(exoctl_models PUBLIC pinocchio::pinocchio_default mujoco::mujoco)
  set_target_properties(exoctl_models PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(exoctl_models PRIVATE -Wall -Wextra)
endif()

# Installed alone (cmake -S cpp), the core is a CMake package: find_package(exoctl) gives
# exoctl::core, exoctl::device and, built with MUJOCO_DIR, exoctl::models (examples/device_runner
# builds against them). The package remembers where that MuJoCo is.
if(PROJECT_IS_TOP_LEVEL)
  set_target_properties(exoctl_core PROPERTIES EXPORT_NAME core)
  set_target_properties(exoctl_device PROPERTIES EXPORT_NAME device)
  set(installed exoctl_core exoctl_device)
  set(mujoco_target "")
  if(TARGET exoctl_models)
    set_target_properties(exoctl_models PROPERTIES EXPORT_NAME models)
    list(APPEND installed exoctl_models)
    install(DIRECTORY models/include/ DESTINATION include)
    string(CONCAT mujoco_target "if(NOT TARGET mujoco::mujoco)\n  add_library(mujoco::mujoco SHARED IMPORTED)\n"
      "  set_target_properties(mujoco::mujoco PROPERTIES IMPORTED_LOCATION \"${MUJOCO_LIBRARY}\"\n"
      "    INTERFACE_INCLUDE_DIRECTORIES \"${MUJOCO_DIR}/include\")\nendif()\n")
  endif()
  install(TARGETS ${installed} EXPORT exoctlTargets ARCHIVE DESTINATION lib)
  install(DIRECTORY include/ device/include/ DESTINATION include)
  install(EXPORT exoctlTargets NAMESPACE exoctl:: DESTINATION lib/cmake/exoctl)
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/exoctlConfig.cmake
    "include(CMakeFindDependencyMacro)\nfind_dependency(pinocchio)\nfind_dependency(Threads)\n"
    "find_dependency(ZLIB)\n${mujoco_target}include(\${CMAKE_CURRENT_LIST_DIR}/exoctlTargets.cmake)\n")
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/exoctlConfig.cmake DESTINATION lib/cmake/exoctl)
endif()

if(EXOCTL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_executable(exoctl_core_tests tests/test_kinematics.cpp tests/test_controllers.cpp
    tests/test_certify.cpp tests/test_safety.cpp tests/test_velocity_observer.cpp tests/test_levant_differentiator.cpp tests/test_step.cpp
    tests/test_row_ring.cpp tests/test_protocol.cpp
    tests/test_link_monitor.cpp tests/test_udp.cpp tests/test_device_loop.cpp tests/test_runner_loop.cpp tests/test_controller_factories.cpp tests/test_canopen.cpp tests/test_netft.cpp tests/no_malloc.cpp tests/mjcf_model.cpp
    ../benchmarks/supervisor_fuzz.cpp)
  target_include_directories(exoctl_core_tests PRIVATE ../benchmarks)
  # The tests read the shipped models with pinocchio's MJCF reader (tests/mjcf_model.hpp).
  target_link_libraries(exoctl_core_tests PRIVATE exoctl_core exoctl_device pinocchio::pinocchio_parsers
    GTest::gtest_main)
  target_compile_definitions(exoctl_core_tests PRIVATE
    EXOCTL_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../src/exoctl/models/data")
  # The test code itself at -O1 (after the build type's -O3, so it wins): less to optimize in the
  # build's costliest files (test_step, test_velocity_observer); the code under test is the core
  # library's, built at the build type's level. Not yet measured on its own (BENCHMARKS.md).
  target_compile_options(exoctl_core_tests PRIVATE -O1)
  include(GoogleTest)
  gtest_discover_tests(exoctl_core_tests)
endif()
