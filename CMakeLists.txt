cmake_minimum_required(VERSION 3.25)
# C is enabled only because PCL 1.13 finds VTK, which finds MPI::MPI_C.
project(PointCull VERSION 0.2.0 LANGUAGES C CXX)

# Version policy (README.md, "Versions"): below 1.0 a minor release may break the wire or the
# libraries' ABI, so the shared libraries' soname carries the minor (libpointcull_wire.so.0.2)
# and an installed SDK is found only by programs built for the same minor; from 1.0 on, the
# major alone.
if(PROJECT_VERSION_MAJOR EQUAL 0)
  set(POINTCULL_SOVERSION "0.${PROJECT_VERSION_MINOR}")
  set(POINTCULL_PACKAGE_COMPATIBILITY SameMinorVersion)
else()
  set(POINTCULL_SOVERSION "${PROJECT_VERSION_MAJOR}")
  set(POINTCULL_PACKAGE_COMPATIBILITY SameMajorVersion)
endif()

# Release unless told otherwise: the performance targets are Release numbers.
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# No fused multiply-add unless the source asks for it: GCC contracts a*b+c into one FMA on arm64
# but cannot on baseline x86-64, so the same frame could voxelize, fit its plane and encode
# differently on a robot and on the server. Payloads must be byte-identical across the two.
add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-ffp-contract=off>)
list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")

option(POINTCULL_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(POINTCULL_BUILD_TESTS "Build the test suite" ON)
# The lean robot SDK: -DPOINTCULL_BUILD_SERVER=OFF -DPOINTCULL_WITH_PCL=OFF builds only what a
# robot links (wire + cull + session), with neither PCL nor VTK; -DPOINTCULL_WITH_DRACO=OFF drops
# Draco too. The server, its tools and the test suite need the full build.
option(POINTCULL_BUILD_SERVER "Build the server, its tools and the test suite (needs PCL)" ON)
option(POINTCULL_WITH_PCL "SDK: the PCL octree codec and the opt-in PCD library (pointcull::pcd)" ON)
option(POINTCULL_WITH_DRACO "SDK: the Draco codec" ON)
option(POINTCULL_WITH_SESSION "SDK: the gRPC session (libpointcull_session; needs gRPC and protobuf)" ON)
if(POINTCULL_BUILD_SERVER AND NOT (POINTCULL_WITH_PCL AND POINTCULL_WITH_DRACO AND POINTCULL_WITH_SESSION))
  message(FATAL_ERROR "the server needs PCL and Draco: with POINTCULL_WITH_PCL=OFF or POINTCULL_WITH_DRACO=OFF "
                      "also set POINTCULL_BUILD_SERVER=OFF (the lean robot SDK)")
endif()
option(POINTCULL_FUZZ "Build only the SDK and its libFuzzer targets, with ASan and UBSan (clang)" OFF)
set(POINTCULL_FUZZ_SANITIZERS "address,undefined" CACHE STRING
    "Sanitizers of the fuzz build; \"undefined\" alone for long runs of the helper-contained decoders")
# POINTCULL_SANITIZE: OFF, "address" (AddressSanitizer + UBSan; ON means the same, as it did when
# this was a boolean) or "thread" (ThreadSanitizer). scripts/test-sanitized.sh builds and runs both.
set(POINTCULL_SANITIZE OFF CACHE STRING
    "Build everything with a sanitizer: OFF, address (ASan+UBSan, also ON) or thread (TSan)")
set_property(CACHE POINTCULL_SANITIZE PROPERTY STRINGS OFF address thread)
string(TOLOWER "${POINTCULL_SANITIZE}" _pointcull_sanitize)
if(_pointcull_sanitize MATCHES "^(on|address)$")
  set(POINTCULL_SANITIZER address)
elseif(_pointcull_sanitize STREQUAL "thread")
  set(POINTCULL_SANITIZER thread)
elseif(_pointcull_sanitize MATCHES "^(off|)$")
  set(POINTCULL_SANITIZER "")
else()
  message(FATAL_ERROR "POINTCULL_SANITIZE=${POINTCULL_SANITIZE}: expected OFF, address (or ON) or thread")
endif()
set(POINTCULL_DATA_DIR "${CMAKE_CURRENT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real test data (PCL frames, mOSD scenes); POINTCULL_DATA_DIR in the environment overrides it at run time")

# Debian's Python for the bindings (python3-numpy and python3-pytest are installed for it), not one
# earlier on PATH (pyenv and the like), unless the caller names one.
if(NOT DEFINED Python_EXECUTABLE AND NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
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

if(POINTCULL_SANITIZER STREQUAL "address")
  # Our code is instrumented; the Debian libraries (PCL, gRPC, Draco) are not, so ASan sees our
  # accesses into their memory but not their own bugs.
  set(POINTCULL_SANITIZE_FLAGS -fsanitize=address,undefined)
  add_compile_options(${POINTCULL_SANITIZE_FLAGS} -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  add_link_options(${POINTCULL_SANITIZE_FLAGS})
  # Under ASan Eigen stops trusting glibc's 16-byte malloc alignment and frees with its own
  # header; PCL's uninstrumented code allocates without one. Keep both sides on glibc's rule.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
elseif(POINTCULL_SANITIZER STREQUAL "thread")
  # Our code is instrumented; the Debian libraries (gRPC, absl, protobuf, PCL, Draco, libgomp) are
  # not: TSan sees neither their memory accesses nor the synchronisation inside them (absl::Mutex,
  # gRPC's atomics), only what goes through pthread and the interceptors. tests/sanitizer/tsan.supp
  # names the reports that lie inside them or inside the code their headers compile into ours.
  set(POINTCULL_SANITIZE_FLAGS -fsanitize=thread)
  add_compile_options(${POINTCULL_SANITIZE_FLAGS} -fno-omit-frame-pointer)
  add_link_options(${POINTCULL_SANITIZE_FLAGS})
else()
  set(POINTCULL_SANITIZE_FLAGS "")
endif()

if(POINTCULL_WITH_SESSION)
  add_subdirectory(protos)
endif()
add_subdirectory(client_sdk)
if(NOT POINTCULL_BUILD_SERVER)
  message(STATUS "PointCull: the robot SDK alone (POINTCULL_BUILD_SERVER=OFF): no server or tools")
  if(POINTCULL_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests/sdk)  # the SDK's own unit tests, which need nothing of the server
  endif()
  return()
endif()
add_subdirectory(service)
add_subdirectory(tools)  # the simulator is also what pointcull-train renders training views with
if(POINTCULL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
