#include "service/core/segmenter.h"

#include <algorithm>

namespace pointcull::service {

std::vector<std::vector<std::uint32_t>> ExtractClusters(std::span<const PointXYZRGB> points,
                                                        const Neighbourhood& neighbours,
                                                        const SegmenterOptions& options) {
  const std::size_t n = points.size();
  const float t2 = options.tolerance_m * options.tolerance_m;
  std::vector<std::uint8_t> seen(n, 0);
  std::vector<std::vector<std::uint32_t>> clusters;
  std::vector<std::uint32_t> component;
  for (std::size_t seed = 0; seed < n; ++seed) {
    if (seen[seed]) continue;
    component.clear();
    component.push_back(static_cast<std::uint32_t>(seed));
    seen[seed] = 1;
    for (std::size_t head = 0; head < component.size(); ++head) {
      const std::uint32_t i = component[head];
      const PointXYZRGB& p = points[i];
      for (std::uint32_t j : neighbours.Of(i)) {
        if (seen[j]) continue;
        const PointXYZRGB& q = points[j];
        const float ex = q.x - p.x, ey = q.y - p.y, ez = q.z - p.z;
        if (ex * ex + ey * ey + ez * ez > t2) continue;
        seen[j] = 1;
        component.push_back(j);
      }
    }
    if (component.size() >= options.min_cluster_points && component.size() <= options.max_cluster_points) {
      clusters.push_back(component);
    }
  }
  std::stable_sort(clusters.begin(), clusters.end(),
                   [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

}  // namespace pointcull::service
