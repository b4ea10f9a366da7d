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
  kVoxel = 4,      ///< PointCull's voxel octree + rANS coder, for filtered (voxelized) frames.
};

/// "raw", "draco", "pcl_octree", "voxel", or "unknown".
const char* CodecName(Codec codec);
/// Parses CodecName's output. kInvalidArgument for anything else.
Result<Codec> ParseCodec(const char* name);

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
  /// PCL's octree decoder crashes or allocates without bound on crafted input, so it runs in a
  /// helper process with this wall-clock limit and a memory limit (`pcl_octree_memory_mb` above
  /// this process's size); a helper that overruns either is killed and the frame is corrupt.
  std::uint32_t pcl_octree_timeout_ms = 2000;
  std::uint32_t pcl_octree_memory_mb = 512;
  /// Draco's kd-tree decoder does as much work as its stream asks (160 crafted bytes: 9 s of CPU),
  /// so past the header checks it too runs in a helper, with these limits.
  std::uint32_t draco_timeout_ms = 250;
  std::uint32_t draco_memory_mb = 512;
  /// Helper processes are reused for payloads of the same isolation key (DecodePayload), so a
  /// frame costs a socket round trip, not a fork; this many idle ones are kept in all, the least
  /// recently used retired first. 0 forks a fresh helper for every frame.
  std::uint32_t idle_decoder_helpers = 16;
};

/// Encodes `cloud` as header + body. Non-finite points are an error (kNonFinitePoint): filter
/// them first (RemoveNonFinite). Thread-safety: safe to call concurrently.
Result<std::vector<std::uint8_t>> EncodePayload(const PointCloud& cloud, const EncodeOptions& options);

/// Decodes a payload that came from the network. Never crashes, hangs or allocates past `limits`
/// on hostile input: it returns a specific error instead. Decoded clouds contain only finite points.
/// Draco and PCL octree payloads decode in helper processes that only payloads with the same
/// `isolation_key` share: give each untrusted sender its own key (the server uses one per robot
/// stream), so bytes that corrupt a helper without killing it never meet another sender's frame.
/// Thread-safety: safe to call concurrently.
Result<PointCloud> DecodePayload(std::span<const std::uint8_t> payload, const DecodeLimits& limits,
                                 std::uint64_t isolation_key = 0);

/// What this process's Draco and PCL octree decoder helpers have done since it started: a rise in
/// the ended counts is hostile or broken payloads at work (each cost only its frame and helper).
struct DecoderHelperCounts {
  std::uint64_t started = 0;          ///< helpers forked, by the launcher or by this process
  std::uint64_t crashed = 0;          ///< died by themselves: a signal, or an exit
  std::uint64_t missed_deadline = 0;  ///< killed for running past the codec's timeout
  std::uint64_t out_of_protocol = 0;  ///< killed for an answer that broke the helper protocol
  bool operator==(const DecoderHelperCounts&) const = default;
};
DecoderHelperCounts DecoderHelperCountsNow();

/// Starts the decoder launcher: a small process, a copy of this one as it is now, that forks the
/// Draco and PCL octree helpers from then on. Call it first thing in main, before any thread
/// starts (it refuses otherwise): a helper forked from a busy multi-threaded process costs a copy
/// of its page tables and may inherit a lock another thread held. Without it helpers are forked
/// from the decoding process itself, which works but is slower to replace a helper.
Status StartDecoderLauncher();

/// Ends the idle decoder helpers of `isolation_key` now (its sender is gone) instead of when the
/// pool needs their place.
void RetireDecoderHelpers(std::uint64_t isolation_key);

}  // namespace pointcull

#endif  // POINTCULL_CODEC_H_
