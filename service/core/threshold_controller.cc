#include "core/threshold_controller.h"

#include <algorithm>

namespace pointcull::service {

ThresholdStep ThresholdController::Apply(const std::vector<ClusterVote>& clusters) {
  ThresholdStep step;
  step.before = threshold_;
  for (const ClusterVote& c : clusters) {
    // Unknown objects (label -1: fragments, merges, what the model was not trained on) do not
    // vote: a fragment's changing shape is no evidence that the scene changed.
    if (!c.has_match || c.label_id < 0 || c.match_label_id < 0) continue;
    if (c.label_id != c.match_label_id) {
      ++step.mismatches;
      threshold_ = std::max(0.0, threshold_ - policy_.delta);
    } else {
      ++step.matches;
      if (threshold_ < policy_.max) threshold_ = std::min(policy_.max, threshold_ + policy_.delta);
    }
  }
  step.after = threshold_;
  return step;
}

}  // namespace pointcull::service
