#ifndef POINTCULL_CODEC_H_
#define POINTCULL_CODEC_H_

/// \file
/// Frame payload encoding and decoding. The wire format belongs to the SDK: the server links this
/// same code to decode what robots send. Every payload starts with a PayloadHeader
/// (payload_header.h); decoding validates the header, the checksum and the limits before any codec
/// sees a byte.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull {

/// Payload codecs. Values equal pointcull.v1.Codec on the wire.
enum class Codec : std::uint8_t {
  kRaw = 1,        ///< 16 bytes a point, uncompressed; for debugging.
  kDraco = 2,      ///< Google Draco, quantized positions and colours.
  kPclOctree = 3,  ///< PCL octree compression inside a validated container.
};

/// "raw", "draco", "pcl_octree", or "unknown".
const char* CodecName(Codec codec);
/// Parses CodecName's output. kInvalidArgument for anything else.
Result<Codec> ParseCodec(const char* name);

/// How to encode. Defaults suit an Xtion-class sensor at 0.8-3.5 m.
struct EncodeOptions {
  Codec codec = Codec::kDraco;
  /// Draco: bits per position coordinate (1..30). 11 bits over a 3 m box is ~1.5 mm.
  int draco_position_bits = 11;
  /// Draco: bits kept of each 8-bit colour channel (1..8); the descriptor needs no more than ~5.
  int draco_color_bits = 8;
  /// Draco: encoder speed 0 (smallest) .. 10 (fastest).
  int draco_encode_speed = 7;
  /// Draco: decoder speed 0 .. 10.
  int draco_decode_speed = 7;
};

/// What a decoder accepts. Every limit is checked before the codec allocates.
struct DecodeLimits {
  /// Most points a payload may declare (VGA is 307,200).
  std::uint32_t max_points = 1u << 20;
  /// Largest payload accepted, header included.
  std::size_t max_payload_bytes = 64u << 20;
  /// Largest ratio of decoded bytes (16 a point) to body bytes; guards against decompression bombs.
  /// A legitimate Draco frame sits near 5-10.
  std::uint32_t max_expansion_ratio = 256;
};

/// Encodes `cloud` as header + body. Non-finite points are an error (kNonFinitePoint): filter
/// them first (RemoveNonFinite). Thread-safety: safe to call concurrently.
Result<std::vector<std::uint8_t>> EncodePayload(const PointCloud& cloud, const EncodeOptions& options);

/// Decodes a payload that came from the network. Never crashes, hangs or allocates past `limits`
/// on hostile input: it returns a specific error instead. Decoded clouds contain only finite points.
/// Thread-safety: safe to call concurrently.
Result<PointCloud> DecodePayload(std::span<const std::uint8_t> payload, const DecodeLimits& limits);

}  // namespace pointcull

#endif  // POINTCULL_CODEC_H_
