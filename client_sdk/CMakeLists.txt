# The robot-side SDK: one shared library so robots link it without PCL or Draco in their builds.
configure_file(include/pointcull/version.h.in
               "${CMAKE_CURRENT_BINARY_DIR}/include/pointcull/version.h" @ONLY)

add_library(pointcull_client_sdk SHARED
  src/status.cc
  src/point_cloud.cc
  src/payload_header.cc
  src/codec.cc
  src/raw_codec.cc
  src/draco_codec.cc
  src/rans_coder.cc
  src/voxel_codec.cc
  src/pcl_octree_codec.cc
  src/contained_decode.cc
  src/decoder_process.cc
  src/decoder_helper_main.cc
  src/decoder_launcher.cc
  src/pcd_io.cc
  src/scene_entropy.cc
  src/plane_fit.cc
  src/frame_filter.cc
  src/cull_policy.cc
  src/object_guard.cc
  src/culler.cc
  src/session.cc
  src/wire_errors.cc
)
add_library(pointcull::client_sdk ALIAS pointcull_client_sdk)
set_target_properties(pointcull_client_sdk PROPERTIES
  OUTPUT_NAME pointcull_client_sdk
  EXPORT_NAME client_sdk
  VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR}
  INSTALL_RPATH "$ORIGIN")  # finds libpointcull_proto beside it wherever the SDK is installed
target_include_directories(pointcull_client_sdk PUBLIC
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
  "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
target_compile_features(pointcull_client_sdk PUBLIC cxx_std_20)
target_link_libraries(pointcull_client_sdk
  PRIVATE pointcull_warnings pointcull::proto gRPC::grpc++ draco::draco ${PCL_LIBRARIES} Eigen3::Eigen
          OpenMP::OpenMP_CXX)
target_include_directories(pointcull_client_sdk SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(pointcull_client_sdk PRIVATE ${PCL_DEFINITIONS})

include(CMakePackageConfigHelpers)
install(TARGETS pointcull_client_sdk EXPORT PointCullTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/pointcull DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
  FILES_MATCHING PATTERN "*.h")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/pointcull/version.h"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pointcull)
install(EXPORT PointCullTargets NAMESPACE pointcull::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PointCull)
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/PointCullConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/PointCullConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PointCull)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/PointCullConfigVersion.cmake"
  COMPATIBILITY SameMajorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/PointCullConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/PointCullConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PointCull)
