#ifndef POINTCULL_PAYLOAD_HEADER_H_
#define POINTCULL_PAYLOAD_HEADER_H_

/// \file
/// The versioned header in front of every frame payload, so a decoder can refuse what it cannot
/// safely decode before the codec runs.
///
/// Layout (little endian, 24 bytes):
///   0  magic "PCUL"      4  version (1)     5  codec (pointcull::Codec)   6  flags (see below)
///   8  point_count       12 body_bytes      16 CRC-32 of the body          20 width  22 height
/// width/height describe an organized cloud (RAW keeps the order); 0/0 for unorganized.
/// docs/wire-format.md is the byte-level specification of the header and of every codec's body.

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "pointcull/export.h"
#include "pointcull/codec.h"
#include "pointcull/status.h"

namespace pointcull {

inline constexpr std::size_t kPayloadHeaderBytes = 24;
inline constexpr std::uint8_t kPayloadVersion = 1;

/// Flag bit: an organized RAW frame whose invalid pixels are kept in place, as sensors, PCD files
/// and `is_dense = false` PointCloud2 messages hold them: points with a NaN coordinate. Without
/// it every point must be finite. Only with codec RAW and width x height set; infinities are
/// never valid. The decoder keeps such points where they are; pointcull-server drops them before
/// its pipeline runs. EncodePayload sets it by itself for such a frame.
inline constexpr std::uint16_t kPayloadFlagInvalidPoints = 1U << 0;
/// Every flag this build knows; any other bit set is refused (kUnsupportedVersion).
inline constexpr std::uint16_t kPayloadKnownFlags = kPayloadFlagInvalidPoints;

/// True when (x, y, z) is an invalid pixel as kPayloadFlagInvalidPoints means it: a NaN
/// coordinate and no infinite one (an infinity is never valid, flag or not).
inline bool IsInvalidPixel(float x, float y, float z) {
  return (std::isnan(x) || std::isnan(y) || std::isnan(z)) && !std::isinf(x) && !std::isinf(y) &&
         !std::isinf(z);
}

struct PayloadHeader {
  std::uint8_t version = kPayloadVersion;
  Codec codec = Codec::kRaw;
  std::uint16_t flags = 0;
  std::uint32_t point_count = 0;
  std::uint32_t body_bytes = 0;
  std::uint32_t body_crc32 = 0;
  std::uint16_t width = 0;
  std::uint16_t height = 0;
};

/// Writes `header` into the first kPayloadHeaderBytes of `out` (which must be that large).
POINTCULL_EXPORT void WritePayloadHeader(const PayloadHeader& header, std::span<std::uint8_t> out);

/// Parses and checks a header against the payload length and `limits`: magic, version, codec,
/// reserved flags, truncation, trailing bytes, point limit, expansion ratio. Does not check the CRC
/// (VerifyPayloadChecksum does) so callers can report the first problem precisely.
POINTCULL_EXPORT Result<PayloadHeader> ParsePayloadHeader(std::span<const std::uint8_t> payload,
                                                          const DecodeLimits& limits);

/// CRC-32 (IEEE 802.3, as zlib) of `bytes`.
POINTCULL_EXPORT std::uint32_t Crc32(std::span<const std::uint8_t> bytes);

}  // namespace pointcull

#endif  // POINTCULL_PAYLOAD_HEADER_H_
