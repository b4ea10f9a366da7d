#include "paper_bench/policies.h"

namespace pointcull::paper_bench {

std::vector<Policy> AllPolicies() {
  return {Policy::kSendAll, Policy::kPaperLoop, Policy::kEntropyOnly, Policy::kReferenceRule, Policy::kUniform,
          Policy::kAbsolute};
}

const char* PolicyName(Policy p) {
  switch (p) {
    case Policy::kSendAll: return "send_all";
    case Policy::kPaperLoop: return "paper_loop";
    case Policy::kEntropyOnly: return "entropy_only";
    case Policy::kReferenceRule: return "reference_rule";
    case Policy::kUniform: return "uniform";
    case Policy::kAbsolute: return "absolute";
  }
  return "?";
}

const char* PolicyDescription(Policy p) {
  switch (p) {
    case Policy::kSendAll: return "every frame (no culling)";
    case Policy::kPaperLoop:
      return "|H - H_last_sent| >= threshold, server's Algorithm 2 drives it, + object guard (SDK default)";
    case Policy::kEntropyOnly: return "paper_loop without the object guard: the paper's entropy test alone";
    case Policy::kReferenceRule: return "|H - H_previous| >= fixed threshold (authors' code)";
    case Policy::kUniform: return "evenly spaced frames, as many as paper_loop sent";
    case Policy::kAbsolute: return "H >= threshold, server-driven (literal Section III-B)";
  }
  return "?";
}

SessionOptions SessionOptionsFor(Policy p, const std::string& target, const std::string& robot_id,
                                 double initial_threshold, const ObjectGuardOptions& object_guard) {
  SessionOptions o;
  o.culler.object_guard = object_guard;
  o.target = target;
  o.robot_id = robot_id;
  o.culler.policy.initial_threshold = initial_threshold;
  switch (p) {
    case Policy::kSendAll:
    case Policy::kUniform:
      o.culler.policy.mode = CullMode::kSendAll;
      break;
    case Policy::kPaperLoop:
      o.culler.policy.mode = CullMode::kDelta;
      break;
    case Policy::kEntropyOnly:
      o.culler.policy.mode = CullMode::kDelta;
      o.culler.object_guard.enabled = false;
      break;
    case Policy::kReferenceRule:  // the baselines stay as published: no guard
      o.culler.policy.mode = CullMode::kDeltaPrevious;
      o.culler.object_guard.enabled = false;
      o.apply_threshold_updates = false;
      break;
    case Policy::kAbsolute:
      o.culler.policy.mode = CullMode::kAbsolute;
      o.culler.object_guard.enabled = false;
      break;
  }
  return o;
}

std::vector<bool> UniformChoice(std::size_t captured, std::size_t sent) {
  std::vector<bool> chosen(captured, false);
  if (captured == 0 || sent == 0) return chosen;
  sent = std::min(sent, captured);
  for (std::size_t k = 0; k < sent; ++k) chosen[k * captured / sent] = true;
  return chosen;
}

}  // namespace pointcull::paper_bench
