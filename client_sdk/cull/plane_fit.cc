#include "plane_fit.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "lane4.h"
#include "vector_clones.h"

namespace pointcull::detail {
namespace {

using Plane = std::array<float, 4>;
constexpr int kMinIterations = 25;

// Structure-of-arrays copy of the scoring sample, so the inner loop vectorises: the integer weight
// is masked in rather than branched on.
struct Sample {
  std::vector<float> x, y, z;
  std::vector<std::uint32_t> w;
  std::vector<WeightedPoint> points;  // the same, as points (for the first refinement)
  std::uint64_t total = 0;
};

std::optional<Plane> PlaneThrough(const Sample& s, std::size_t i, std::size_t j, std::size_t k) {
  const float ux = s.x[j] - s.x[i], uy = s.y[j] - s.y[i], uz = s.z[j] - s.z[i];
  const float vx = s.x[k] - s.x[i], vy = s.y[k] - s.y[i], vz = s.z[k] - s.z[i];
  float a = uy * vz - uz * vy, b = uz * vx - ux * vz, c = ux * vy - uy * vx;
  const float n = std::sqrt(a * a + b * b + c * c);
  if (n < 1e-9F) return std::nullopt;
  a /= n;
  b /= n;
  c /= n;
  return Plane{a, b, c, -(a * s.x[i] + b * s.y[i] + c * s.z[i])};
}

POINTCULL_VECTOR_CLONES std::uint64_t Score(const Sample& s, const Plane& pl, float dist) {
  const std::size_t n = s.w.size();
  const float* x = s.x.data();
  const float* y = s.y.data();
  const float* z = s.z.data();
  const std::uint32_t* w = s.w.data();
  // 32-bit, so the loop vectorises in four lanes, not two: the weights are point counts of distinct
  // voxels, which add up to at most the frame's points.
  std::uint32_t score = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const float d = std::fabs(pl[0] * x[i] + pl[1] * y[i] + pl[2] * z[i] + pl[3]);
    score += w[i] & (0U - static_cast<std::uint32_t>(d <= dist));
  }
  return score;
}

// Least-squares plane through the weighted inliers of `plane`, in one pass: first and second
// moments about a reference point (to keep the subtraction well conditioned), then the normal is
// the eigenvector of the covariance's smallest eigenvalue. The inliers are listed first, without a
// branch (which voxels lie on the plane follows no pattern a predictor could learn), then summed.
POINTCULL_VECTOR_CLONES std::optional<Plane> Refine(std::span<const WeightedPoint> points, const Plane& plane, float dist,
                            const Eigen::Vector3d& ref, std::vector<std::uint32_t>& inliers) {
  inliers.resize(points.size());
  std::size_t count = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const WeightedPoint& p = points[i];
    inliers[count] = static_cast<std::uint32_t>(i);
    const bool in = std::fabs(plane[0] * p.x + plane[1] * p.y + plane[2] * p.z + plane[3]) <= dist;
    count += static_cast<std::size_t>(in & (p.weight > 0));
  }
  // The ten sums in three vectors, each term computed as (weight * d) * d exactly as written out
  // term by term, and each sum added to in inlier order: the same bits, in a third of the
  // instructions (two-lane doubles on SSE2 and NEON, four-lane where AVX is on).
  D4 xx_xy_xz_yy{}, yz_zz_x_y{};  // second moments, then s1's x and y
  D2 z_w{};                        // s1's z, the weight
  const D4 ones{1.0, 1.0, 1.0, 1.0};
  for (std::size_t k = 0; k < count; ++k) {
    const WeightedPoint& p = points[inliers[k]];
    const double pw = p.weight;
    const D4 d = D4{p.x, p.y, p.z, 0.0} - D4{ref.x(), ref.y(), ref.z(), 0.0};
    const D4 wd = pw * d;  // weight * dx, dy, dz
    xx_xy_xz_yy += __builtin_shufflevector(wd, wd, 0, 0, 0, 1) * __builtin_shufflevector(d, d, 0, 1, 2, 1);
    // (weight * dy) * dz, (weight * dz) * dz, and weight * dx, dy times one (exact).
    yz_zz_x_y += __builtin_shufflevector(wd, wd, 1, 2, 0, 1) * __builtin_shufflevector(d, ones, 2, 2, 4, 4);
    z_w += D2{wd[2], pw};
  }
  const double w = z_w[1];
  const Eigen::Vector3d s1(yz_zz_x_y[2], yz_zz_x_y[3], z_w[0]);
  Eigen::Matrix3d s2 = Eigen::Matrix3d::Zero();
  s2(0, 0) = xx_xy_xz_yy[0];
  s2(0, 1) = xx_xy_xz_yy[1];
  s2(0, 2) = xx_xy_xz_yy[2];
  s2(1, 1) = xx_xy_xz_yy[3];
  s2(1, 2) = yz_zz_x_y[0];
  s2(2, 2) = yz_zz_x_y[1];
  if (w <= 0) return std::nullopt;
  const Eigen::Vector3d mean = s1 / w;
  Eigen::Matrix3d cov = s2 / w - mean * mean.transpose();
  cov(1, 0) = cov(0, 1);
  cov(2, 0) = cov(0, 2);
  cov(2, 1) = cov(1, 2);
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver(cov);
  if (solver.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector3d n = solver.eigenvectors().col(0).normalized();
  const Eigen::Vector3d centre = mean + ref;
  return Plane{static_cast<float>(n.x()), static_cast<float>(n.y()), static_cast<float>(n.z()),
               static_cast<float>(-n.dot(centre))};
}

}  // namespace

std::optional<Plane> FitDominantPlane(std::span<const WeightedPoint> points,
                                      const PlaneFitOptions& options) {
  // Score hypotheses on an evenly strided sample of the weighted points: deterministic and
  // cache-friendly.
  Sample s;
  const std::size_t want = std::min<std::size_t>(points.size(), std::max(3U, options.sample_size));
  const double stride = want ? static_cast<double>(points.size()) / static_cast<double>(want) : 0;
  for (auto* lane : {&s.x, &s.y, &s.z}) lane->reserve(want);  // a room's 3,000 pushes regrew each a dozen times
  s.w.reserve(want);
  s.points.reserve(want);
  for (std::size_t i = 0; i < want; ++i) {
    const WeightedPoint& p = points[static_cast<std::size_t>(static_cast<double>(i) * stride)];
    if (p.weight == 0) continue;
    s.x.push_back(p.x);
    s.y.push_back(p.y);
    s.z.push_back(p.z);
    s.w.push_back(p.weight);
    s.points.push_back(p);
    s.total += p.weight;
  }
  if (s.w.size() < 3) return std::nullopt;
  std::mt19937_64 rng(options.seed);
  std::uniform_int_distribution<std::size_t> pick(0, s.w.size() - 1);

  std::optional<Plane> best;
  std::uint64_t best_score = 0;
  // Standard adaptive stop: after k hypotheses with best inlier share w, the chance of never having
  // drawn an all-inlier triple is (1 - w^3)^k; stop once it falls below 1e-3.
  int needed = options.iterations;
  for (int it = 0; it < needed; ++it) {
    const auto plane = PlaneThrough(s, pick(rng), pick(rng), pick(rng));
    if (!plane) continue;
    const std::uint64_t score = Score(s, *plane, options.distance);
    if (score <= best_score) continue;
    best_score = score;
    best = plane;
    const double w = static_cast<double>(score) / static_cast<double>(s.total);
    const double miss = 1.0 - w * w * w;
    if (miss <= 0.0) {
      needed = std::min(needed, it + 1);
    } else if (miss < 1.0) {
      const double k = std::log(1e-3) / std::log(miss);
      needed = std::min(needed, std::max(kMinIterations, static_cast<int>(std::ceil(k))));
    }
  }
  if (!best) return std::nullopt;
  const Eigen::Vector3d ref(s.x[0], s.y[0], s.z[0]);
  // Two refinement rounds: the first recentres on the sample's inliers (an even stride of the
  // points: the same plane to well within the distance, for a fifteenth of a room's work), the
  // second settles the tilt on all the inliers.
  std::vector<std::uint32_t> inliers;
  for (int round = 0; round < 2; ++round) {
    auto refined = Refine(round == 0 ? std::span<const WeightedPoint>(s.points) : points, *best, options.distance, ref,
                          inliers);
    if (!refined) break;
    best = refined;
  }
  return best;
}

}  // namespace pointcull::detail
