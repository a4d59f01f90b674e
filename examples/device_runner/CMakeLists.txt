# Builds against the installed core (toml++: Debian's libtomlplusplus-dev):
#   cmake -S cpp -B build/cpp-alone -DCMAKE_PREFIX_PATH=<pinocchio prefix> -DMUJOCO_DIR=<MuJoCo folder>
#   cmake --build build/cpp-alone
#   cmake --install build/cpp-alone --prefix <exoctl prefix>
#   cmake -S examples/device_runner -B build/device_runner -DCMAKE_PREFIX_PATH="<exoctl prefix>;<pinocchio prefix>"
# <pinocchio prefix>: `python -m cmeel cmake` of a venv with the `pin` wheel; <MuJoCo folder>: one with
# include/mujoco/mujoco.h and libmujoco.so*, e.g. the `mujoco` wheel's package folder. (make test
# builds it inside the Python build instead: the top-level CMakeLists.txt.)
cmake_minimum_required(VERSION 3.22)
project(device_runner LANGUAGES CXX)
find_package(exoctl REQUIRED)
find_package(tomlplusplus REQUIRED)
add_executable(device_runner main.cpp)
target_link_libraries(device_runner PRIVATE exoctl::device exoctl::models tomlplusplus::tomlplusplus)
target_compile_features(device_runner PRIVATE cxx_std_20)
