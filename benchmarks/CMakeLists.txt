# The C++ core, its GoogleTest suite and the libFuzzer targets built with AddressSanitizer and
# UndefinedBehaviorSanitizer (Debian's clang and libclang-rt-dev; `make sanitize`):
#   cmake -S benchmarks -B build/sanitize -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_PREFIX_PATH=<pinocchio prefix>
#   ctest --test-dir build/sanitize       # the sanitized tests, a short run of every fuzz target,
#                                         # and the replay of every saved finding
# A fuzz campaign: build/sanitize/fuzz_<name> -max_total_time=600 <new corpus dir> fuzz/corpus/<name>
cmake_minimum_required(VERSION 3.22)
project(exoctl_sanitized LANGUAGES CXX)

if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "libFuzzer needs clang (-DCMAKE_CXX_COMPILER=clang++), got ${CMAKE_CXX_COMPILER_ID}")
endif()
set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
# Line tables are all a sanitizer's report needs (file:line per frame); full debug info of the
# Eigen and pinocchio templates costs compile time and nothing a report shows.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -gline-tables-only -DNDEBUG" CACHE STRING "" FORCE)
# Every translation unit: the sanitizers (a finding aborts: no recovering past UB) and libFuzzer's
# coverage instrumentation; only the fuzz targets link libFuzzer's main.
set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
add_compile_options(${SANITIZERS} -fsanitize=fuzzer-no-link)
add_link_options(${SANITIZERS})

# ctest from the top: the core's gtest suite (its own enable_testing) and the fuzz runs below.
enable_testing()
set(EXOCTL_BUILD_TESTS ON CACHE BOOL "" FORCE)
find_package(pinocchio REQUIRED)
add_subdirectory(../cpp core)

set(FUZZ_SECONDS 10 CACHE STRING "length of each fuzz target's short run in ctest, s")
set(FUZZ_TARGETS supervised_step pipeline pid_admittance impedance_filter sliding_mode velocity_observer protocol)
add_library(exoctl_fuzz_support STATIC supervisor_fuzz.cpp ../cpp/tests/mjcf_model.cpp)
target_include_directories(exoctl_fuzz_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/../cpp/tests)
target_link_libraries(exoctl_fuzz_support PUBLIC exoctl_core pinocchio::pinocchio_parsers)
# mjcf_model.hpp names the shipped models from this directory (in the support library and its users).
target_compile_definitions(exoctl_fuzz_support PUBLIC EXOCTL_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../src/exoctl/models/data")
foreach(name IN LISTS FUZZ_TARGETS)
  add_executable(fuzz_${name} fuzz/fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE exoctl_fuzz_support)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  # New inputs go to a scratch corpus in the build tree; the seeds in the repo are only read.
  set(scratch ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  file(MAKE_DIRECTORY ${scratch})
  add_test(NAME fuzz_${name}_short
           COMMAND fuzz_${name} -max_total_time=${FUZZ_SECONDS} -max_len=8192 -seed=1 -print_final_stats=1
                   ${scratch} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name})
  # Every finding, once fixed, stays as a replayed regression input.
  file(GLOB findings ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/regressions/${name}/*)
  if(findings)
    add_test(NAME fuzz_${name}_regressions COMMAND fuzz_${name} ${findings})
  endif()
endforeach()
# The device protocol's target reads CRCs with zlib itself; its seeds are written by the protocol's
# own encoder: build/sanitize/protocol_seeds fuzz/corpus/protocol
find_package(ZLIB REQUIRED)
target_link_libraries(fuzz_protocol PRIVATE exoctl_device ZLIB::ZLIB)
add_executable(protocol_seeds fuzz/protocol_seeds.cpp)
target_link_libraries(protocol_seeds PRIVATE exoctl_device)
