#include "core/training_data.h"

namespace pointcull::service {

std::optional<TrainingSample> SampleFromView(const PointCloud& view, FrameFilter& filter,
                                             const FramePipeline& pipeline, int label,
                                             const std::string& group, std::vector<PointXYZRGB>* object) {
  FilteredFrame filtered;
  filter.Apply(view, filtered);
  const auto described = pipeline.Describe(filtered.cloud, SupportPlaneOf(filtered.stats));
  if (described.clusters.empty()) return std::nullopt;  // clusters come largest first
  TrainingSample s;
  s.x = described.clusters.front().descriptor;
  s.label = label;
  s.group = group;
  if (object != nullptr) {
    const PointCloud& points = described.points(filtered.cloud);
    object->clear();
    for (std::uint32_t i : described.clusters.front().indices) object->push_back(points.points[i]);
  }
  return s;
}

}  // namespace pointcull::service
