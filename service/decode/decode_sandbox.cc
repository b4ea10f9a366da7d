#include "decode/decode_sandbox.h"

#include "decode/contained_decode.h"
#include "decode/decoder_launcher.h"

namespace pointcull::sandbox {

Status HelperRunner::Run(Codec codec, BodyDecoder decoder, std::span<const std::uint8_t> body,
                         std::uint32_t point_count, PointCloud& out) const {
  const bool draco = codec == Codec::kDraco;
  const ContainmentLimits containment{draco ? limits_.draco_timeout_ms : limits_.pcl_octree_timeout_ms,
                                      draco ? limits_.draco_memory_mb : limits_.pcl_octree_memory_mb,
                                      limits_.idle_helpers};
  return DecodeContained(draco ? "draco" : "PCL octree", decoder, body, point_count, containment, isolation_key_,
                         out);
}

Result<PointCloud> DecodeUntrustedPayload(std::span<const std::uint8_t> payload, const DecodeLimits& limits,
                                          const SandboxLimits& sandbox, std::uint64_t isolation_key) {
  const HelperRunner runner(sandbox, isolation_key);
  return DecodePayload(payload, limits, &runner);
}

Status StartDecoderLauncher() { return StartLauncher(); }

void RetireDecoderHelpers(std::uint64_t isolation_key) { RetireHelpers(isolation_key); }

}  // namespace pointcull::sandbox
