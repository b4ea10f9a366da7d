#ifndef POINTCULL_SERVICE_CORE_THRESHOLD_CONTROLLER_H_
#define POINTCULL_SERVICE_CORE_THRESHOLD_CONTROLLER_H_

// The paper's Algorithm 2, per session and per frame: of the frame's clusters, each whose label
// differs from its match's label counts a mismatch, each that agrees a match; the threshold moves
// by (matches - mismatches) * delta, then is held in [0, max]. A cluster without a match (the
// first frame, or a previous frame with no clusters) or with an unknown label does not vote.
// (protos/pointcull/v1/classifier.proto, ThresholdPolicy, is the written contract.)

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
  /// label are both known votes (a mismatch down, a match up); the net move is then bounded.
  ThresholdStep Apply(const std::vector<ClusterVote>& clusters);
  double threshold() const { return threshold_; }
  const ThresholdPolicyConfig& policy() const { return policy_; }

 private:
  ThresholdPolicyConfig policy_;
  double threshold_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_THRESHOLD_CONTROLLER_H_
