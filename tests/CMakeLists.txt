# ctest + GoogleTest. Real-data tests find ../shared/data (or $POINTCULL_DATA_DIR) and skip loudly
# without it; POINTCULL_REQUIRE_DATA=1 turns a skip into a failure.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(pointcull_test_support STATIC support/test_data.cc support/test_server.cc)
target_include_directories(pointcull_test_support PUBLIC "${PROJECT_SOURCE_DIR}")
target_compile_definitions(pointcull_test_support PRIVATE
  POINTCULL_CONFIGURED_DATA_DIR="${POINTCULL_DATA_DIR}")
target_link_libraries(pointcull_test_support PUBLIC GTest::gtest pointcull::service_grpc)

add_executable(pointcull_unit_tests
  unit/payload_header_test.cc
  unit/codec_test.cc
  unit/server_config_test.cc
  unit/protocol_rules_test.cc
  unit/worker_pool_test.cc
)
target_link_libraries(pointcull_unit_tests PRIVATE pointcull_test_support GTest::gtest_main
  pointcull_warnings)
gtest_discover_tests(pointcull_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

add_executable(pointcull_integration_tests
  integration/stream_service_test.cc
  integration/server_process_test.cc
)
target_link_libraries(pointcull_integration_tests PRIVATE pointcull_test_support pointcull::sim
  pointcull_health_check
  GTest::gtest_main pointcull_warnings)
target_compile_definitions(pointcull_integration_tests PRIVATE
  POINTCULL_SERVER_BINARY="$<TARGET_FILE:pointcull-server>"
  POINTCULL_HEALTH_BINARY="$<TARGET_FILE:pointcull-health>")
add_dependencies(pointcull_integration_tests pointcull-server pointcull-health)

gtest_discover_tests(pointcull_integration_tests DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS integration TIMEOUT 300)
