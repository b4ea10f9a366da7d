#ifndef POINTCULL_SERVICE_DECODE_DECODE_SANDBOX_H_
#define POINTCULL_SERVICE_DECODE_DECODE_SANDBOX_H_

// The server's decode sandbox: payloads from the network decode with the wire library's checks,
// and the codecs whose third-party decoders trust their stream (Draco, PCL octree) run in helper
// processes with an address-space limit and a deadline (contained_decode.h). Robots never need
// this: it lives with the server, not in the SDK.

#include <cstdint>
#include <span>

#include "pointcull/codec.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull::sandbox {

/// Limits of the helper processes, per codec.
struct SandboxLimits {
  /// PCL's octree decoder crashes or allocates without bound on crafted input: a helper that runs
  /// past the wall-clock deadline or `memory_mb` above this process's size is killed and the
  /// frame is corrupt.
  std::uint32_t pcl_octree_timeout_ms = 2000;
  std::uint32_t pcl_octree_memory_mb = 512;
  /// Draco's kd-tree decoder does as much work as its stream asks (160 crafted bytes: 9 s of CPU).
  std::uint32_t draco_timeout_ms = 250;
  std::uint32_t draco_memory_mb = 512;
  /// Helpers are reused for payloads of the same isolation key, so a frame costs a socket round
  /// trip, not a fork; this many idle ones are kept in all, the least recently used retired
  /// first. 0 forks a fresh helper for every frame.
  std::uint32_t idle_helpers = 16;
};

/// Runs Draco and PCL octree body decoders in helpers that only payloads with the same
/// `isolation_key` share: give each untrusted sender its own key (the server uses one per robot
/// stream), so bytes that corrupt a helper without killing it never meet another sender's frame.
/// Thread-safety: Run may be called concurrently.
class HelperRunner final : public BodyDecoderRunner {
 public:
  HelperRunner(const SandboxLimits& limits, std::uint64_t isolation_key)
      : limits_(limits), isolation_key_(isolation_key) {}
  Status Run(Codec codec, BodyDecoder decoder, std::span<const std::uint8_t> body, std::uint32_t point_count,
             PointCloud& out) const override;

 private:
  SandboxLimits limits_;
  std::uint64_t isolation_key_;
};

/// Decodes a payload that came from the network: the wire library's checks and decoders, with
/// Draco and PCL octree contained. Never crashes, hangs or allocates past the limits on hostile
/// input: it returns a specific error instead. Thread-safety: safe to call concurrently.
Result<PointCloud> DecodeUntrustedPayload(std::span<const std::uint8_t> payload, const DecodeLimits& limits,
                                          const SandboxLimits& sandbox, std::uint64_t isolation_key = 0);

/// What this process's decoder helpers have done since it started: a rise in the ended counts is
/// hostile or broken payloads at work (each cost only its frame and helper).
struct DecoderHelperCounts {
  std::uint64_t started = 0;          ///< helpers forked, by the launcher or by this process
  std::uint64_t crashed = 0;          ///< died by themselves: a signal, or an exit
  std::uint64_t missed_deadline = 0;  ///< killed for running past the codec's timeout
  std::uint64_t out_of_protocol = 0;  ///< killed for an answer that broke the helper protocol
  bool operator==(const DecoderHelperCounts&) const = default;
};
DecoderHelperCounts DecoderHelperCountsNow();

/// Starts the decoder launcher: a small process, a copy of this one as it is now, that forks the
/// helpers from then on. Call it first thing in main, before any thread starts (it refuses
/// otherwise): a helper forked from a busy multi-threaded process costs a copy of its page tables
/// and may inherit a lock another thread held. Without it helpers are forked from the decoding
/// process itself, which works but is slower to replace a helper.
Status StartDecoderLauncher();

/// Where the sandbox's warnings go (the launcher died, helpers fork from the server now); by
/// default standard error. The server points it at its log so a JSON log stays JSON. `sink` must
/// be callable from any thread and take no lock that a decode may hold.
using WarningSink = void (*)(const std::string& message);
void SetWarningSink(WarningSink sink);

/// Ends the idle helpers of `isolation_key` now (its sender is gone) instead of when the pool
/// needs their place.
void RetireDecoderHelpers(std::uint64_t isolation_key);

}  // namespace pointcull::sandbox

#endif  // POINTCULL_SERVICE_DECODE_DECODE_SANDBOX_H_
