#include "core/rim_merge.h"

#include "core/cluster_joins.h"
#include "core/plane_frame.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace pointcull::service {
namespace {

struct Rim {
  float top = 0;
  std::vector<std::array<double, 2>> points;  // in the plane's 2D coordinates
  RimCircle circle;
};

}  // namespace

RimCircle FitCircle(std::span<const std::array<double, 2>> points) {
  RimCircle out;
  if (points.size() < 3) return out;
  // Centred first, for conditioning: x^2 + y^2 + a x + b y + c = 0 in the centred coordinates.
  double mu = 0, mv = 0;
  for (const auto& p : points) mu += p[0], mv += p[1];
  mu /= static_cast<double>(points.size());
  mv /= static_cast<double>(points.size());
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const auto& p : points) {
    const Eigen::Vector3d row(p[0] - mu, p[1] - mv, 1.0);
    normal += row * row.transpose();
    rhs -= row * (row[0] * row[0] + row[1] * row[1]);
  }
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(normal);
  if (lu.rank() < 3) return out;
  const Eigen::Vector3d s = lu.solve(rhs);
  const double cu = -s[0] / 2, cv = -s[1] / 2, r2 = cu * cu + cv * cv - s[2];
  if (!(r2 > 0) || !std::isfinite(r2)) return out;
  out.centre_u = cu + mu;
  out.centre_v = cv + mv;
  out.radius = std::sqrt(r2);
  double squares = 0;
  for (const auto& p : points) {
    const double d = std::hypot(p[0] - out.centre_u, p[1] - out.centre_v) - out.radius;
    squares += d * d;
  }
  out.rms = std::sqrt(squares / static_cast<double>(points.size()));
  out.valid = true;
  return out;
}

std::size_t MergeClustersSharingARim(std::span<const PointXYZRGB> points, const std::array<float, 4>& plane,
                                     const RimMergeOptions& options,
                                     std::vector<std::vector<std::uint32_t>>& clusters) {
  if (!options.enabled || clusters.size() < 2) return 0;
  const PlaneFrame frame = MakePlaneFrame(plane);
  auto height = [&](const PointXYZRGB& p) { return frame.Height(p); };
  std::vector<Rim> rims(clusters.size());
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    Rim& rim = rims[c];
    rim.top = -std::numeric_limits<float>::infinity();
    for (const std::uint32_t i : clusters[c]) rim.top = std::max(rim.top, height(points[i]));
    for (const std::uint32_t i : clusters[c]) {
      const PointXYZRGB& p = points[i];
      if (height(p) < rim.top - options.rim_band_m) continue;
      rim.points.push_back(frame.InPlane(p));
    }
    if (rim.points.size() >= options.min_rim_points) rim.circle = FitCircle(rim.points);
  }

  ClusterJoins joins(clusters.size());
  auto agrees = [&](const RimCircle& part, double joint_radius) {
    return part.valid && std::abs(part.radius - joint_radius) <= options.max_radius_disagreement * joint_radius;
  };
  std::vector<std::array<double, 2>> both;
  for (std::size_t a = 0; a < clusters.size(); ++a) {
    for (std::size_t b = a + 1; b < clusters.size(); ++b) {
      const Rim& ra = rims[a];
      const Rim& rb = rims[b];
      if (!ra.circle.valid || !rb.circle.valid || std::abs(ra.top - rb.top) > options.max_top_difference_m) continue;
      both.assign(ra.points.begin(), ra.points.end());
      both.insert(both.end(), rb.points.begin(), rb.points.end());
      const RimCircle joint = FitCircle(both);
      if (!joint.valid || joint.rms > options.max_rms_m || joint.radius > options.max_radius_m ||
          !agrees(ra.circle, joint.radius) || !agrees(rb.circle, joint.radius)) {
        continue;
      }
      joins.Join(a, b);
    }
  }
  joins.Apply(clusters);
  return joins.joins();
}

}  // namespace pointcull::service
