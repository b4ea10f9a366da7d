#ifndef POINTCULL_CODEC_H_
#define POINTCULL_CODEC_H_

/// \file
/// Frame payload encoding and decoding (libpointcull_wire). The wire format belongs to the SDK:
/// the server links this same library to decode what robots send. Every payload starts with a PayloadHeader
/// (payload_header.h); decoding validates the header, the checksum and the limits before any codec
/// sees a byte.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "pointcull/export.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull {

/// Payload codecs. Values equal pointcull.v1.Codec on the wire.
enum class Codec : std::uint8_t {
  kRaw = 1,        ///< 16 bytes a point, uncompressed; for debugging.
  kDraco = 2,      ///< Google Draco, quantized positions and colours.
  kPclOctree = 3,  ///< PCL octree compression inside a validated container.
  kVoxel = 4,      ///< PointCull's voxel octree + rANS coder, for filtered (voxelized) frames.
};

/// "raw", "draco", "pcl_octree", "voxel", or "unknown".
POINTCULL_EXPORT const char* CodecName(Codec codec);
/// Parses CodecName's output. kInvalidArgument for anything else.
POINTCULL_EXPORT Result<Codec> ParseCodec(const char* name);
/// Whether this build of the SDK encodes and decodes `codec`: raw and voxel always; draco and
/// pcl_octree unless the SDK was built without them (POINTCULL_WITH_DRACO / POINTCULL_WITH_PCL
/// OFF, the lean robot build), when their encoder and decoder answer kCodecMismatch.
POINTCULL_EXPORT bool CodecInThisBuild(Codec codec);

/// PCL octree compression profiles (pcl::io::*_ONLINE_COMPRESSION_WITH_COLOR).
enum class PclOctreeProfile { kLowRes, kMedRes, kHighRes };

/// How to encode. Defaults suit an Xtion-class sensor at 0.8-3.5 m and frames the SDK filtered.
struct EncodeOptions {
  Codec codec = Codec::kVoxel;
  /// Draco: quantization step for positions, metres. When > 0 the bits per coordinate are chosen per
  /// frame from its bounding box so the step is at most this (the worst error is half a step per
  /// axis). 0 uses draco_position_bits as given.
  double draco_position_step_m = 0.0;
  /// Draco: bits per position coordinate (1..30) when draco_position_step_m is 0. 11 bits over a
  /// 3 m box is ~1.5 mm.
  int draco_position_bits = 11;
  /// Draco: bits kept of each 8-bit colour channel (1..8); the descriptor needs no more than ~5.
  /// Each channel is sent as its bin's centre on the 8-bit scale, so the body stays a plain Draco
  /// stream that any Draco decoder reads (fewer distinct values are what makes it smaller).
  int draco_color_bits = 8;
  /// Voxel codec: edge of its world-aligned voxels, metres (match the filter's voxel size).
  double voxel_size_m = 0.01;
  /// Voxel codec: bits per axis for a point's position inside its voxel (0..4). 1 bit halves the
  /// voxel: worst error a quarter voxel per axis.
  int voxel_offset_bits = 1;
  /// Voxel codec: bits kept of each colour channel (1..8). 4 bits (16 levels) is what the
  /// covariance descriptor needs and keeps a filtered frame under half of PCL's medium profile.
  int voxel_color_bits = 4;
  /// PCL octree codec profile.
  PclOctreeProfile pcl_octree_profile = PclOctreeProfile::kMedRes;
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
/// them first (RemoveNonFinite). The exception is an organized cloud sent as RAW: its NaN pixels
/// stay in place and the header says so (kPayloadFlagInvalidPoints); infinities are still an
/// error. Thread-safety: safe to call concurrently.
POINTCULL_EXPORT Result<std::vector<std::uint8_t>> EncodePayload(const PointCloud& cloud, const EncodeOptions& options);

/// One codec's body decoder: `body` follows a header whose sizes, limits and checksum were
/// checked; at most `point_count` points come back.
using BodyDecoder = Status (*)(std::span<const std::uint8_t> body, std::uint32_t point_count, PointCloud& out);

/// Where the body decoders of Draco and PCL octree run. Past the checks this library makes, both
/// still trust their stream (PCL's resizes vectors to sizes read from it; Draco's kd-tree decoder
/// decodes as many points as it says: 160 crafted bytes, 9 s of CPU), so a process that decodes
/// bytes from the network runs them where a hostile stream costs only its frame: pointcull-server
/// runs them in helper processes. Thread-safety: Run may be called concurrently.
class POINTCULL_EXPORT BodyDecoderRunner {
 public:
  virtual ~BodyDecoderRunner();
  /// Runs `decoder` (the codec's own, from this library) on `body`; its Status, or the runner's
  /// reason why the decode was cut (kCorrupt).
  virtual Status Run(Codec codec, BodyDecoder decoder, std::span<const std::uint8_t> body,
                     std::uint32_t point_count, PointCloud& out) const = 0;
};

/// Decodes a payload. Never crashes, hangs or allocates past `limits` in this library's own
/// decoders (RAW, voxel) on hostile input: it returns a specific error instead. Draco and PCL
/// octree bodies go through `untrusted_runner` when given and run in this process otherwise, which
/// is right for payloads this program made (tests, replays of its own recordings) and wrong for
/// bytes from the network. Decoded clouds contain only finite points, except the NaN pixels of an
/// organized RAW frame whose header sets kPayloadFlagInvalidPoints (kept in place).
/// Thread-safety: safe to call concurrently.
POINTCULL_EXPORT Result<PointCloud> DecodePayload(std::span<const std::uint8_t> payload, const DecodeLimits& limits,
                                                  const BodyDecoderRunner* untrusted_runner = nullptr);

}  // namespace pointcull

#endif  // POINTCULL_CODEC_H_
