# Generated protobuf + gRPC code, in exactly one library. Shared, because both the SDK (a shared
# library) and the server use it: two static copies in one process would register the same
# descriptors twice, which protobuf refuses.
add_library(pointcull_proto SHARED)
add_library(pointcull::proto ALIAS pointcull_proto)
set(_proto_files "${CMAKE_CURRENT_SOURCE_DIR}/pointcull/v1/classifier.proto")
target_sources(pointcull_proto PRIVATE ${_proto_files})
set(_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/gen")
file(MAKE_DIRECTORY "${_gen_dir}")
protobuf_generate(TARGET pointcull_proto LANGUAGE cpp
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
  PROTOC_OUT_DIR "${_gen_dir}")
protobuf_generate(TARGET pointcull_proto LANGUAGE grpc
  GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
  PLUGIN "protoc-gen-grpc=${POINTCULL_GRPC_CPP_PLUGIN}"
  IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}"
  PROTOC_OUT_DIR "${_gen_dir}")
target_include_directories(pointcull_proto PUBLIC "$<BUILD_INTERFACE:${_gen_dir}>"
  "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
set_target_properties(pointcull_proto PROPERTIES EXPORT_NAME proto VERSION ${PROJECT_VERSION}
  SOVERSION ${PROJECT_VERSION_MAJOR})
install(TARGETS pointcull_proto EXPORT PointCullTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT sdk)
# In-tree users compile against the generated headers; an installed SDK only needs the library.
target_link_libraries(pointcull_proto
  PUBLIC $<BUILD_INTERFACE:protobuf::libprotobuf> $<BUILD_INTERFACE:gRPC::grpc++>
  PRIVATE protobuf::libprotobuf gRPC::grpc++)
