// libFuzzer: the payload header parser on arbitrary bytes (what reaches the server first).
#include <cstddef>
#include <cstdint>

#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"
#include "pointcull/payload_header.h"
#include "start_decoder_launcher.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const pointcull::DecodeLimits limits;
  auto header = pointcull::ParsePayloadHeader({data, size}, limits);
  if (header.ok()) {
    // A header that passes must describe exactly the bytes present.
    if (pointcull::kPayloadHeaderBytes + header->body_bytes != size) __builtin_trap();
    (void)pointcull::sandbox::DecodeUntrustedPayload({data, size}, limits, pointcull::sandbox::SandboxLimits{});  // the CRC stops almost all of them
  }
  return 0;
}
