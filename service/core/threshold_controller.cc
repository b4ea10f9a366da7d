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
    } else {
      ++step.matches;
    }
  }
  // The frame's net move, bounded once: clamping cluster by cluster made the result depend on the
  // clusters' order (at the ceiling, matches were lost and the mismatches after them were not).
  const double net = (static_cast<double>(step.matches) - static_cast<double>(step.mismatches)) * policy_.delta;
  if (net != 0.0) threshold_ = std::clamp(threshold_ + net, 0.0, std::max(0.0, policy_.max));
  step.after = threshold_;
  return step;
}

}  // namespace pointcull::service
