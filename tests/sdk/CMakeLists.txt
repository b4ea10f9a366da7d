# The SDK's own unit tests, which need nothing of the server, for the SDK-only builds (the lean one,
# the arm64 cross build run under qemu). GoogleTest is built from Debian's sources
# (/usr/src/googletest, libgtest-dev), so a cross build gets it for its target too.
if(NOT EXISTS /usr/src/googletest/CMakeLists.txt)
  message(FATAL_ERROR "/usr/src/googletest not found: install libgtest-dev")
endif()
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
add_subdirectory(/usr/src/googletest "${CMAKE_BINARY_DIR}/googletest" EXCLUDE_FROM_ALL)
target_compile_options(gtest PRIVATE -w)  # its own warnings (GCC 12 -Wrestrict in gtest.cc) are not ours

add_executable(pointcull_sdk_unit_tests
  ../unit/cull_policy_test.cc
  ../unit/culler_test.cc
  ../unit/frame_filter_test.cc
  ../unit/provisional_voxels_test.cc
  ../unit/object_guard_test.cc
  ../unit/payload_header_test.cc
  ../unit/scene_entropy_test.cc
)
target_link_libraries(pointcull_sdk_unit_tests PRIVATE pointcull::wire pointcull::cull gtest_main pointcull_warnings)
# The binning's provisional-voxel merge is internal (hidden in libpointcull_cull): compiled in.
target_sources(pointcull_sdk_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/client_sdk/cull/provisional_voxels.cc")
target_include_directories(pointcull_sdk_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/client_sdk/cull"
  "${PROJECT_SOURCE_DIR}/client_sdk/internal")
# A cross build runs it through CMAKE_CROSSCOMPILING_EMULATOR (qemu), which CMake puts in front.
add_test(NAME SdkUnitTests COMMAND pointcull_sdk_unit_tests)

add_executable(pointcull_payload_parity ../support/payload_parity_main.cc)
target_link_libraries(pointcull_payload_parity PRIVATE pointcull::wire pointcull::cull pointcull_warnings)

# The session against a real server: the arm64 build runs it under qemu against this machine's
# x86-64 server (tests/integration/cross_arm64_test.sh).
if(POINTCULL_WITH_SESSION)
  add_executable(pointcull_session_probe ../support/session_probe_main.cc)
  target_link_libraries(pointcull_session_probe PRIVATE pointcull::client_sdk pointcull_warnings)
endif()
