# ctest + GoogleTest. Real-data tests find ../shared/data (or $POINTCULL_DATA_DIR) and skip loudly
# without it; POINTCULL_REQUIRE_DATA=1 turns a skip into a failure.
find_package(GTest REQUIRED)
include(GoogleTest)

# Under TSan a test binary's exit (also --gtest_list_tests) fails on Debian libraries' reports
# unless tests/sanitizer/tsan.supp is in TSAN_OPTIONS, which scripts/test-sanitized.sh sets for
# ctest, not for the build: so the TSan build lists its tests when ctest runs, not after linking.
if(POINTCULL_SANITIZER STREQUAL "thread")
  set(_discovery_mode PRE_TEST)
else()
  set(_discovery_mode POST_BUILD)
endif()

add_library(pointcull_test_support STATIC support/test_data.cc support/test_server.cc
  support/child_process.cc support/http_client.cc support/tcp_proxy.cc support/nginx_balancer.cc
  support/json_reader.cc)
target_include_directories(pointcull_test_support PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_compile_definitions(pointcull_test_support PRIVATE
  POINTCULL_CONFIGURED_DATA_DIR="${POINTCULL_DATA_DIR}" POINTCULL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(pointcull_test_support PUBLIC GTest::gtest pointcull::service_grpc pointcull::client_sdk
  pointcull::pcd)

add_executable(pointcull_unit_tests
  support/test_main.cc
  unit/payload_header_test.cc
  unit/codec_test.cc
  unit/draco_wire_test.cc
  unit/invalid_pixels_test.cc
  unit/wire_vectors_test.cc
  unit/decoder_helper_test.cc
  unit/server_config_test.cc
  unit/flag_table_test.cc
  unit/protocol_rules_test.cc
  unit/worker_pool_test.cc
  unit/scene_entropy_test.cc
  unit/entropy_parity_test.cc
  unit/cull_policy_test.cc
  unit/frame_filter_test.cc
  unit/provisional_voxels_test.cc
  unit/culler_test.cc
  unit/object_guard_test.cc
  unit/voxel_codec_test.cc
  unit/simulator_test.cc
  unit/png_writer_test.cc
  unit/descriptor_test.cc
  unit/tracking_test.cc
  unit/session_pipeline_test.cc
  unit/voxel_neighbourhood_test.cc
  unit/arrival_bounds_test.cc
  unit/event_log_test.cc
  unit/json_reader_test.cc
  unit/trace_context_test.cc
  unit/model_store_test.cc
  unit/rim_merge_test.cc
  unit/base_band_merge_test.cc
  unit/leftover_plane_test.cc
  unit/convexity_segmenter_test.cc
  unit/unknown_label_test.cc
  unit/model_test.cc
  unit/frame_truth_test.cc
  unit/pointcloud2_adapter_test.cc
  unit/pointcloud2_ros1_test.cc
)
target_link_libraries(pointcull_unit_tests PRIVATE pointcull_test_support pointcull_pcl_reference
  pointcull_paper_bench
  pointcull::sim pointcull::flags pointcull_default_model LibSVM::LibSVM
  GTest::gtest pointcull_warnings)
# The session's wire conversions are internal (hidden in libpointcull_session): its unit
# test compiles the one source it checks.
target_sources(pointcull_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/client_sdk/session/wire_conversions.cc"
  "${PROJECT_SOURCE_DIR}/tools/train/clutter_scenes.cc")
target_include_directories(pointcull_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/client_sdk/session")
# Likewise the binning's provisional-voxel merge (hidden in libpointcull_cull).
target_sources(pointcull_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/client_sdk/cull/provisional_voxels.cc")
target_include_directories(pointcull_unit_tests PRIVATE "${PROJECT_SOURCE_DIR}/client_sdk/cull")
target_link_libraries(pointcull_unit_tests PRIVATE pointcull::proto ZLIB::ZLIB draco::draco)
# docs/wire-format.md's conformance vectors, read from the source tree; their generator is built so
# it keeps compiling (`build/tests/pointcull_make_vectors tests/vectors` rewrites them).
add_executable(pointcull_make_vectors vectors/make_vectors.cc)
target_link_libraries(pointcull_make_vectors PRIVATE pointcull::wire draco::draco pointcull_warnings)
set_source_files_properties(unit/wire_vectors_test.cc PROPERTIES
  COMPILE_DEFINITIONS "POINTCULL_VECTORS_DIR=\"${CMAKE_CURRENT_SOURCE_DIR}/vectors\"")
# The PointCloud2 adapter against Debian's real ROS 1 message type (libsensor-msgs-dev, headers only;
# install-deps.sh installs it). Without it that one test says it is skipped.
find_path(POINTCULL_ROS1_MSGS_INCLUDE sensor_msgs/PointCloud2.h)
if(POINTCULL_ROS1_MSGS_INCLUDE)
  set_source_files_properties(unit/pointcloud2_ros1_test.cc PROPERTIES COMPILE_DEFINITIONS POINTCULL_HAVE_ROS1_MSGS=1)
else()
  message(WARNING "sensor_msgs/PointCloud2.h not found (libsensor-msgs-dev): the ROS 1 message test is skipped")
endif()
# As a ROS 1 node includes the adapter: C++17 (the later -std wins over the target's C++20).
set_source_files_properties(unit/pointcloud2_ros1_test.cc PROPERTIES COMPILE_OPTIONS "-std=c++17")
gtest_discover_tests(pointcull_unit_tests DISCOVERY_TIMEOUT 60 DISCOVERY_MODE ${_discovery_mode} PROPERTIES LABELS unit)

add_executable(pointcull_integration_tests
  support/test_main.cc
  integration/stream_service_test.cc
  integration/reflection_test.cc
  integration/server_process_test.cc
  integration/filter_quality_test.cc
  integration/vision_stream_test.cc
  integration/session_test.cc
  integration/metrics_test.cc
  integration/paper_bench_test.cc
  integration/prometheus_test.cc
  integration/scale_test.cc
  integration/deploy_config_test.cc
  integration/tls_test.cc
  integration/auth_test.cc
  integration/fault_test.cc
  integration/drain_race_test.cc
  integration/model_reload_test.cc
  integration/overload_test.cc
  integration/balancer_scaling_test.cc
  integration/event_log_test.cc
)
target_link_libraries(pointcull_integration_tests PRIVATE pointcull_test_support pointcull::sim
  pointcull_paper_bench
  pointcull_health_check pointcull_default_model pointcull::service_metrics
  GTest::gtest pointcull_warnings)
target_compile_definitions(pointcull_integration_tests PRIVATE
  POINTCULL_SERVER_BINARY="$<TARGET_FILE:pointcull-server>"
  POINTCULL_HEALTH_BINARY="$<TARGET_FILE:pointcull-health>"
  POINTCULL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(pointcull_integration_tests pointcull-server pointcull-health)

gtest_discover_tests(pointcull_integration_tests DISCOVERY_TIMEOUT 60 DISCOVERY_MODE ${_discovery_mode}
  PROPERTIES LABELS integration TIMEOUT 300)
if(POINTCULL_SANITIZER STREQUAL "thread")
  # protobuf 3.21's map_field.h gives MapFieldBase two extra members when __SANITIZE_THREAD__ is
  # defined: code built with -fsanitize=thread and Debian's libprotobuf then disagree on the layout
  # of every map field, and reading a google.protobuf.Struct that libprotobuf's JSON parser filled
  # crashed (SEGV in Map::find). This test reads Prometheus' JSON that way; it stays instrumented.
  set_source_files_properties(integration/prometheus_test.cc PROPERTIES COMPILE_OPTIONS -U__SANITIZE_THREAD__)
endif()

# A sanitized server is ~10x slower: its soak offers a fifth of the load.
if(POINTCULL_SANITIZER)
  set(_soak_fps 1)
else()
  set(_soak_fps 5)
endif()
list(JOIN POINTCULL_SANITIZE_FLAGS " " _sanitize_flags)

# The example robot program builds against the installed SDK (find_package(PointCull)).
# It streams a synthetic frame the simulator writes, so it needs no outside data.
add_executable(pointcull_write_test_frame support/write_test_frame_main.cc)
target_link_libraries(pointcull_write_test_frame PRIVATE pointcull::sim pointcull_warnings)
add_test(NAME SdkInstallTest.ExampleBuildsAgainstTheInstalledSdk
  COMMAND bash -c "$<TARGET_FILE:pointcull_write_test_frame> $<TARGET_FILE_DIR:pointcull_write_test_frame>/sdk_example_frame.pcd && ${CMAKE_CURRENT_SOURCE_DIR}/integration/sdk_install_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} $<TARGET_FILE_DIR:pointcull_write_test_frame>/sdk_example_frame.pcd '${_sanitize_flags}'")
set_tests_properties(SdkInstallTest.ExampleBuildsAgainstTheInstalledSdk PROPERTIES
  LABELS integration TIMEOUT 300
  PASS_REGULAR_EXPRESSION "captured 2, sent 1, culled 1.*captured 3, acknowledged 3, lost 0")

# The robot SDK apart from the server: what each install component holds, which libraries and
# symbols the SDK's have, and which way the includes point.
add_test(NAME SdkBoundaryTest.TheSdkInstallsNoServerPartAndServiceNeverIncludesTools
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/sdk_boundary_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(SdkBoundaryTest.TheSdkInstallsNoServerPartAndServiceNeverIncludesTools PROPERTIES
  LABELS integration TIMEOUT 120 PASS_REGULAR_EXPRESSION "sdk boundary: clean")

# The lean robot SDK beside the main build: no PCL, no VTK in any installed library, and a robot
# program built against it works (tests/integration/lean_sdk_test.sh; a build of its own, ~30 s with
# ccache warm, run alone so its compiler does not starve the timing-sensitive tests).
add_test(NAME LeanSdkTest.BuildsWithoutPclAndARobotProgramRunsOnIt
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/lean_sdk_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(LeanSdkTest.BuildsWithoutPclAndARobotProgramRunsOnIt PROPERTIES
  LABELS integration TIMEOUT 900 RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "lean sdk: clean")

# The Python module (client_sdk/python) with Debian's pytest: against the C++ SDK's payloads and a
# real server on loopback.
# (Not under a sanitizer: an instrumented module cannot be loaded into Debian's uninstrumented python3.)
add_executable(pointcull_payload_parity support/payload_parity_main.cc)
target_link_libraries(pointcull_payload_parity PRIVATE pointcull::client_sdk pointcull_warnings)
if(TARGET pointcull_python AND NOT POINTCULL_SANITIZER)
  add_test(NAME PythonSdkTest.PytestOnTheModule
    COMMAND /usr/bin/env PYTHONPATH=${POINTCULL_PYTHON_MODULE_DIR} POINTCULL_SERVER=$<TARGET_FILE:pointcull-server>
            POINTCULL_PARITY=$<TARGET_FILE:pointcull_payload_parity>
            ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  # Run alone: two of its tests time a second thread's wake-up against a call.
set_tests_properties(PythonSdkTest.PytestOnTheModule PROPERTIES LABELS integration TIMEOUT 300 RUN_SERIAL TRUE
    PASS_REGULAR_EXPRESSION "[0-9]+ passed" FAIL_REGULAR_EXPRESSION "[0-9]+ (failed|errors?|skipped)")
elseif(NOT POINTCULL_SANITIZER)
  message(WARNING "no Python module (pybind11-dev missing): the Python tests are not run")
endif()

# The integrator examples (examples/): a Python client (Debian's python3-grpcio, stubs from
# Debian's protoc) and a Node client (@grpc/grpc-js, draco3d from npm) stream RAW and Draco frames
# to a real server and read every result.
add_test(NAME ExamplesTest.PythonAndNodeClientsStreamRawAndDracoFrames
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/examples_test.sh $<TARGET_FILE:pointcull-server>
          ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/examples-cache)
set_tests_properties(ExamplesTest.PythonAndNodeClientsStreamRawAndDracoFrames PROPERTIES
  LABELS integration TIMEOUT 600 PASS_REGULAR_EXPRESSION "examples: clean")

# The SDK cross-built for arm64 (session and Draco included), its unit tests under qemu-aarch64,
# its session against this machine's server, payloads compared with x86-64's
# (tests/integration/cross_arm64_test.sh; a build of its own, ~1-2 min, run alone like the lean one).
add_test(NAME CrossArm64Test.SdkUnitTestsUnderQemuSessionToX86ServerAndPayloadsIdentical
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/cross_arm64_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR}
          $<TARGET_FILE:pointcull_payload_parity> $<TARGET_FILE:pointcull-server>)
set_tests_properties(CrossArm64Test.SdkUnitTestsUnderQemuSessionToX86ServerAndPayloadsIdentical PROPERTIES
  LABELS integration TIMEOUT 900 RUN_SERIAL TRUE PASS_REGULAR_EXPRESSION "arm64 sdk: clean")

# The soak run, short: 20 robots (a connection each) at 5 frames/s for 30 s against a real server
# process; no error, every frame answered, RSS and descriptors flat after warm-up. The 10-minute
# run is `scripts/soak.sh 600`.
add_test(NAME SoakTest.TwentySessionsThirtySeconds
  COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/soak.sh 30 20)
set_tests_properties(SoakTest.TwentySessionsThirtySeconds PROPERTIES
  LABELS integration TIMEOUT 120 RUN_SERIAL TRUE
  ENVIRONMENT "POINTCULL_BUILD_DIR=${PROJECT_BINARY_DIR};SOAK_INTERVAL=3;SOAK_FPS=${_soak_fps}"
  PASS_REGULAR_EXPRESSION "soak: clean")

# The call-by-call A/B of two filter builds (tools/bench/filter_ab_main.cc), this build against a
# copy of itself on the real frames: both load apart, outputs identical; a missing library refused.
add_test(NAME FilterAbToolTest.TwoCopiesOfOneBuildLoadApartAndAgree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/integration/filter_ab_test.sh $<TARGET_FILE:pointcull-filter-ab>
          $<TARGET_FILE_DIR:pointcull_cull> ${POINTCULL_DATA_DIR})
set_tests_properties(FilterAbToolTest.TwoCopiesOfOneBuildLoadApartAndAgree PROPERTIES
  LABELS integration TIMEOUT 120 PASS_REGULAR_EXPRESSION "filter ab: clean" SKIP_REGULAR_EXPRESSION "SKIPPED:")

# A real tool on the flag table: a malformed number is refused with exit status 2 and a message
# naming the flag (atoi read "abc" as 0 and rendered the default lap), and --help exits 0 with
# the generated list. The exit status is echoed so the expression checks it too; a '.' stands for
# the message's ';', which would split the expression into alternatives that each pass alone.
add_test(NAME FlagTableToolTest.SimRefusesMalformedFrames
  COMMAND bash -c "$<TARGET_FILE:pointcull-sim> --set A --out '${CMAKE_CURRENT_BINARY_DIR}/flag_tool_test_out' --frames abc 2>&1; echo \"exit=$?\"")
set_tests_properties(FlagTableToolTest.SimRefusesMalformedFrames PROPERTIES
  LABELS unit TIMEOUT 60
  PASS_REGULAR_EXPRESSION "pointcull-sim: --frames: 'abc' is not a number. expected a whole number in \\[1, 10000\\]\nrun 'pointcull-sim --help' for the flags\nexit=2\n")
add_test(NAME FlagTableToolTest.SimHelpListsItsFlags
  COMMAND bash -c "$<TARGET_FILE:pointcull-sim> --help 2>&1; echo \"exit=$?\"")
set_tests_properties(FlagTableToolTest.SimHelpListsItsFlags PROPERTIES
  LABELS unit TIMEOUT 60
  PASS_REGULAR_EXPRESSION "--set NAME.*--out DIR.*--frames N.*--laps L.*--seed S.*--png FILE.*--no-noise.*--help, -h.*\nexit=0\n")
