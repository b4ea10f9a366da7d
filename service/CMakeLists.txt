# The cloud service: a pure-C++ core, the gRPC front end, metrics, and the server executable.
add_library(pointcull_service_core STATIC
  core/worker_pool.cc
  core/frame_processor.cc
  server_config.cc
)
add_library(pointcull::service_core ALIAS pointcull_service_core)
target_include_directories(pointcull_service_core PUBLIC "${PROJECT_SOURCE_DIR}")
target_link_libraries(pointcull_service_core
  PUBLIC pointcull::client_sdk Threads::Threads
  PRIVATE pointcull_warnings)

add_library(pointcull_service_grpc STATIC
  grpc/status_mapping.cc
  grpc/protocol_rules.cc
  grpc/stream_reactor.cc
  grpc/grpc_server.cc
)
add_library(pointcull::service_grpc ALIAS pointcull_service_grpc)
target_link_libraries(pointcull_service_grpc
  PUBLIC pointcull::service_core pointcull::proto gRPC::grpc++ absl::status absl::statusor
  PRIVATE pointcull_warnings gRPC::grpc++_reflection)

add_library(pointcull_service_metrics STATIC metrics/metrics_endpoint.cc)
add_library(pointcull::service_metrics ALIAS pointcull_service_metrics)
target_link_libraries(pointcull_service_metrics
  PUBLIC pointcull::service_core
  PRIVATE pointcull_warnings prometheus-cpp::core prometheus-cpp::pull)

add_executable(pointcull-server main.cc)
target_link_libraries(pointcull-server PRIVATE pointcull::service_grpc pointcull::service_metrics
  pointcull_warnings)
install(TARGETS pointcull-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
