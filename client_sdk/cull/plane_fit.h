#ifndef POINTCULL_CLIENT_SDK_CULL_PLANE_FIT_H_
#define POINTCULL_CLIENT_SDK_CULL_PLANE_FIT_H_

// RANSAC for the dominant plane of a set of weighted points (voxel centroids weighted by their point
// counts, so the plane that holds the most *points* wins, as it would on the raw frame).

#include <array>
#include <cstdint>
#include <optional>
#include <span>

namespace pointcull::detail {

struct WeightedPoint {
  float x, y, z;
  std::uint32_t weight;
};

struct PlaneFitOptions {
  float distance = 0.015F;
  int iterations = 150;
  std::uint32_t sample_size = 3000;  // hypotheses are scored on this many points
  std::uint64_t seed = 1;
};

/// The plane (a, b, c, d), unit normal, refined by least squares on its inliers, or nothing when
/// there are fewer than 3 non-collinear points.
std::optional<std::array<float, 4>> FitDominantPlane(std::span<const WeightedPoint> points,
                                                     const PlaneFitOptions& options);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_CULL_PLANE_FIT_H_
