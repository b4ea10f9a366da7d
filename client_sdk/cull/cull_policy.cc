#include "pointcull/cull_policy.h"

#include <cmath>
#include <cstring>
#include <string>

namespace pointcull {

const char* CullModeName(CullMode mode) {
  switch (mode) {
    case CullMode::kDelta: return "delta";
    case CullMode::kDeltaPrevious: return "delta_previous";
    case CullMode::kAbsolute: return "absolute";
    case CullMode::kSendAll: return "send_all";
  }
  return "unknown";
}

Result<CullMode> ParseCullMode(const char* name) {
  for (CullMode m : {CullMode::kDelta, CullMode::kDeltaPrevious, CullMode::kAbsolute,
                     CullMode::kSendAll}) {
    if (std::strcmp(name, CullModeName(m)) == 0) return m;
  }
  return Status(ErrorCode::kInvalidArgument,
                std::string("unknown cull mode '") + name +
                    "' (delta, delta_previous, absolute, send_all)");
}

CullPolicy::CullPolicy(const CullPolicyOptions& options)
    : options_(options), threshold_(options.initial_threshold) {}

Status CullPolicy::SetThreshold(double threshold) {
  if (!std::isfinite(threshold) || threshold < 0) {
    return Status(ErrorCode::kInvalidArgument, "threshold must be finite and >= 0");
  }
  threshold_.store(threshold, std::memory_order_release);
  return Status();
}

CullVerdict CullPolicy::Decide(double entropy, std::chrono::steady_clock::time_point now, bool objects_changed) {
  const double tau = threshold();
  bool pass = false;
  switch (options_.mode) {
    case CullMode::kDelta:
      pass = !last_sent_entropy_ || std::abs(entropy - *last_sent_entropy_) >= tau;
      break;
    case CullMode::kDeltaPrevious:
      pass = !previous_entropy_ || std::abs(entropy - *previous_entropy_) >= tau;
      break;
    case CullMode::kAbsolute:
      pass = entropy >= tau;
      break;
    case CullMode::kSendAll:
      pass = true;
      break;
  }
  previous_entropy_ = entropy;
  CullVerdict verdict = pass ? CullVerdict::kSend : CullVerdict::kCull;
  if (!pass && objects_changed) verdict = CullVerdict::kSendObjects;
  if (verdict == CullVerdict::kCull) {
    // K frames have been culled in a row: this one goes out.
    const bool by_count =
        options_.force_after_frames > 0 && culled_in_a_row_ >= options_.force_after_frames;
    const bool by_time = options_.force_after.count() > 0 && last_sent_entropy_ &&
                         now - last_sent_time_ >= options_.force_after;
    if (by_count || by_time) verdict = CullVerdict::kSendForced;
  }
  if (verdict == CullVerdict::kCull) {
    ++culled_in_a_row_;
  } else {
    culled_in_a_row_ = 0;
    last_sent_time_ = now;
    // The guard is a second detector beside the entropy test, not a part of it: the frames it adds
    // leave the test's reference alone, so the test sends what it would have sent without them
    // (making them the reference re-bases the drift the test accumulates: set B lost 4 points).
    if (verdict != CullVerdict::kSendObjects) last_sent_entropy_ = entropy;
  }
  return verdict;
}

}  // namespace pointcull
