#include "core/base_band_merge.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/cluster_joins.h"
#include "core/plane_frame.h"

namespace pointcull::service {
namespace {

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}

}  // namespace

std::vector<std::array<double, 2>> ConvexHull(std::vector<std::array<double, 2>> points) {
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  std::vector<std::array<double, 2>> hull(2 * points.size());
  std::size_t k = 0;
  for (const auto& p : points) {  // lower chain
    while (k >= 2 && Cross(hull[k - 2], hull[k - 1], p) <= 0) --k;
    hull[k++] = p;
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {  // upper chain
    while (k >= lower && Cross(hull[k - 2], hull[k - 1], points[i]) <= 0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);  // the last point is the first
  return hull;
}

double OutsideDistance(std::span<const std::array<double, 2>> hull, const std::array<double, 2>& p) {
  if (hull.empty()) return std::numeric_limits<double>::infinity();
  if (hull.size() < 3) {  // a point or a segment (a flat face seen edge-on from above): its distance
    const auto& a = hull.front();
    const auto& b = hull.back();
    const double dx = b[0] - a[0], dy = b[1] - a[1], length2 = dx * dx + dy * dy;
    const double t = length2 > 0 ? std::clamp(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2, 0.0, 1.0) : 0.0;
    return std::hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
  }
  double outside = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < hull.size(); ++i) {
    const auto& a = hull[i];
    const auto& b = hull[(i + 1) % hull.size()];
    const double length = std::hypot(b[0] - a[0], b[1] - a[1]);
    if (length <= 0) continue;
    // Counter-clockwise: the inside is on the left, so a negative cross product is outside.
    outside = std::max(outside, -Cross(a, b, p) / length);
  }
  return outside;
}

std::size_t JoinBaseBands(std::span<const PointXYZRGB> points, const std::array<float, 4>& plane,
                          const BaseBandOptions& options, std::vector<std::vector<std::uint32_t>>& clusters) {
  if (!options.enabled || clusters.size() < 2) return 0;
  const PlaneFrame frame = MakePlaneFrame(plane);
  std::vector<bool> band(clusters.size());
  bool any_band = false;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    float top = -std::numeric_limits<float>::infinity();
    for (const std::uint32_t i : clusters[c]) top = std::max(top, frame.Height(points[i]));
    band[c] = top <= options.band_top_m;
    any_band = any_band || band[c];
  }
  if (!any_band) return 0;

  // Footprints of the taller segments, made only when a band needs them.
  std::vector<std::vector<std::array<double, 2>>> footprint(clusters.size());
  std::vector<std::array<double, 2>> flat;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    if (band[c]) continue;
    flat.clear();
    for (const std::uint32_t i : clusters[c]) flat.push_back(frame.InPlane(points[i]));
    footprint[c] = ConvexHull(flat);
  }

  ClusterJoins joins(clusters.size());
  for (std::size_t b = 0; b < clusters.size(); ++b) {
    if (!band[b]) continue;
    flat.clear();
    for (const std::uint32_t i : clusters[b]) flat.push_back(frame.InPlane(points[i]));
    std::size_t best = clusters.size(), best_inside = 0;
    for (std::size_t c = 0; c < clusters.size(); ++c) {  // larger clusters first: ties go to them
      if (band[c] || footprint[c].empty()) continue;
      std::size_t inside = 0;
      for (const auto& p : flat) inside += OutsideDistance(footprint[c], p) <= options.footprint_margin_m ? 1 : 0;
      if (inside > best_inside) best = c, best_inside = inside;
    }
    if (best < clusters.size() &&
        static_cast<double>(best_inside) >= options.min_inside_fraction * static_cast<double>(flat.size())) {
      joins.Join(b, best);
    }
  }
  joins.Apply(clusters);
  return joins.joins();
}

}  // namespace pointcull::service
