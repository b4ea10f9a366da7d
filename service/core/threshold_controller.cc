#include "core/threshold_controller.h"

#include <algorithm>

namespace pointcull::service {

ThresholdStep ThresholdController::Apply(const std::vector<ClusterVote>& clusters) {
  ThresholdStep step;
  step.before = threshold_;
  for (const ClusterVote& c : clusters) {
    if (!c.has_match) continue;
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
