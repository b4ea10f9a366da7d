#include "core/occlusion_gaps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>

namespace pointcull::service {
namespace {

using Vec = std::array<float, 3>;

float Distance2(const Vec& a, const Vec& b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

Vec Position(const PointXYZRGB& p) { return {p.x, p.y, p.z}; }

Vec NearestTo(std::span<const PointXYZRGB> points, const std::vector<std::uint32_t>& indices, const Vec& to) {
  float best = std::numeric_limits<float>::infinity();
  Vec nearest = to;
  for (std::uint32_t i : indices) {
    const Vec p = Position(points[i]);
    if (const float d2 = Distance2(p, to); d2 < best) best = d2, nearest = p;
  }
  return nearest;
}

// Nearest depth images larger than this are coarsened: a wide-angle sensor must not cost memory.
constexpr float kMaxImageCells = 1 << 20;
// Points the image holds: in front of the sensor by a centimetre, within 84 degrees of its axis
// (tangent 10). A frame from the network may hold anything finite; these bounds keep the image's
// extent, and so its size and every cell index, finite.
constexpr float kNearest = 0.01F, kMaxTangent = 10.0F;

bool InImage(float x, float y, float z) {
  return z >= kNearest && std::abs(x) <= kMaxTangent * z && std::abs(y) <= kMaxTangent * z;
}

std::uint64_t CellKey(int x, int y, int z) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(x) & 0x1FFFFFU) << 42) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(y) & 0x1FFFFFU) << 21) |
         (static_cast<std::uint64_t>(static_cast<std::uint32_t>(z) & 0x1FFFFFU));
}

}  // namespace

SightLines::SightLines(std::span<const PointXYZRGB> points, std::span<const std::uint32_t> owner, float cell)
    : cell_(cell) {
  float u_min = std::numeric_limits<float>::infinity(), v_min = u_min, u_max = -u_min, v_max = -u_min;
  for (const PointXYZRGB& p : points) {
    if (!InImage(p.x, p.y, p.z)) continue;
    const float u = p.x / p.z, v = p.y / p.z;
    u_min = std::min(u_min, u), u_max = std::max(u_max, u);
    v_min = std::min(v_min, v), v_max = std::max(v_max, v);
  }
  if (!(u_min <= u_max) || !(cell_ > 0)) return;
  while ((u_max - u_min) / cell_ * ((v_max - v_min) / cell_) > kMaxImageCells) cell_ *= 2;
  u0_ = u_min, v0_ = v_min;
  width_ = static_cast<int>((u_max - u_min) / cell_) + 1;
  height_ = static_cast<int>((v_max - v_min) / cell_) + 1;
  const std::size_t cells = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);
  nearest_.assign(cells, std::numeric_limits<float>::infinity());
  owner_.assign(cells, 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointXYZRGB& p = points[i];
    if (!InImage(p.x, p.y, p.z)) continue;
    const int x = std::clamp(static_cast<int>((p.x / p.z - u0_) / cell_), 0, width_ - 1);
    const int y = std::clamp(static_cast<int>((p.y / p.z - v0_) / cell_), 0, height_ - 1);
    const std::size_t k = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
    if (p.z < nearest_[k]) nearest_[k] = p.z, owner_[k] = owner[i];
  }
}

bool SightLines::HiddenByAnother(const Vec& p, float margin, std::uint32_t a, std::uint32_t b) const {
  if (nearest_.empty() || !InImage(p[0], p[1], p[2])) return false;
  const float u = (p[0] / p[2] - u0_) / cell_, v = (p[1] / p[2] - v0_) / cell_;
  if (!(u >= 0 && v >= 0 && u < static_cast<float>(width_) && v < static_cast<float>(height_))) return false;
  const int cx = static_cast<int>(u), cy = static_cast<int>(v);
  const float limit = p[2] - margin;
  for (int y = std::max(0, cy - 1); y <= std::min(height_ - 1, cy + 1); ++y) {
    for (int x = std::max(0, cx - 1); x <= std::min(width_ - 1, cx + 1); ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
      if (nearest_[k] < limit && owner_[k] != a && owner_[k] != b) return true;
    }
  }
  return false;
}

bool SightLines::AnotherNearerAround(const Vec& p, float angle, float depth, std::uint32_t owner) const {
  if (nearest_.empty() || !InImage(p[0], p[1], p[2])) return false;
  const int reach = static_cast<int>(std::min(angle / cell_, 64.0F)) + 1;
  const int cx = static_cast<int>(std::floor((p[0] / p[2] - u0_) / cell_));
  const int cy = static_cast<int>(std::floor((p[1] / p[2] - v0_) / cell_));
  for (int y = std::max(0, cy - reach); y <= std::min(height_ - 1, cy + reach); ++y) {
    for (int x = std::max(0, cx - reach); x <= std::min(width_ - 1, cx + reach); ++x) {
      const std::size_t k = static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) + static_cast<std::size_t>(x);
      if (nearest_[k] < depth && owner_[k] != owner) return true;
    }
  }
  return false;
}

std::vector<std::pair<std::uint32_t, std::uint32_t>> PatchesAcrossOcclusions(
    std::span<const PointXYZRGB> points, const PatchGraph& graph, std::span<const std::uint32_t> segment_of_patch,
    float step_m, const OcclusionGapOptions& options,
    const std::function<bool(std::uint32_t, std::uint32_t)>& connects) {
  std::vector<std::pair<std::uint32_t, std::uint32_t>> out;
  const std::size_t patches = graph.patches.size();
  if (!(options.max_gap_m > 0) || patches < 2 || !(step_m > 0)) return out;

  std::vector<float> radius(patches, 0);
  float largest_radius = 0;
  for (std::size_t k = 0; k < patches; ++k) {
    const SurfacePatch& patch = graph.patches[k];
    float r2 = 0;
    for (std::uint32_t i : patch.indices) r2 = std::max(r2, Distance2(Position(points[i]), patch.centroid));
    radius[k] = std::sqrt(r2);
    largest_radius = std::max(largest_radius, radius[k]);
  }
  std::vector<std::uint32_t> segment_of_point(points.size(), 0xFFFFFFFFU);
  for (std::size_t k = 0; k < patches; ++k) {
    for (std::uint32_t i : graph.patches[k].indices) segment_of_point[i] = segment_of_patch[k];
  }
  const SightLines sight(points, segment_of_point, options.sight_cell);
  const float spacing = step_m / 2, clearance = 0.6F * step_m;

  // A patch can end a hidden gap only where another segment is seen just beside it (within its
  // radius and the first sample's reach), nearer than the patch by the margin. Most patches of a
  // frame are nowhere near such an edge; only those that are are paired.
  std::vector<std::uint32_t> edge_patches;
  for (std::uint32_t k = 0; k < patches; ++k) {
    const Vec& c = graph.patches[k].centroid;
    const float beside = radius[k] + clearance + spacing;
    if (c[2] > 0 &&
        sight.AnotherNearerAround(c, beside / c[2], c[2] - options.depth_margin_m, segment_of_patch[k])) {
      edge_patches.push_back(k);
    }
  }
  if (edge_patches.size() < 2) return out;

  // Each patch's touching patches (CSR): a few each, scanned faster than a hash is probed.
  std::vector<std::uint32_t> contact_offsets(patches + 1, 0), contacts_of(graph.contacts.size());
  for (const PatchContact& c : graph.contacts) ++contact_offsets[c.a + 1];
  for (std::size_t k = 0; k < patches; ++k) contact_offsets[k + 1] += contact_offsets[k];
  {
    std::vector<std::uint32_t> fill(contact_offsets.begin(), contact_offsets.end() - 1);
    for (const PatchContact& c : graph.contacts) contacts_of[fill[c.a]++] = c.b;
  }
  const auto touching = [&](std::uint32_t a, std::uint32_t b) {  // a < b
    const auto first = contacts_of.begin() + contact_offsets[a], last = contacts_of.begin() + contact_offsets[a + 1];
    return std::find(first, last, b) != last;
  };

  // Their centroids hashed on cells as wide as the farthest two patches can be and still qualify.
  const float reach = options.max_gap_m + 2 * largest_radius;
  // (Clamped: a frame may hold any finite coordinate, and a float beyond int's range may not be cast.)
  const auto cell_of = [&](float x) { return static_cast<int>(std::clamp(std::floor(x / reach), -1e9F, 1e9F)); };
  // What the pair test reads first, kept together in the cells (the patches' own arrays are far
  // apart in memory, and this loop visits hundreds of neighbours per patch).
  struct Entry {
    std::uint32_t patch, segment;
    Vec centroid;
    float radius;
  };
  std::unordered_map<std::uint64_t, std::vector<Entry>> cells;
  for (std::uint32_t k : edge_patches) {
    const Vec& c = graph.patches[k].centroid;
    cells[CellKey(cell_of(c[0]), cell_of(c[1]), cell_of(c[2]))].push_back(Entry{k, segment_of_patch[k], c, radius[k]});
  }

  const float max_gap2 = options.max_gap_m * options.max_gap_m;
  // Segments already joined by the pairs found so far (transitively): a further pair between them
  // would change nothing, so it is not looked for.
  std::vector<std::uint32_t> joined(patches);
  for (std::uint32_t k = 0; k < patches; ++k) joined[k] = k;
  const auto root = [&](std::uint32_t x) {
    while (joined[x] != x) x = joined[x] = joined[joined[x]];
    return x;
  };
  for (std::uint32_t a : edge_patches) {
    const Vec& ca = graph.patches[a].centroid;
    const std::uint32_t sa = segment_of_patch[a];
    const float ra = radius[a];
    const int x = cell_of(ca[0]), y = cell_of(ca[1]), z = cell_of(ca[2]);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells.find(CellKey(x + dx, y + dy, z + dz));
          if (it == cells.end()) continue;
          // Lists are in patch order: only the patches after a (each pair once).
          const auto& list = it->second;
          const auto after_a = std::upper_bound(list.begin(), list.end(), a,
                                                [](std::uint32_t p, const Entry& e) { return p < e.patch; });
          for (auto next = after_a; next != list.end(); ++next) {
            const std::uint32_t b = next->patch, sb = next->segment;
            if (sa == sb) continue;
            const float bound = ra + next->radius + options.max_gap_m;
            const Vec& cb = next->centroid;
            if (Distance2(ca, cb) > bound * bound || root(sa) == root(sb)) continue;
            // A cheap first look: the line of sight to the middle of the two centres must be hidden too.
            const auto between = [&](float f) {
              return Vec{ca[0] + f * (cb[0] - ca[0]), ca[1] + f * (cb[1] - ca[1]), ca[2] + f * (cb[2] - ca[2])};
            };
            if (!sight.HiddenByAnother(between(0.5F), options.depth_margin_m, sa, sb)) continue;
            if (touching(a, b) || !connects(a, b)) continue;
            // The gap: from a's point nearest b's centroid to b's point nearest that one (linear,
            // not the exact nearest pair: a patch is a few centimetres across), sampled along the line.
            const Vec p = NearestTo(points, graph.patches[a].indices, graph.patches[b].centroid);
            const Vec q = NearestTo(points, graph.patches[b].indices, p);
            const float gap2 = Distance2(p, q);
            if (gap2 > max_gap2) continue;
            const float gap = std::sqrt(gap2);
            int samples = 0;
            bool hidden = true;
            for (float t = clearance; hidden && t <= gap - clearance; t += spacing, ++samples) {
              const float f = t / gap;
              hidden = sight.HiddenByAnother({p[0] + f * (q[0] - p[0]), p[1] + f * (q[1] - p[1]), p[2] + f * (q[2] - p[2])},
                                             options.depth_margin_m, sa, sb);
            }
            if (hidden && samples > 0) {
              out.emplace_back(a, b);
              joined[root(sa)] = root(sb);
            }
          }
        }
      }
    }
  }
  return out;
}

}  // namespace pointcull::service
