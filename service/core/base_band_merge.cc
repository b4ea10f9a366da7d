#include "core/base_band_merge.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "core/cluster_joins.h"
#include "core/plane_frame.h"

namespace pointcull::service {
namespace {

double Cross(const std::array<double, 2>& o, const std::array<double, 2>& a, const std::array<double, 2>& b) {
  return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0]);
}


// Andrew's monotone chain on points sorted and without repeats.
std::vector<std::array<double, 2>> MonotoneChain(const std::vector<std::array<double, 2>>& points) {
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

}  // namespace

std::vector<std::array<double, 2>> ConvexHull(std::vector<std::array<double, 2>> points) {
  if (points.size() > 64) {
    // Akl-Toussaint: the points extreme along x, y, x + y and x - y span a polygon whose strict
    // inside holds no hull vertex; on an object's footprint that is most points, which then skip
    // the sort (a room's large clusters: thousands of points each).
    constexpr std::array<std::array<double, 2>, 8> kDirections{
        {{1, 0}, {0, 1}, {-1, 0}, {0, -1}, {1, 1}, {1, -1}, {-1, -1}, {-1, 1}}};
    auto along = [](const std::array<double, 2>& d, const std::array<double, 2>& p) { return d[0] * p[0] + d[1] * p[1]; };
    std::array<std::size_t, 8> extreme{};
    for (std::size_t i = 1; i < points.size(); ++i) {
      for (std::size_t k = 0; k < kDirections.size(); ++k) {
        if (along(kDirections[k], points[i]) > along(kDirections[k], points[extreme[k]])) extreme[k] = i;
      }
    }
    std::vector<std::array<double, 2>> corners;
    for (const std::size_t i : extreme) corners.push_back(points[i]);
    std::sort(corners.begin(), corners.end());
    corners.erase(std::unique(corners.begin(), corners.end()), corners.end());
    const std::vector<std::array<double, 2>> polygon = MonotoneChain(corners);
    if (polygon.size() >= 3) {
      auto strictly_inside = [&](const std::array<double, 2>& p) {
        for (std::size_t i = 0; i < polygon.size(); ++i) {
          if (Cross(polygon[i], polygon[(i + 1) % polygon.size()], p) <= 0) return false;
        }
        return true;
      };
      points.erase(std::remove_if(points.begin(), points.end(), strictly_inside), points.end());
    }
  }
  std::sort(points.begin(), points.end());
  points.erase(std::unique(points.begin(), points.end()), points.end());
  return MonotoneChain(points);
}

Footprint::Footprint(std::vector<std::array<double, 2>> hull) : hull_(std::move(hull)) {
  if (hull_.size() < 3) return;
  for (std::size_t i = 0; i < hull_.size(); ++i) {
    const auto& a = hull_[i];
    const auto& b = hull_[(i + 1) % hull_.size()];
    const double length = std::hypot(b[0] - a[0], b[1] - a[1]);
    if (length <= 0) continue;
    const double nx = (b[1] - a[1]) / length, ny = -(b[0] - a[0]) / length;  // outward: the hull is CCW
    edges_.push_back({nx, ny, nx * a[0] + ny * a[1]});
  }
}

double Footprint::Outside(const std::array<double, 2>& p) const {
  if (hull_.empty()) return std::numeric_limits<double>::infinity();
  if (hull_.size() < 3) {  // a point or a segment: its distance
    const auto& a = hull_.front();
    const auto& b = hull_.back();
    const double dx = b[0] - a[0], dy = b[1] - a[1], length2 = dx * dx + dy * dy;
    const double t = length2 > 0 ? std::clamp(((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / length2, 0.0, 1.0) : 0.0;
    return std::hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
  }
  double outside = -std::numeric_limits<double>::infinity();
  for (const auto& e : edges_) outside = std::max(outside, e[0] * p[0] + e[1] * p[1] - e[2]);
  return outside;
}

bool Footprint::Within(const std::array<double, 2>& p, double margin) const {
  if (hull_.size() < 3) return Outside(p) <= margin;
  for (const auto& e : edges_) {  // out past one edge's line is out: no need for the others
    if (e[0] * p[0] + e[1] * p[1] - e[2] > margin) return false;
  }
  return true;
}

std::size_t JoinBaseBands(std::span<const PointXYZRGB> points, const std::array<float, 4>& plane,
                          const BaseBandOptions& options, std::vector<std::vector<std::uint32_t>>& clusters) {
  if (!options.enabled || clusters.size() < 2) return 0;
  const PlaneFrame frame = MakePlaneFrame(plane);
  // Per cluster its top above the plane and its box seen from above, in one pass.
  struct Extent {
    float top = -std::numeric_limits<float>::infinity();
    double min_u = std::numeric_limits<double>::infinity(), min_v = min_u, max_u = -min_u, max_v = -min_u;
  };
  std::vector<Extent> extent(clusters.size());
  bool any_band = false;
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    Extent& e = extent[c];
    for (const std::uint32_t i : clusters[c]) {
      e.top = std::max(e.top, frame.Height(points[i]));
      const auto q = frame.InPlane(points[i]);
      e.min_u = std::min(e.min_u, q[0]), e.max_u = std::max(e.max_u, q[0]);
      e.min_v = std::min(e.min_v, q[1]), e.max_v = std::max(e.max_v, q[1]);
    }
    any_band = any_band || e.top <= options.band_top_m;
  }
  if (!any_band) return 0;
  auto is_band = [&](std::size_t c) { return extent[c].top <= options.band_top_m; };
  const double margin = options.footprint_margin_m;
  auto boxes_meet = [&](const Extent& a, const Extent& b) {
    return a.min_u <= b.max_u + margin && b.min_u <= a.max_u + margin && a.min_v <= b.max_v + margin &&
           b.min_v <= a.max_v + margin;
  };

  // Footprints (hulls) only of the taller clusters whose box meets a band's, once each.
  std::vector<std::optional<Footprint>> footprint(clusters.size());
  std::vector<std::array<double, 2>> flat;
  auto footprint_of = [&](std::size_t c) -> const Footprint& {
    if (!footprint[c]) {
      flat.clear();
      for (const std::uint32_t i : clusters[c]) flat.push_back(frame.InPlane(points[i]));
      footprint[c].emplace(ConvexHull(flat));
    }
    return *footprint[c];
  };

  ClusterJoins joins(clusters.size());
  std::vector<std::array<double, 2>> band_points;
  for (std::size_t b = 0; b < clusters.size(); ++b) {
    if (!is_band(b)) continue;
    band_points.clear();
    for (const std::uint32_t i : clusters[b]) band_points.push_back(frame.InPlane(points[i]));
    std::size_t best = clusters.size(), best_inside = 0;
    for (std::size_t c = 0; c < clusters.size(); ++c) {  // larger clusters first: ties go to them
      if (is_band(c) || !boxes_meet(extent[b], extent[c])) continue;
      const Footprint& under = footprint_of(c);
      std::size_t inside = 0;
      for (const auto& p : band_points) inside += under.Within(p, margin) ? 1 : 0;
      if (inside > best_inside) best = c, best_inside = inside;
    }
    if (best < clusters.size() &&
        static_cast<double>(best_inside) >= options.min_inside_fraction * static_cast<double>(band_points.size())) {
      joins.Join(b, best);
    }
  }
  joins.Apply(clusters);
  return joins.joins();
}

}  // namespace pointcull::service
