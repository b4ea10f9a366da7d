#ifndef POINTCULL_SERVICE_DECODE_CONTAINED_DECODE_H_
#define POINTCULL_SERVICE_DECODE_CONTAINED_DECODE_H_

// Runs a third-party decoder that is not safe on hostile bytes in a helper process
// (decoder_process.h) with an address-space limit and a wall-clock deadline. A helper that
// crashes, overruns a limit or answers anything inconsistent makes the frame corrupt and is
// replaced; the caller's process is never at risk.
//
// Why: PCL's octree decoder resizes vectors to sizes read from the stream and divides by
// frequencies read from the stream; Draco's kd-tree decoder (1.5.5) decodes as many points as its
// stream says, so 160 bytes kept it busy for 9 s (found by fuzz_draco). No check of the first
// bytes makes either safe.
//
// Helpers are reused, but only for payloads of the same isolation key (the server gives each
// robot stream its own): a helper that one robot's bytes corrupted without killing it can never
// decode another robot's frame. Idle helpers beyond the pool's size are retired oldest first.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "decode/decoder_process.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull::sandbox {

struct ContainmentLimits {
  std::uint32_t timeout_ms = 2000;  // wall clock: sending, decoding and answering
  std::uint32_t memory_mb = 512;    // above the parent's address space at the fork
  std::uint32_t idle_helpers = 16;  // helpers kept for reuse, across keys; 0: a fresh one per decode
};

/// Decodes `body` with `decoder` in a helper reserved for `isolation_key`; at most `point_count`
/// points come back. `name` ("PCL octree", "draco") goes into the error messages.
Status DecodeContained(const std::string& name, UnsafeDecoder decoder, std::span<const std::uint8_t> body,
                       std::uint32_t point_count, const ContainmentLimits& limits, std::uint64_t isolation_key,
                       PointCloud& out);

/// Retires the idle helpers of `isolation_key` (its stream ended).
void RetireHelpers(std::uint64_t isolation_key);

/// The idle helpers of `isolation_key`, for tests.
std::vector<pid_t> IdleHelperPids(std::uint64_t isolation_key);

}  // namespace pointcull::sandbox

#endif  // POINTCULL_SERVICE_DECODE_CONTAINED_DECODE_H_
