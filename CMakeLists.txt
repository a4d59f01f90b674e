# Python build (scikit-build-core): the C++ core of cpp/ plus its nanobind module exoctl._core.
cmake_minimum_required(VERSION 3.22)
project(exoctl LANGUAGES CXX)

find_package(Python 3.10 COMPONENTS Interpreter Development.Module REQUIRED)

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
add_subdirectory(cpp)

nanobind_add_module(_core NB_STATIC bindings/module.cpp bindings/expose_kinematics.cpp
  bindings/expose_controllers.cpp bindings/expose_pipeline.cpp bindings/expose_design.cpp)
target_link_libraries(_core PRIVATE exoctl_core)
# At run time pinocchio's shared libraries sit in site-packages/cmeel.prefix/lib.
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib")
install(TARGETS _core LIBRARY DESTINATION exoctl)
