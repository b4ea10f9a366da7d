# The robot-side SDK, one library per room, each shared and with hidden symbols (export.h):
#   pointcull_wire     payload header, CRC, every codec's encoder and in-process decoder
#                      (Draco, PCL common + octree; no gRPC, no process control)
#   pointcull_cull     filter, voxel binning, scene entropy, object guard, policy, culler
#   pointcull_session  the gRPC session (queue, reconnect, resume, callbacks)
#   pointcull_pcd      opt-in: PCD files through PCL's IO (libpcl_io, which brings VTK)
# pointcull::client_sdk is wire + cull + session: what a robot links. The server links the wire
# library and its own decode sandbox (service/decode), nothing else of this directory.
configure_file(include/pointcull/version.h.in
               "${CMAKE_CURRENT_BINARY_DIR}/include/pointcull/version.h" @ONLY)

# Header-only helpers shared by the SDK's sources and the server, never installed.
add_library(pointcull_internal INTERFACE)
target_include_directories(pointcull_internal INTERFACE "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/internal>")

# Properties every SDK library shares: hidden symbols, a soname, the public include root, and an
# RPATH that finds its siblings wherever the SDK is installed.
function(pointcull_sdk_library target export_name)
  add_library(pointcull::${export_name} ALIAS ${target})
  set_target_properties(${target} PROPERTIES
    EXPORT_NAME ${export_name}
    VERSION ${PROJECT_VERSION}
    SOVERSION ${POINTCULL_SOVERSION}
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON
    INSTALL_RPATH "$ORIGIN")
  target_include_directories(${target} PUBLIC
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/include>"
    "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
  target_compile_features(${target} PUBLIC cxx_std_20)
  target_link_libraries(${target} PRIVATE pointcull_warnings pointcull_internal)
  # A missing symbol shows at link time of the library, not in a robot's program (not in
  # sanitized builds: their runtimes are linked into the executables only).
  if(NOT POINTCULL_FUZZ AND NOT POINTCULL_SANITIZER)
    target_link_options(${target} PRIVATE "LINKER:--no-undefined")
  endif()
endfunction()

add_library(pointcull_wire SHARED
  wire/status.cc
  wire/point_cloud.cc
  wire/payload_header.cc
  wire/codec.cc
  wire/raw_codec.cc
  wire/rans_coder.cc
  wire/voxel_codec.cc
  wire/trace_context.cc
  wire/absent_codecs.cc  # the encoders and decoders of the codecs this build leaves out
)
pointcull_sdk_library(pointcull_wire wire)
target_link_libraries(pointcull_wire PRIVATE Eigen3::Eigen ZLIB::ZLIB)
if(POINTCULL_WITH_DRACO)
  target_sources(pointcull_wire PRIVATE wire/draco_codec.cc)
  target_compile_definitions(pointcull_wire PRIVATE POINTCULL_HAVE_DRACO=1)
  target_link_libraries(pointcull_wire PRIVATE draco::draco)
endif()
if(POINTCULL_WITH_PCL)
  # PCL's octree compression is instantiated in pcl_octree_codec.cc (not taken from libpcl_io).
  target_sources(pointcull_wire PRIVATE wire/pcl_octree_codec.cc)
  target_compile_definitions(pointcull_wire PRIVATE POINTCULL_HAVE_PCL=1 ${PCL_DEFINITIONS})
  target_link_libraries(pointcull_wire PRIVATE pcl_common pcl_octree)
  target_include_directories(pointcull_wire SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
endif()

add_library(pointcull_cull SHARED
  cull/scene_entropy.cc
  cull/plane_fit.cc
  cull/frame_filter.cc
  cull/point_runs.cc
  cull/provisional_voxels.cc
  cull/cull_policy.cc
  cull/object_guard.cc
  cull/culler.cc
)
pointcull_sdk_library(pointcull_cull cull)
target_link_libraries(pointcull_cull PUBLIC pointcull_wire PRIVATE Eigen3::Eigen OpenMP::OpenMP_CXX)

set(_pointcull_sdk_libraries pointcull_wire pointcull_cull)
if(POINTCULL_WITH_SESSION)
  add_library(pointcull_session SHARED session/session.cc session/session_error.cc session/wire_conversions.cc)
  pointcull_sdk_library(pointcull_session session)
  target_link_libraries(pointcull_session PUBLIC pointcull_cull PRIVATE pointcull::proto gRPC::grpc++)
  list(APPEND _pointcull_sdk_libraries pointcull_session)
endif()

if(POINTCULL_WITH_PCL)
  add_library(pointcull_pcd SHARED pcd/pcd_io.cc)
  pointcull_sdk_library(pointcull_pcd pcd)
  target_link_libraries(pointcull_pcd PUBLIC pointcull_wire PRIVATE pcl_common pcl_io)
  target_include_directories(pointcull_pcd SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
  target_compile_definitions(pointcull_pcd PRIVATE ${PCL_DEFINITIONS})
  list(APPEND _pointcull_sdk_libraries pointcull_pcd)
endif()

add_library(pointcull_client_sdk INTERFACE)
add_library(pointcull::client_sdk ALIAS pointcull_client_sdk)
set_target_properties(pointcull_client_sdk PROPERTIES EXPORT_NAME client_sdk)
target_link_libraries(pointcull_client_sdk INTERFACE pointcull_wire pointcull_cull)
if(POINTCULL_WITH_SESSION)
  target_link_libraries(pointcull_client_sdk INTERFACE pointcull_session)
endif()

# Install component "sdk": what a robot needs, and nothing of the server.
include(CMakePackageConfigHelpers)
install(TARGETS ${_pointcull_sdk_libraries} pointcull_client_sdk
  EXPORT PointCullTargets COMPONENT sdk
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT sdk
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT sdk
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT sdk)
# Without PCL the PCL-only headers are not installed (pcd_io.h needs pointcull::pcd).
set(_pointcull_excluded_headers)
if(NOT POINTCULL_WITH_PCL)
  set(_pointcull_excluded_headers PATTERN "pcl_adapter.h" EXCLUDE PATTERN "pcd_io.h" EXCLUDE)
endif()
if(NOT POINTCULL_WITH_SESSION)
  list(APPEND _pointcull_excluded_headers PATTERN "session.h" EXCLUDE)
endif()
install(DIRECTORY include/pointcull DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT sdk
  FILES_MATCHING PATTERN "*.h" ${_pointcull_excluded_headers})
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/include/pointcull/version.h"
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/pointcull COMPONENT sdk)
install(EXPORT PointCullTargets NAMESPACE pointcull::
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PointCull COMPONENT sdk)
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/PointCullConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/PointCullConfig.cmake"
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PointCull)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/PointCullConfigVersion.cmake"
  COMPATIBILITY ${POINTCULL_PACKAGE_COMPATIBILITY})
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/PointCullConfig.cmake"
  "${CMAKE_CURRENT_BINARY_DIR}/PointCullConfigVersion.cmake"
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/PointCull COMPONENT sdk)

# Python bindings (client_sdk/python): the same libraries, from Python (not in a cross build: the
# module would need the target's Python).
if(POINTCULL_WITH_SESSION AND NOT CMAKE_CROSSCOMPILING)
  add_subdirectory(python)
endif()
set(POINTCULL_PYTHON_MODULE_DIR "${POINTCULL_PYTHON_MODULE_DIR}" PARENT_SCOPE)
