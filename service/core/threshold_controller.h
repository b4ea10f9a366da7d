#ifndef POINTCULL_SERVICE_CORE_THRESHOLD_CONTROLLER_H_
#define POINTCULL_SERVICE_CORE_THRESHOLD_CONTROLLER_H_

// The paper's Algorithm 2, per session: for every cluster of a frame, a label that differs from
// its match's label lowers the entropy threshold by delta; otherwise the threshold rises by delta
// while below max. The threshold never goes below 0 nor above max. A cluster without a match (the
// first frame, or a previous frame with no clusters) does not step.

#include <cstdint>
#include <vector>

namespace pointcull::service {

struct ThresholdPolicyConfig {
  double delta = 0.002;
  double initial = 0.02;
  double max = 0.1;
};

struct ClusterVote {
  bool has_match = false;
  int label_id = -1;
  int match_label_id = -1;
};

struct ThresholdStep {
  double before = 0, after = 0;
  std::uint32_t mismatches = 0, matches = 0;
  bool changed() const { return after != before; }
};

/// Thread-safety: not thread-safe; one per session.
class ThresholdController {
 public:
  ThresholdController(const ThresholdPolicyConfig& policy, double start)
      : policy_(policy), threshold_(start) {}

  /// Algorithm 2 over a frame's clusters: each matched cluster whose label and whose track's
  /// label are both known steps the threshold (down on a mismatch, up on a match).
  ThresholdStep Apply(const std::vector<ClusterVote>& clusters);
  double threshold() const { return threshold_; }
  const ThresholdPolicyConfig& policy() const { return policy_; }

 private:
  ThresholdPolicyConfig policy_;
  double threshold_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_THRESHOLD_CONTROLLER_H_
