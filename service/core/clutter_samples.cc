#include "core/clutter_samples.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/normals.h"
#include "core/voxel_neighbourhood.h"

namespace pointcull::service {
namespace {

// Voxel edge and normal radius of the server's pipeline (frame_pipeline.h's defaults).
constexpr float kVoxel = 0.01F, kNormalRadius = 0.02F;

std::vector<Normal> NormalsOf(std::span<const PointXYZRGB> points) {
  return EstimateNormals(points, FindNeighbours(points, kVoxel, kNormalRadius));
}

}  // namespace

std::optional<LogVector> FragmentDescriptor(std::span<const PointXYZRGB> object, std::mt19937_64& rng,
                                            const DescriptorSettings& settings, std::size_t min_points) {
  if (object.size() < min_points) return std::nullopt;
  // Normals over the whole object, as the server computes them over the whole frame.
  const std::vector<Normal> normals = NormalsOf(object);
  std::uniform_real_distribution<float> angle(0.0F, 6.2831853F), keep(0.25F, 0.65F), tilt(-0.5F, 0.5F);
  const float a = angle(rng);
  float dir[3] = {std::cos(a), tilt(rng), std::sin(a)};  // mostly across the image, some up or down
  const float length = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (float& c : dir) c /= length;
  std::vector<float> along(object.size());
  for (std::size_t i = 0; i < object.size(); ++i) {
    along[i] = object[i].x * dir[0] + object[i].y * dir[1] + object[i].z * dir[2];
  }
  std::vector<float> sorted = along;
  const auto cut = static_cast<std::size_t>(keep(rng) * static_cast<float>(sorted.size() - 1));
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(cut), sorted.end());
  const float plane = sorted[cut];
  std::vector<std::uint32_t> kept;
  for (std::size_t i = 0; i < object.size(); ++i) {
    if (along[i] <= plane) kept.push_back(static_cast<std::uint32_t>(i));
  }
  if (kept.size() < min_points) return std::nullopt;
  return DescribeCluster(object, normals, kept, settings);
}

LogVector MergeDescriptor(std::span<const PointXYZRGB> a, std::span<const PointXYZRGB> b,
                          const DescriptorSettings& settings) {
  // Camera frame: x right, y down (the support is at the largest y), z forward.
  auto bounds = [](std::span<const PointXYZRGB> p, float& min_x, float& max_x, float& max_y, double& mean_z) {
    min_x = 1e9F, max_x = -1e9F, max_y = -1e9F, mean_z = 0;
    for (const auto& q : p) {
      min_x = std::min(min_x, q.x), max_x = std::max(max_x, q.x), max_y = std::max(max_y, q.y);
      mean_z += q.z;
    }
    mean_z /= static_cast<double>(std::max<std::size_t>(1, p.size()));
  };
  float a_min_x = 0, a_max_x = 0, a_max_y = 0, b_min_x = 0, b_max_x = 0, b_max_y = 0;
  double a_z = 0, b_z = 0;
  bounds(a, a_min_x, a_max_x, a_max_y, a_z);
  bounds(b, b_min_x, b_max_x, b_max_y, b_z);
  const float dx = a_max_x - b_min_x, dy = a_max_y - b_max_y, dz = static_cast<float>(a_z - b_z);
  std::vector<PointXYZRGB> both(a.begin(), a.end());
  for (PointXYZRGB q : b) {
    q.x += dx, q.y += dy, q.z += dz;
    both.push_back(q);
  }
  const std::vector<Normal> normals = NormalsOf(both);
  std::vector<std::uint32_t> all(both.size());
  std::iota(all.begin(), all.end(), 0U);
  return DescribeCluster(both, normals, all, settings);
}

}  // namespace pointcull::service
