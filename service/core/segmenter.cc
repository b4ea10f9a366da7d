#include "core/segmenter.h"

#include <algorithm>
#include <cmath>

namespace pointcull::service {

std::vector<std::vector<std::uint32_t>> ExtractClusters(std::span<const PointXYZRGB> points,
                                                        const Neighbourhood& neighbours,
                                                        const SegmenterOptions& options,
                                                        std::span<const Normal> normals) {
  const std::size_t n = points.size();
  const float t2 = options.tolerance_m * options.tolerance_m;
  const bool convexity = normals.size() == n && options.max_concave_angle_deg > 0;
  const float min_cos = std::cos(options.max_concave_angle_deg * 3.14159265F / 180.0F);
  // A sharp concave crease between neighbours i and j.
  auto crease = [&](std::uint32_t i, std::uint32_t j, float ex, float ey, float ez) {
    const Normal& a = normals[i];
    const Normal& b = normals[j];
    if (a.x * b.x + a.y * b.y + a.z * b.z >= min_cos) return false;  // nearly parallel: smooth
    // (n_i - n_j) . (p_i - p_j), with e = p_j - p_i
    return -((a.x - b.x) * ex + (a.y - b.y) * ey + (a.z - b.z) * ez) < 0;
  };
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
        if (convexity && crease(i, j, ex, ey, ez)) continue;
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
