// libFuzzer: one codec's decoder (POINTCULL_FUZZ_CODEC) on arbitrary bodies. The input is
// [u32 little-endian declared point count][body]; the target seals it with a valid header (the
// checksum included), so the fuzzer's bytes reach the codec instead of dying at the CRC check, as a
// hostile sender's would. Every outcome must be a Status or a cloud of the declared size: never a
// crash, a hang, or an allocation past the limits (libFuzzer's -rss_limit_mb and -timeout).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  std::uint32_t points = 0;
  std::memcpy(&points, data, 4);
  pointcull::DecodeLimits limits;
  limits.max_points = 1u << 20;
  pointcull::PayloadHeader header;
  header.codec = pointcull::Codec::POINTCULL_FUZZ_CODEC;
  header.point_count = points % (limits.max_points + 1);
  header.body_bytes = static_cast<std::uint32_t>(size - 4);
  header.body_crc32 = pointcull::Crc32({data + 4, size - 4});
  std::vector<std::uint8_t> payload(pointcull::kPayloadHeaderBytes + size - 4);
  pointcull::WritePayloadHeader(header, payload);
  if (size > 4) std::memcpy(payload.data() + pointcull::kPayloadHeaderBytes, data + 4, size - 4);
  auto cloud = pointcull::DecodePayload(payload, limits);
  if (cloud.ok()) {
    if (cloud->points.size() != header.point_count) __builtin_trap();
    for (const auto& p : cloud->points) {
      if (!p.IsFinite()) __builtin_trap();
    }
  }
  return 0;
}
