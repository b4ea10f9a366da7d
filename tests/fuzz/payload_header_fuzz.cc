// libFuzzer: the payload header parser on arbitrary bytes (what reaches the server first).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

// The few payloads that pass the CRC and name Draco or PCL decode in helpers, forked by the
// launcher as in pointcull-server (started before libFuzzer's threads).
extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (pointcull::Status launcher = pointcull::StartDecoderLauncher(); !launcher.ok()) {
    std::fprintf(stderr, "fuzz: %s\n", launcher.message().c_str());
    std::abort();
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const pointcull::DecodeLimits limits;
  auto header = pointcull::ParsePayloadHeader({data, size}, limits);
  if (header.ok()) {
    // A header that passes must describe exactly the bytes present.
    if (pointcull::kPayloadHeaderBytes + header->body_bytes != size) __builtin_trap();
    (void)pointcull::DecodePayload({data, size}, limits);  // the CRC stops almost all of them
  }
  return 0;
}
