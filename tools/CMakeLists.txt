# Tools: the sensor simulator, training, the demo stream client, health probe, benches. Their
# include root is this directory ("sim/...", "bench/..."); they may use the service's libraries,
# never the other way round.
add_library(pointcull_sim STATIC
  sim/synthetic_scene.cc
  sim/scene.cc
  sim/renderer.cc
  sim/trajectory.cc
  sim/simulation.cc
  sim/ground_truth.cc
  sim/png_writer.cc
)
add_library(pointcull::sim ALIAS pointcull_sim)
target_include_directories(pointcull_sim PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull_sim PUBLIC pointcull::client_sdk pointcull::pcd PRIVATE ZLIB::ZLIB pointcull_warnings)

add_executable(pointcull-sim sim/sim_main.cc)
target_link_libraries(pointcull-sim PRIVATE pointcull::flags pointcull::sim pointcull_warnings)
install(TARGETS pointcull-sim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)

# Trains the classifier from simulator views (or files); the server loads its model files.
add_executable(pointcull-train train/train_main.cc train/clutter_scenes.cc)
target_link_libraries(pointcull-train PRIVATE pointcull::flags pointcull::service_core pointcull::sim pointcull_warnings)
install(TARGETS pointcull-train RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)

add_executable(pointcull-stream stream_client/stream_client_main.cc)
target_link_libraries(pointcull-stream PRIVATE pointcull::flags pointcull::sim pointcull::proto pointcull_warnings)

add_library(pointcull_health_check STATIC health/health_check.cc)
target_include_directories(pointcull_health_check PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull_health_check PUBLIC gRPC::grpc++ PRIVATE pointcull_internal pointcull_warnings)
add_executable(pointcull-health health/health_main.cc)
target_link_libraries(pointcull-health PRIVATE pointcull::flags pointcull_health_check pointcull_warnings)
install(TARGETS pointcull-health RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)

# Stock-PCL yardsticks for benchmarks and parity tests (PCL stays inside the .cc files).
add_library(pointcull_pcl_reference STATIC reference/pcl_reference.cc reference/pcl_segmentation_reference.cc)
target_include_directories(pointcull_pcl_reference PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_include_directories(pointcull_pcl_reference SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
target_compile_definitions(pointcull_pcl_reference PUBLIC ${PCL_DEFINITIONS})
target_link_libraries(pointcull_pcl_reference PUBLIC pointcull::client_sdk pointcull::pcd ${PCL_LIBRARIES}
  PRIVATE pointcull_warnings)

add_executable(pointcull-filter-bench bench/filter_bench_main.cc)
target_link_libraries(pointcull-filter-bench PRIVATE pointcull::flags pointcull_pcl_reference pointcull_warnings)

# Two builds of the robot's filter timed call by call in one process (a shared host's drift
# swamps a few per cent between runs). Links no libpointcull_cull: it loads both builds itself.
add_executable(pointcull-filter-ab bench/filter_ab_main.cc)
target_include_directories(pointcull-filter-ab PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull-filter-ab PRIVATE pointcull::flags pointcull::pcd ${CMAKE_DL_LIBS} pointcull_warnings)

add_executable(pointcull-sim-bench bench/sim_bench_main.cc)
target_link_libraries(pointcull-sim-bench PRIVATE pointcull::flags pointcull::sim pointcull_warnings)

add_executable(pointcull-vision-bench bench/vision_bench_main.cc bench/mosd_scenes.cc bench/segmentation_cv.cc)
target_link_libraries(pointcull-vision-bench PRIVATE pointcull::flags pointcull::service_core pointcull_default_model
  pointcull_pcl_reference pointcull_warnings)

add_executable(pointcull-helper-bench bench/helper_bench_main.cc)
target_include_directories(pointcull-helper-bench PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull-helper-bench PRIVATE pointcull::flags pointcull::decode pointcull_warnings)

add_executable(pointcull-session-bench bench/session_bench_main.cc)
target_link_libraries(pointcull-session-bench PRIVATE pointcull::flags pointcull::service_grpc pointcull::sim pointcull_warnings)

# The paper's Table I through the real stack (README's main job).
add_library(pointcull_paper_bench STATIC
  paper_bench/policies.cc
  paper_bench/policy_run.cc
  paper_bench/frame_truth.cc
  paper_bench/table_report.cc
)
target_include_directories(pointcull_paper_bench PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
target_link_libraries(pointcull_paper_bench PUBLIC pointcull::sim pointcull::client_sdk PRIVATE pointcull_warnings)
add_executable(pointcull-bench paper_bench/paper_bench_main.cc)
target_link_libraries(pointcull-bench PRIVATE pointcull::flags pointcull_paper_bench pointcull::service_grpc pointcull_warnings)
install(TARGETS pointcull-bench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)

add_executable(pointcull-load load/load_main.cc)
target_link_libraries(pointcull-load PRIVATE pointcull::flags pointcull::sim pointcull::proto pointcull_internal gRPC::grpc++ pointcull_warnings)
install(TARGETS pointcull-load RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT server)
