# Generated protobuf + gRPC code, in exactly one library.
add_library(pointcull_proto STATIC)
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
target_include_directories(pointcull_proto PUBLIC "$<BUILD_INTERFACE:${_gen_dir}>")
target_link_libraries(pointcull_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
