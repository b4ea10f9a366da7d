#include "core/voxel_neighbourhood.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "pointcull_internal/voxel_index_map.h"

namespace pointcull::service {
namespace {

// A frame from the network may hold any finite coordinate; a double beyond int64's range may not
// be cast (undefined behaviour), so far points are clamped to cells far beyond any real scene.
std::int64_t CellIndex(float coordinate, double inverse_edge) {
  return static_cast<std::int64_t>(std::clamp(std::floor(coordinate * inverse_edge), -1e15, 1e15));
}

constexpr std::uint64_t kPastTheEnd = std::numeric_limits<std::uint64_t>::max();
constexpr std::size_t kSentinels = 4;

// The occupied voxels in key order, each with the run of its points in `members`.
struct VoxelRuns {
  std::vector<std::uint64_t> keys;  // followed by kSentinels x kPastTheEnd
  std::vector<std::uint32_t> start;  // into members; one more than voxels
  std::vector<std::uint32_t> members;
  std::size_t size() const { return start.size() - 1; }
};

// A voxel's 26 neighbours come from 9 columns (x+dx, y+dy), three cells of each (z-1..z+1). In the
// packed key's order (x, then y, then z) those three are consecutive, and translating every voxel by
// one (dx, dy, -1) keeps that order: so visiting the voxels in key order, each column's first
// candidate only moves forward, and 9 cursors find all neighbours in one merge-like sweep instead of
// 27 hash probes a voxel. The cursors' steps and the up-to-three cells are taken without branches
// (the steps are short and irregular, and mispredicted branches cost more than the work).
std::vector<std::uint32_t> NeighbourVoxels(const VoxelRuns& voxels, std::vector<std::uint32_t>& offsets) {
  const std::size_t nv = voxels.size();
  const std::uint64_t* keys = voxels.keys.data();
  std::vector<std::uint32_t> out(27 * nv + 3);
  offsets.assign(nv + 1, 0);
  std::array<std::size_t, 9> cursor{};
  std::size_t pos = 0;
  // The key's fields carry kVoxelKeyOffset (voxel_index_map.h): a neighbour's key is the voxel's
  // plus or minus one in a field, and every neighbour cell fits the key when each field is within
  // one of neither end.
  constexpr std::uint64_t kField = (1ULL << 21) - 1;
  auto inner = [](std::uint64_t f) { return f >= 2 && f <= kField - 1; };
  for (std::size_t v = 0; v < nv; ++v) {
    const std::uint64_t key = keys[v];
    // Only voxels whose every neighbour cell fits the key have neighbours (as points off the grid).
    if (inner(key >> 42) && inner((key >> 21) & kField) && inner(key & kField)) {
      std::size_t d = 0;
      for (std::int64_t dx = -1; dx <= 1; ++dx) {
        for (std::int64_t dy = -1; dy <= 1; ++dy, ++d) {
          const std::uint64_t lower = key + static_cast<std::uint64_t>(dx * (1LL << 42) + dy * (1LL << 21) - 1);
          const std::uint64_t upper = lower + 2;  // z + 1 in the same column
          std::size_t u = cursor[d];
          u += keys[u] < lower;  // the sentinels stop every cursor
          u += keys[u] < lower;
          while (keys[u] < lower) ++u;
          cursor[d] = u;
          const auto u32 = static_cast<std::uint32_t>(u);
          out[pos] = u32, out[pos + 1] = u32 + 1, out[pos + 2] = u32 + 2;
          pos += static_cast<std::size_t>(keys[u] <= upper) + (keys[u + 1] <= upper) + (keys[u + 2] <= upper);
        }
      }
    }
    offsets[v + 1] = static_cast<std::uint32_t>(pos);
  }
  out.resize(pos);
  return out;
}

}  // namespace

Neighbourhood FindNeighbours(std::span<const PointXYZRGB> points, float voxel, float radius) {
  const std::size_t n = points.size();
  const double inv = 1.0 / static_cast<double>(voxel);
  struct Keyed {
    std::uint64_t key;
    std::uint32_t index;
  };
  std::vector<Keyed> sorted;
  sorted.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const PointXYZRGB& p = points[i];
    const std::array<std::int64_t, 3> c{CellIndex(p.x, inv), CellIndex(p.y, inv), CellIndex(p.z, inv)};
    // Points off the key's grid have no neighbours and are nobody's.
    if (detail::VoxelInKeyRange(c[0], c[1], c[2])) {
      sorted.push_back(Keyed{detail::PackVoxelKey(c[0], c[1], c[2]), static_cast<std::uint32_t>(i)});
    }
  }
  std::sort(sorted.begin(), sorted.end(), [](const Keyed& a, const Keyed& b) { return a.key < b.key; });

  constexpr std::uint32_t kNoVoxel = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t> voxel_of_point(n, kNoVoxel);
  VoxelRuns voxels;
  voxels.members.reserve(sorted.size());
  for (std::size_t s = 0; s < sorted.size(); ++s) {
    if (voxels.keys.empty() || voxels.keys.back() != sorted[s].key) {
      voxels.keys.push_back(sorted[s].key);
      voxels.start.push_back(static_cast<std::uint32_t>(s));
    }
    voxels.members.push_back(sorted[s].index);
    voxel_of_point[sorted[s].index] = static_cast<std::uint32_t>(voxels.keys.size() - 1);
  }
  voxels.start.push_back(static_cast<std::uint32_t>(sorted.size()));
  voxels.keys.insert(voxels.keys.end(), kSentinels, kPastTheEnd);
  std::vector<std::uint32_t> around_offsets;
  const std::vector<std::uint32_t> around = NeighbourVoxels(voxels, around_offsets);

  // Every candidate is written and kept only when it is another point within the radius, so the
  // buffer holds the candidates of one point beyond what is kept.
  Neighbourhood out;
  out.offsets.resize(n + 1);
  out.neighbours.resize(std::max<std::size_t>(n * 12, 64));
  std::size_t kept = 0;
  const float r2 = radius * radius;
  for (std::size_t i = 0; i < n; ++i) {
    out.offsets[i] = static_cast<std::uint32_t>(kept);
    const std::uint32_t v = voxel_of_point[i];
    if (v == kNoVoxel) continue;
    const PointXYZRGB& p = points[i];
    const std::uint32_t first = around_offsets[v], last = around_offsets[v + 1];
    std::size_t candidates = 0;
    for (std::uint32_t a = first; a < last; ++a) candidates += voxels.start[around[a] + 1] - voxels.start[around[a]];
    if (kept + candidates > out.neighbours.size()) out.neighbours.resize(2 * (kept + candidates));
    std::uint32_t* dst = out.neighbours.data();
    for (std::uint32_t a = first; a < last; ++a) {
      const std::uint32_t u = around[a];
      for (std::uint32_t s = voxels.start[u]; s < voxels.start[u + 1]; ++s) {
        const std::uint32_t j = voxels.members[s];
        const PointXYZRGB& q = points[j];
        const float ex = q.x - p.x, ey = q.y - p.y, ez = q.z - p.z;
        dst[kept] = j;
        kept += static_cast<std::size_t>((ex * ex + ey * ey + ez * ez <= r2) & (j != i));
      }
    }
  }
  out.offsets[n] = static_cast<std::uint32_t>(kept);
  out.neighbours.resize(kept);
  return out;
}

}  // namespace pointcull::service
