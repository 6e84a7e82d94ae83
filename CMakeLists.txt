cmake_minimum_required(VERSION 3.25)
project(wts VERSION 0.1.0 LANGUAGES C CXX  # C only for FindHDF5's try-compile; no C sources
        DESCRIPTION "Where To Start? Transferring simple skills to complex environments")

# ---- build settings -------------------------------------------------------------------------------
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "" FORCE)
endif()
# RelWithDebInfo keeps asserts off and optimises like Release (-O2); debug info is cheap and helps gdb.
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O2 -g1 -DNDEBUG")

option(WTS_BUILD_TESTS "Build the GoogleTest suites" ON)
option(WTS_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(WTS_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(WTS_USE_CCACHE "Use ccache when it is installed" ON)
option(WTS_MPI "Use MPI when CMake finds it (mpirun -n N wts collect|eval|train)" ON)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND WTS_USE_CCACHE)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  message(STATUS "wts: using ccache ${CCACHE_PROGRAM}")
endif()

option(WTS_FUZZ "Build the libFuzzer targets of fuzz/ (clang; every library instrumented for coverage)" OFF)

if(WTS_SANITIZE)
  # Undefined behaviour stops the program (a report is a failure, not a warning in a passing test's log).
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # Under ASan, Eigen 3.4 stops trusting malloc's alignment and switches to its own offset allocations;
  # system libraries built without ASan (OMPL, FCL) then free our Eigen buffers with plain free(): bad-free.
  # glibc's malloc is 16-byte aligned, which is what Eigen needs here, so keep the system's ABI.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  add_link_options(-fsanitize=address,undefined)
endif()
if(WTS_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "WTS_FUZZ needs clang (libFuzzer): configure with the debug-sanitize preset")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

include(cmake/WtsArch.cmake)

set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
include(cmake/WtsDependencies.cmake)

# Every target finds headers as "geometry/mesh.h" etc. from the repository root.
add_library(wts_warnings INTERFACE)
target_compile_options(wts_warnings INTERFACE -Wall -Wextra -Wno-unused-parameter)

# One library per folder; each depends only on the folders listed before it (docs/architecture.md).
add_subdirectory(core)
add_subdirectory(geometry)
add_subdirectory(perception)
add_subdirectory(robot)
add_subdirectory(planning)
add_subdirectory(learning)
add_subdirectory(optimize)
add_subdirectory(sim)
add_subdirectory(methods)
add_subdirectory(experiments)

if(WTS_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(WTS_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(WTS_FUZZ)
  add_subdirectory(fuzz)
endif()
