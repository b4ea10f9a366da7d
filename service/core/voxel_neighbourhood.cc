#include "core/voxel_neighbourhood.h"

#include <algorithm>
#include <cmath>

#include "pointcull_internal/voxel_index_map.h"

namespace pointcull::service {
namespace {

// A frame from the network may hold any finite coordinate; a double beyond int64's range may not
// be cast (undefined behaviour), so far points are clamped to cells far beyond any real scene.
std::int64_t CellIndex(float coordinate, double inverse_edge) {
  return static_cast<std::int64_t>(std::clamp(std::floor(coordinate * inverse_edge), -1e15, 1e15));
}

}  // namespace

Neighbourhood FindNeighbours(std::span<const PointXYZRGB> points, float voxel, float radius) {
  const std::size_t n = points.size();
  const double inv = 1.0 / static_cast<double>(voxel);
  struct Keyed {
    std::int64_t x, y, z;
    std::uint32_t index;
  };
  std::vector<Keyed> keyed(n);
  for (std::size_t i = 0; i < n; ++i) {
    const PointXYZRGB& p = points[i];
    keyed[i] = Keyed{CellIndex(p.x, inv), CellIndex(p.y, inv), CellIndex(p.z, inv), static_cast<std::uint32_t>(i)};
  }
  // Voxels in key order, each with the run of its points.
  auto key_of = [](const Keyed& k) { return detail::PackVoxelKey(k.x, k.y, k.z); };
  std::vector<Keyed> sorted = keyed;
  std::sort(sorted.begin(), sorted.end(),
            [&](const Keyed& a, const Keyed& b) { return key_of(a) < key_of(b); });
  detail::VoxelIndexMap map;
  map.Clear();
  std::vector<std::uint32_t> voxel_start;  // into `sorted`
  for (std::size_t i = 0; i < n; ++i) {
    if (!detail::VoxelInKeyRange(sorted[i].x, sorted[i].y, sorted[i].z)) continue;
    bool inserted = false;
    map.FindOrInsert(key_of(sorted[i]), inserted);
    if (inserted) voxel_start.push_back(static_cast<std::uint32_t>(i));
  }
  voxel_start.push_back(static_cast<std::uint32_t>(n));

  Neighbourhood out;
  out.offsets.reserve(n + 1);
  out.neighbours.reserve(n * 10);
  out.offsets.push_back(0);
  const float r2 = radius * radius;
  for (std::size_t i = 0; i < n; ++i) {
    const Keyed& k = keyed[i];
    const PointXYZRGB& p = points[i];
    if (detail::VoxelInKeyRange(k.x, k.y, k.z) && detail::VoxelInKeyRange(k.x + 1, k.y + 1, k.z + 1) &&
        detail::VoxelInKeyRange(k.x - 1, k.y - 1, k.z - 1)) {
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            const std::uint32_t v = map.Find(detail::PackVoxelKey(k.x + dx, k.y + dy, k.z + dz));
            if (v == detail::VoxelIndexMap::kNotFound) continue;
            for (std::uint32_t s = voxel_start[v]; s < voxel_start[v + 1]; ++s) {
              const std::uint32_t j = sorted[s].index;
              if (j == i) continue;
              const PointXYZRGB& q = points[j];
              const float ex = q.x - p.x, ey = q.y - p.y, ez = q.z - p.z;
              if (ex * ex + ey * ey + ez * ez <= r2) out.neighbours.push_back(j);
            }
          }
        }
      }
    }
    out.offsets.push_back(static_cast<std::uint32_t>(out.neighbours.size()));
  }
  return out;
}

}  // namespace pointcull::service
