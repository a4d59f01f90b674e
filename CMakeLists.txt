# Python build (scikit-build-core): the C++ core of cpp/ plus its nanobind module exoctl._core.
cmake_minimum_required(VERSION 3.22)
project(exoctl LANGUAGES CXX)

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)

# Unity builds: every translation unit here parses pinocchio's, Eigen's and nanobind's headers
# (10-12 CPU s each before a line of our code) and instantiates the same templates again (pinocchio's
# Model, Data and joint visitors); one batch per target (batch size 0) compiles them once per
# target. Batches of 8 took the bindings from 206 to 80 CPU s; one batch instead of two, 57.2 to
# 42.9 CPU s, back to back on this machine (BENCHMARKS.md,
# "The test suite's cost"). -DCMAKE_UNITY_BUILD=OFF compiles file by file.
if(NOT DEFINED CMAKE_UNITY_BUILD)
  set(CMAKE_UNITY_BUILD ON)
endif()
if(NOT DEFINED CMAKE_UNITY_BUILD_BATCH_SIZE)
  set(CMAKE_UNITY_BUILD_BATCH_SIZE 0)
endif()

# pinocchio's C++ library and CMake package ship inside the `pin` wheel (a cmeel prefix).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_PREFIX_PATH "${CMEEL_PREFIX}")
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# Found here too: imported targets (pinocchio's coal::coal among them) are directory-scoped,
# and _core links them through exoctl_core.
find_package(pinocchio REQUIRED)
# MuJoCo's C library and headers ship in the `mujoco` wheel; the simulation and cpp/'s
# exoctl_models link the same libmujoco the Python package loads.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import mujoco, os; print(os.path.dirname(mujoco.__file__))"
  OUTPUT_VARIABLE MUJOCO_PACKAGE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
set(MUJOCO_DIR "${MUJOCO_PACKAGE_DIR}")
add_subdirectory(cpp)

# The simulation: the plant and closed loop on MuJoCo, kept out of the core (controllers never
# depend on the simulator).
add_library(exoctl_sim STATIC cpp/sim/src/simulation.cpp)
target_include_directories(exoctl_sim PUBLIC cpp/sim/include)
target_link_libraries(exoctl_sim PUBLIC exoctl_core mujoco::mujoco)
set_target_properties(exoctl_sim PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_compile_options(exoctl_sim PRIVATE -Wall -Wextra)

nanobind_add_module(_core NB_STATIC bindings/module.cpp bindings/expose_kinematics.cpp
  bindings/expose_controllers.cpp bindings/expose_pipeline.cpp bindings/expose_sim.cpp
  bindings/expose_design.cpp bindings/expose_safety.cpp bindings/expose_models.cpp bindings/expose_device.cpp
  bindings/expose_controller_factories.cpp bindings/expose_canopen.cpp)
target_link_libraries(_core PRIVATE exoctl_core exoctl_device exoctl_sim exoctl_models)
# C++20 for the bindings alone: Boost.PFR reads a Params struct's field names (bind_params in
# bindings/expose.hpp) only from C++20 on; the core stays C++17.
target_compile_features(_core PRIVATE cxx_std_20)
# At run time pinocchio's shared libraries sit in site-packages/cmeel.prefix/lib and MuJoCo's in
# site-packages/mujoco.
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib;$ORIGIN/../mujoco")
install(TARGETS _core LIBRARY DESTINATION exoctl)

# Developer tools, not the product: the C++ timing loops of `exoctl bench` and the supervisor
# fuzzer of `exoctl safety fuzz` (benchmarks/), in a module of their own.
nanobind_add_module(_devtools NB_STATIC benchmarks/expose_devtools.cpp benchmarks/supervisor_fuzz.cpp)
target_include_directories(_devtools PRIVATE benchmarks)
target_link_libraries(_devtools PRIVATE exoctl_core exoctl_models)
set_target_properties(_devtools PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib;$ORIGIN/../mujoco")
install(TARGETS _devtools LIBRARY DESTINATION exoctl)

# examples/device_runner (a lab's C++ program running seed 003's controller, no Python), built
# here for its test in tests/test_device.py; its own CMakeLists.txt builds it against an
# installed core. toml++ comes from Debian's libtomlplusplus-dev.
if(EXOCTL_BUILD_TESTS)
  find_package(tomlplusplus REQUIRED)
  add_executable(device_runner examples/device_runner/main.cpp)
  target_link_libraries(device_runner PRIVATE exoctl_device exoctl_models
    tomlplusplus::tomlplusplus)
  target_compile_features(device_runner PRIVATE cxx_std_20)
  set_target_properties(device_runner PROPERTIES BUILD_RPATH "${CMEEL_PREFIX}/lib;${MUJOCO_PACKAGE_DIR}")
endif()
