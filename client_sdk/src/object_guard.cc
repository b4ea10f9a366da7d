#include "pointcull/object_guard.h"

#include <array>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace pointcull {
namespace {

// 21 bits per axis: +-1 million cells, +-30 km at 3 cm.
std::uint64_t CellKey(std::int64_t x, std::int64_t y, std::int64_t z) {
  constexpr std::int64_t kBias = 1 << 20;
  constexpr std::uint64_t kMask = (1u << 21) - 1;
  return ((static_cast<std::uint64_t>(x + kBias) & kMask) << 42) |
         ((static_cast<std::uint64_t>(y + kBias) & kMask) << 21) | (static_cast<std::uint64_t>(z + kBias) & kMask);
}

}  // namespace

struct ObjectCounter::Buffers {
  std::unordered_map<std::uint64_t, std::uint32_t> cell_to_set;  // occupied cell -> a voxel in it
  std::vector<std::uint32_t> parent;                              // union-find over cells' voxels
  std::vector<std::uint64_t> points_in_set;
  std::vector<std::array<std::int64_t, 3>> cells;
  std::vector<std::uint32_t> kept;  // voxels with finite coordinates, in order

  std::uint32_t Find(std::uint32_t x) {
    while (parent[x] != x) {
      parent[x] = parent[parent[x]];  // path halving
      x = parent[x];
    }
    return x;
  }
  void Join(std::uint32_t a, std::uint32_t b) {
    a = Find(a);
    b = Find(b);
    if (a != b) parent[a] = b;
  }
};

ObjectCounter::ObjectCounter(const ObjectGuardOptions& options)
    : options_(options), buffers_(std::make_unique<Buffers>()) {}
ObjectCounter::~ObjectCounter() = default;
ObjectCounter::ObjectCounter(ObjectCounter&&) noexcept = default;
ObjectCounter& ObjectCounter::operator=(ObjectCounter&&) noexcept = default;

std::uint32_t ObjectCounter::Count(const PointCloud& voxels, const std::vector<std::uint32_t>& voxel_points) {
  Buffers& b = *buffers_;
  const auto n = static_cast<std::uint32_t>(voxels.points.size());
  b.cell_to_set.clear();
  b.cell_to_set.reserve(n);
  b.parent.resize(n);
  std::iota(b.parent.begin(), b.parent.end(), 0u);
  b.cells.resize(n);
  const double inverse = 1.0 / options_.link_m;
  std::vector<std::uint32_t>& kept = b.kept;
  kept.clear();
  const bool weighted = voxel_points.size() == voxels.points.size();
  for (std::uint32_t i = 0; i < n; ++i) {
    const PointXYZRGB& p = voxels.points[i];
    if (!p.IsFinite()) continue;
    b.cells[i] = {static_cast<std::int64_t>(std::floor(p.x * inverse)), static_cast<std::int64_t>(std::floor(p.y * inverse)),
                  static_cast<std::int64_t>(std::floor(p.z * inverse))};
    auto [it, fresh] = b.cell_to_set.emplace(CellKey(b.cells[i][0], b.cells[i][1], b.cells[i][2]), i);
    if (!fresh) b.Join(i, it->second);
    kept.push_back(i);
  }
  // Each occupied cell joins its occupied neighbours; half of the 26 suffice, as every pair of
  // neighbours is then seen from one side.
  for (const auto& [key, voxel] : b.cell_to_set) {
    const auto& c = b.cells[voxel];
    for (int dx = 0; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          if (dx == 0 && (dy < 0 || (dy == 0 && dz <= 0))) continue;
          const auto it = b.cell_to_set.find(CellKey(c[0] + dx, c[1] + dy, c[2] + dz));
          if (it != b.cell_to_set.end()) b.Join(voxel, it->second);
        }
      }
    }
  }
  b.points_in_set.assign(n, 0);
  for (std::uint32_t i : kept) b.points_in_set[b.Find(i)] += weighted ? voxel_points[i] : 1;
  std::uint32_t objects = 0;
  for (std::uint32_t i : kept) {
    if (b.parent[i] == i && b.points_in_set[i] >= options_.min_points) ++objects;
  }
  return objects;
}

}  // namespace pointcull
