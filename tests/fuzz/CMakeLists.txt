# libFuzzer targets for every decoder the server runs on network bytes (configure with clang and
# -DPOINTCULL_FUZZ=ON; scripts/fuzz.sh does). Built with AddressSanitizer and UBSan, or with
# POINTCULL_FUZZ_SANITIZERS (scripts/fuzz.sh explains when UBSan alone).
add_executable(pointcull_fuzz_make_seeds make_seeds.cc)
target_link_libraries(pointcull_fuzz_make_seeds PRIVATE pointcull::client_sdk)
target_link_options(pointcull_fuzz_make_seeds PRIVATE -fsanitize=${POINTCULL_FUZZ_SANITIZERS})

add_executable(fuzz_payload_header payload_header_fuzz.cc)
target_link_libraries(fuzz_payload_header PRIVATE pointcull::decode)
target_link_options(fuzz_payload_header PRIVATE -fsanitize=fuzzer,${POINTCULL_FUZZ_SANITIZERS})

foreach(codec voxel raw draco pcl_octree)
  if(codec STREQUAL "voxel")
    set(_enum kVoxel)
  elseif(codec STREQUAL "raw")
    set(_enum kRaw)
  elseif(codec STREQUAL "draco")
    set(_enum kDraco)
  else()
    set(_enum kPclOctree)
  endif()
  add_executable(fuzz_${codec} codec_body_fuzz.cc)
  target_compile_definitions(fuzz_${codec} PRIVATE POINTCULL_FUZZ_CODEC=${_enum})
  target_link_libraries(fuzz_${codec} PRIVATE pointcull::decode)
  target_link_options(fuzz_${codec} PRIVATE -fsanitize=fuzzer,${POINTCULL_FUZZ_SANITIZERS})
endforeach()

# The stream handler's message sequence, against an in-process server on loopback.
add_executable(fuzz_stream stream_fuzz.cc)
target_link_libraries(fuzz_stream PRIVATE pointcull::service_grpc)
target_link_options(fuzz_stream PRIVATE -fsanitize=fuzzer,${POINTCULL_FUZZ_SANITIZERS})
