# The cloud service: the decode sandbox, a pure-C++ core, the gRPC front end, metrics, and the
# server executable. Their include root is this directory ("core/...", "decode/...", "grpc/...",
# "metrics/..."): the project root is no include path, so nothing here can include tools/ or
# the SDK's sources.

# Every program's flag parser: the SDK's Status and the standard library, nothing heavier, so the
# smallest tool can link it.
add_library(pointcull_flags STATIC flags/flag_table.cc)
add_library(pointcull::flags ALIAS pointcull_flags)
target_include_directories(pointcull_flags PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull_flags PUBLIC pointcull::wire PRIVATE pointcull_warnings)

# Draco and PCL octree decoders in helper processes (server only: robots never link it).
add_library(pointcull_decode STATIC
  decode/decoder_helper_main.cc
  decode/decoder_launcher.cc
  decode/decoder_process.cc
  decode/contained_decode.cc
  decode/decode_sandbox.cc
)
add_library(pointcull::decode ALIAS pointcull_decode)
target_include_directories(pointcull_decode PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull_decode PUBLIC pointcull::wire PRIVATE pointcull_warnings)

add_library(pointcull_service_core STATIC
  core/worker_pool.cc
  core/frame_processor.cc
  core/spd_log.cc
  core/covariance_descriptor.cc
  core/voxel_neighbourhood.cc
  core/surface_patches.cc
  core/convexity_segmenter.cc
  core/occlusion_gaps.cc
  core/rim_merge.cc
  core/base_band_merge.cc
  core/normals.cc
  core/svm_classifier.cc
  core/model_store.cc
  core/svm_training.cc
  core/tracker.cc
  core/threshold_controller.cc
  core/frame_pipeline.cc
  core/training_data.cc
  core/clutter_samples.cc
  logging/event_log.cc
  server_config.cc
)
add_library(pointcull::service_core ALIAS pointcull_service_core)
target_include_directories(pointcull_service_core PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull_service_core
  PUBLIC pointcull::wire pointcull::cull pointcull::decode pointcull_internal Threads::Threads Eigen3::Eigen
  PRIVATE pointcull_warnings pointcull::flags LibSVM::LibSVM OpenMP::OpenMP_CXX pointcull_default_model)

# The default model, embedded into the server (regenerate it with scripts/train-default-model.sh).
set(_default_model "${CMAKE_CURRENT_SOURCE_DIR}/models/default-sim6.model")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${_default_model}")
file(READ "${_default_model}" POINTCULL_DEFAULT_MODEL_TEXT)
configure_file(models/default_model.cc.in "${CMAKE_CURRENT_BINARY_DIR}/default_model.cc" @ONLY)
add_library(pointcull_default_model STATIC "${CMAKE_CURRENT_BINARY_DIR}/default_model.cc")
target_include_directories(pointcull_default_model PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")

add_library(pointcull_service_grpc STATIC
  grpc/status_mapping.cc
  grpc/protocol_rules.cc
  grpc/stream_reactor.cc
  grpc/session_registry.cc
  grpc/robot_auth.cc
  grpc/grpc_server.cc
  grpc/reflection_v1.cc
)
add_library(pointcull::service_grpc ALIAS pointcull_service_grpc)
target_link_libraries(pointcull_service_grpc
  PUBLIC pointcull::service_core pointcull::service_metrics pointcull::proto pointcull_reflection_proto
    gRPC::grpc++ absl::status absl::statusor
  PRIVATE pointcull_warnings gRPC::grpc++_reflection pointcull_default_model OpenSSL::Crypto)

add_library(pointcull_service_metrics STATIC metrics/metrics_endpoint.cc metrics/server_metrics.cc)
add_library(pointcull::service_metrics ALIAS pointcull_service_metrics)
target_link_libraries(pointcull_service_metrics
  PUBLIC pointcull::service_core prometheus-cpp::core
  PRIVATE pointcull_warnings prometheus-cpp::pull)

if(POINTCULL_FUZZ)
  # The numeric kernels that valid frames run through keep their edge counters but not libFuzzer's
  # comparison tracing: fuzz_stream spent 52 % of its time in __sanitizer_cov_trace_cmp8 of Eigen's
  # 3x3 loops (normals, descriptors), operands that do not depend on the protocol's bytes. The
  # sanitizers still check them.
  set_source_files_properties(core/normals.cc core/covariance_descriptor.cc core/spd_log.cc
    core/voxel_neighbourhood.cc core/svm_classifier.cc
    PROPERTIES COMPILE_OPTIONS -fno-sanitize-coverage=trace-cmp)
  return()  # the fuzz build needs the libraries only
endif()

add_executable(pointcull-server main.cc)
target_link_libraries(pointcull-server PRIVATE pointcull::service_grpc pointcull::service_metrics
  pointcull_warnings)
install(TARGETS pointcull-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)

# Install component "server": the server's programs and the shared libraries they load (the
# SDK's libraries without their headers: a server image needs no robot development files).
install(TARGETS pointcull_proto pointcull_wire pointcull_cull pointcull_session pointcull_pcd
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT server)
