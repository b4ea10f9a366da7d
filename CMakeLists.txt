cmake_minimum_required(VERSION 3.25)
# C is enabled only because PCL 1.13 finds VTK, which finds MPI::MPI_C.
project(PointCull VERSION 0.1.0 LANGUAGES C CXX)

# Release unless told otherwise: the performance targets are Release numbers.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(POINTCULL_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(POINTCULL_BUILD_TESTS "Build the test suite" ON)
option(POINTCULL_FUZZ "Build only the SDK and its libFuzzer targets, with ASan and UBSan (clang)" OFF)
set(POINTCULL_FUZZ_SANITIZERS "address,undefined" CACHE STRING
    "Sanitizers of the fuzz build; \"undefined\" alone for long runs of the helper-contained decoders")
option(POINTCULL_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test-sanitized.sh)" OFF)
set(POINTCULL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real test data (PCL frames, mOSD scenes); POINTCULL_DATA_DIR in the environment overrides it at run time")

include(PointCullCompilerSettings)
include(PointCullDependencies)
include(GNUInstallDirs)
# Installed programs find the project's shared libraries relative to themselves.
set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")

if(POINTCULL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "POINTCULL_FUZZ needs clang (libFuzzer): CC=clang CXX=clang++")
  endif()
  # Everything in this build is instrumented: the decoders' own code is what is fuzzed.
  add_compile_options(-fsanitize=fuzzer-no-link,${POINTCULL_FUZZ_SANITIZERS} -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=${POINTCULL_FUZZ_SANITIZERS})
  add_subdirectory(protos)
  add_subdirectory(client_sdk)
  add_subdirectory(service)  # its libraries: the stream handler has a target too
  add_subdirectory(tests/fuzz)
  return()
endif()

if(POINTCULL_SANITIZE)
  # Our code is instrumented; the Debian libraries (PCL, gRPC, Draco) are not, so ASan sees our
  # accesses into their memory but not their own bugs.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan Eigen stops trusting glibc's 16-byte malloc alignment and frees with its own
  # header; PCL's uninstrumented code allocates without one. Keep both sides on glibc's rule.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

add_subdirectory(protos)
add_subdirectory(client_sdk)
add_subdirectory(service)
add_subdirectory(tools)  # the simulator is also what pointcull-train renders training views with
if(POINTCULL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
