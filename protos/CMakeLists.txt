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
  SOVERSION ${POINTCULL_SOVERSION})
install(TARGETS pointcull_proto EXPORT PointCullTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT sdk)
# In-tree users compile against the generated headers; an installed SDK only needs the library.
target_link_libraries(pointcull_proto
  PUBLIC $<BUILD_INTERFACE:protobuf::libprotobuf> $<BUILD_INTERFACE:gRPC::grpc++>
  PRIVATE protobuf::libprotobuf gRPC::grpc++)
# Under ThreadSanitizer the generated message code is built like the protobuf library it belongs
# to: uninstrumented. A message's parse and serialization run inside gRPC, on gRPC's threads,
# ordered by gRPC's own synchronisation, which TSan cannot see in Debian's libgrpc: instrumented,
# every message handed to gRPC or taken from it was reported (a request's constructor against gRPC
# parsing into it, a response's serialization inside StartWrite against its destructor after
# OnWriteDone). Our code's own accesses to messages (the accessors inlined from the .pb.h) stay
# instrumented, and so do the service stubs (.grpc.pb.cc): they instantiate gRPC's callback
# templates, whose atomics TSan must see the same way in every copy.
if(POINTCULL_SANITIZER STREQUAL "thread")
  set_source_files_properties("${_gen_dir}/pointcull/v1/classifier.pb.cc" TARGET_DIRECTORY pointcull_proto
    PROPERTIES COMPILE_OPTIONS -fno-sanitize=thread)
endif()

# gRPC reflection v1 (protos/grpc/reflection/v1), for the server only: Debian's gRPC 1.51 serves
# v1alpha and ships no v1 service, which service/grpc/reflection_v1.cc provides.
if(POINTCULL_BUILD_SERVER)
  add_library(pointcull_reflection_proto STATIC)
  set(_reflection_gen_dir "${CMAKE_CURRENT_BINARY_DIR}/reflection_gen")
  file(MAKE_DIRECTORY "${_reflection_gen_dir}")
  target_sources(pointcull_reflection_proto PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/grpc/reflection/v1/reflection.proto")
  protobuf_generate(TARGET pointcull_reflection_proto LANGUAGE cpp
    IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}" PROTOC_OUT_DIR "${_reflection_gen_dir}")
  protobuf_generate(TARGET pointcull_reflection_proto LANGUAGE grpc
    GENERATE_EXTENSIONS .grpc.pb.h .grpc.pb.cc
    PLUGIN "protoc-gen-grpc=${POINTCULL_GRPC_CPP_PLUGIN}"
    IMPORT_DIRS "${CMAKE_CURRENT_SOURCE_DIR}" PROTOC_OUT_DIR "${_reflection_gen_dir}")
  target_include_directories(pointcull_reflection_proto PUBLIC "${_reflection_gen_dir}")
  target_link_libraries(pointcull_reflection_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
  if(POINTCULL_SANITIZER STREQUAL "thread")  # as classifier.pb.cc above
    set_source_files_properties("${_reflection_gen_dir}/grpc/reflection/v1/reflection.pb.cc"
      TARGET_DIRECTORY pointcull_reflection_proto PROPERTIES COMPILE_OPTIONS -fno-sanitize=thread)
  endif()
endif()
