// libFuzzer: one codec's decoder (POINTCULL_FUZZ_CODEC) on arbitrary bodies. The input is
// [u32 little-endian declared point count][body]; the target seals it with a valid header (the
// checksum included), so the fuzzer's bytes reach the codec instead of dying at the CRC check, as a
// hostile sender's would. Every outcome must be a Status or a cloud of the declared size: never a
// crash, a hang, or an allocation past the limits (libFuzzer's -rss_limit_mb and -timeout).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"
#include "start_decoder_launcher.h"

namespace {

#if defined(__has_feature)
#if __has_feature(address_sanitizer)
#define POINTCULL_FUZZ_ASAN 1
#endif
#endif
#ifdef POINTCULL_FUZZ_ASAN
constexpr std::uint32_t kHelperDeadlineMs = 20;
#else
constexpr std::uint32_t kHelperDeadlineMs = 5;
#endif

// How the contained decoders' helpers ended, printed at exit: proof that the damage happened and
// stayed in the helper.
struct HelperOutcomes {
  unsigned long decoded = 0, refused = 0, killed = 0, late = 0, exited = 0;
  std::set<int> exit_codes;
  std::string ExitCodes() const {
    std::string codes;
    for (int c : exit_codes) codes += " " + std::to_string(c);
    return codes;
  }
  // Never destroyed: the report runs from an exit handler, and a static object registered after
  // that handler would be destroyed before it ran (ASan caught the report reading the freed set
  // the first time a helper exited with a code).
  static HelperOutcomes& Get() {
    static HelperOutcomes* const outcomes = [] {
      auto* o = new HelperOutcomes();
      std::atexit([] {
        const HelperOutcomes& r = Get();
        std::fprintf(stderr,
                     "helper outcomes: %lu decoded, %lu refused; of those %lu died by a signal, %lu missed the deadline, "
                     "%lu exited (codes:%s)\n",
                     r.decoded, r.refused, r.killed, r.late, r.exited, r.ExitCodes().c_str());
      });
      return o;
    }();
    return *outcomes;
  }
  void Count(const std::string& message) {
    ++refused;
    if (message.find("decoder was killed by signal") != std::string::npos) ++killed;
    if (message.find("decoder did not finish within") != std::string::npos) ++late;
    if (const auto at = message.find("decoder exited with code "); at != std::string::npos) {
      ++exited;
      exit_codes.insert(std::atoi(message.c_str() + at + 25));
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  std::uint32_t points = 0;
  std::memcpy(&points, data, 4);
  pointcull::DecodeLimits limits;
  limits.max_points = 1u << 20;
  // Deadlines well under the server's (250 / 2000 ms): the fuzzer soon finds streams that keep
  // Draco or PCL busy for seconds, and what is checked is that the helper is cut off and replaced,
  // not how long it was allowed to try. The seeds (up to 64 KB) decode in 1-3 ms under ASan, in
  // well under 1 ms without it.
  pointcull::sandbox::SandboxLimits sandbox;
  sandbox.draco_timeout_ms = kHelperDeadlineMs;
  sandbox.pcl_octree_timeout_ms = kHelperDeadlineMs;
  // And room for what such a body legitimately needs (a few MB): PCL resizes its vectors to sizes
  // in the stream, so a lower ceiling turns a hostile 400 MB resize into an immediate bad_alloc
  // inside the helper instead of 400 MB of zero-filling before the deadline cuts it.
  sandbox.pcl_octree_memory_mb = 64;
  sandbox.draco_memory_mb = 64;
  pointcull::PayloadHeader header;
  header.codec = pointcull::Codec::POINTCULL_FUZZ_CODEC;
  header.point_count = points % (limits.max_points + 1);
  header.body_bytes = static_cast<std::uint32_t>(size - 4);
  header.body_crc32 = pointcull::Crc32({data + 4, size - 4});
  std::vector<std::uint8_t> payload(pointcull::kPayloadHeaderBytes + size - 4);
  pointcull::WritePayloadHeader(header, payload);
  if (size > 4) std::memcpy(payload.data() + pointcull::kPayloadHeaderBytes, data + 4, size - 4);
  auto cloud = pointcull::sandbox::DecodeUntrustedPayload(payload, limits, sandbox);
  if (!cloud.ok()) HelperOutcomes::Get().Count(cloud.status().message());
  if (cloud.ok()) {
    ++HelperOutcomes::Get().decoded;
    if (cloud->points.size() != header.point_count) __builtin_trap();
    for (const auto& p : cloud->points) {
      if (!p.IsFinite()) __builtin_trap();
    }
  }
  return 0;
}
