#include "core/surface_patches.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <unordered_map>

namespace pointcull::service {
namespace {

constexpr std::uint32_t kNone = 0xFFFFFFFFU;

float Dot(const Normal& a, const Normal& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }

float Distance2(const PointXYZRGB& a, const PointXYZRGB& b) {
  const float dx = a.x - b.x, dy = a.y - b.y, dz = a.z - b.z;
  return dx * dx + dy * dy + dz * dz;
}

// Breadth-first from the points in `queue` (each already on a face): a touching neighbour j of i
// that is on no face yet joins i's face when joins(i, j), and spreads it further when spreads(j).
template <typename Joins, typename Spreads>
void Spread(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours, float tolerance2,
            std::vector<std::uint32_t>& queue, std::vector<std::uint32_t>& face, Joins joins, Spreads spreads) {
  for (std::size_t head = 0; head < queue.size(); ++head) {
    const std::uint32_t i = queue[head];
    for (std::uint32_t j : neighbours.Of(i)) {
      if (face[j] != kNone || Distance2(points[i], points[j]) > tolerance2 || !joins(i, j)) continue;
      face[j] = face[i];
      if (spreads(j)) queue.push_back(j);
    }
  }
}

// Smooth faces by curvature-gated region growing; returns the face of every point.
std::vector<std::uint32_t> GrowFaces(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours,
                                     std::span<const Normal> normals, std::span<const float> curvature,
                                     const SurfacePatchOptions& options, std::uint32_t& face_count) {
  const std::size_t n = points.size();
  const float t2 = options.tolerance_m * options.tolerance_m;
  const float min_cos = std::cos(options.smooth_angle_deg * 3.14159265F / 180.0F);
  const auto smooth = [&](std::uint32_t i, std::uint32_t j) { return Dot(normals[i], normals[j]) >= min_cos; };
  const auto flat = [&](std::uint32_t j) { return curvature[j] <= options.max_growing_curvature; };
  const auto always = [](auto...) { return true; };
  std::vector<std::uint32_t> order(n);
  std::iota(order.begin(), order.end(), 0U);
  // Flattest seeds first: a face starts in the middle of a surface, not on its edge.
  std::stable_sort(order.begin(), order.end(),
                   [&](std::uint32_t a, std::uint32_t b) { return curvature[a] < curvature[b]; });
  std::vector<std::uint32_t> face(n, kNone);
  std::vector<std::uint32_t> queue;
  face_count = 0;
  for (std::uint32_t seed : order) {
    if (!flat(seed)) break;  // the rest are creases and noise
    if (face[seed] != kNone) continue;
    face[seed] = face_count++;
    queue.assign(1, seed);
    Spread(points, neighbours, t2, queue, face, smooth, flat);
  }
  // What no face reached (crease points whose neighbours all turned too sharply, noise) joins the
  // face of a touching point, nearest faces first (a breadth-first pass from every face at once).
  queue.clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    if (face[i] != kNone) queue.push_back(i);
  }
  Spread(points, neighbours, t2, queue, face, always, always);
  // Islands of such points alone become faces of their own.
  for (std::uint32_t seed = 0; seed < n; ++seed) {
    if (face[seed] != kNone) continue;
    face[seed] = face_count++;
    queue.assign(1, seed);
    Spread(points, neighbours, t2, queue, face, always, always);
  }
  return face;
}

std::int64_t CellKey(std::uint32_t face, const PointXYZRGB& p, float inverse_edge) {
  // 16 bits a coordinate (cells of 3 cm cover +-980 m), the face above them.
  const auto c = [&](float v) {
    return static_cast<std::int64_t>(static_cast<std::int32_t>(std::floor(v * inverse_edge)) & 0xFFFF);
  };
  return (static_cast<std::int64_t>(face) << 48) | (c(p.x) << 32) | (c(p.y) << 16) | c(p.z);
}

}  // namespace

PatchGraph BuildSurfacePatches(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours,
                               std::span<const Normal> normals, std::span<const float> curvature,
                               const SurfacePatchOptions& options) {
  PatchGraph graph;
  const std::size_t n = points.size();
  if (n == 0) return graph;
  std::uint32_t faces = 0;
  const std::vector<std::uint32_t> face = GrowFaces(points, neighbours, normals, curvature, options, faces);

  const float inverse_edge = 1.0F / options.patch_size_m;
  std::unordered_map<std::int64_t, std::uint32_t> patch_of_cell;
  patch_of_cell.reserve(n / 4 + 16);
  graph.patch_of_point.resize(n);
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto [it, added] =
        patch_of_cell.try_emplace(CellKey(face[i], points[i], inverse_edge), static_cast<std::uint32_t>(graph.patches.size()));
    if (added) {
      graph.patches.emplace_back();
      graph.patches.back().face = face[i];
    }
    graph.patch_of_point[i] = it->second;
    graph.patches[it->second].indices.push_back(i);
  }
  for (SurfacePatch& patch : graph.patches) {
    double cx = 0, cy = 0, cz = 0;
    double nx = 0, ny = 0, nz = 0, flat_nx = 0, flat_ny = 0, flat_nz = 0, r = 0, g = 0, b = 0;
    std::size_t flat = 0;
    for (std::uint32_t i : patch.indices) {
      cx += points[i].x, cy += points[i].y, cz += points[i].z;
      r += points[i].r, g += points[i].g, b += points[i].b;
      nx += normals[i].x, ny += normals[i].y, nz += normals[i].z;
      if (curvature[i] <= options.max_growing_curvature) {
        flat_nx += normals[i].x, flat_ny += normals[i].y, flat_nz += normals[i].z;
        ++flat;
      }
    }
    const double count = static_cast<double>(patch.indices.size());
    patch.centroid = {static_cast<float>(cx / count), static_cast<float>(cy / count), static_cast<float>(cz / count)};
    patch.colour = {static_cast<float>(r / count / 255), static_cast<float>(g / count / 255),
                    static_cast<float>(b / count / 255)};
    if (flat > 0) nx = flat_nx, ny = flat_ny, nz = flat_nz;
    const double length = std::sqrt(nx * nx + ny * ny + nz * nz);
    patch.normal = length > 0 ? std::array<float, 3>{static_cast<float>(nx / length), static_cast<float>(ny / length),
                                                     static_cast<float>(nz / length)}
                              : std::array<float, 3>{0, 0, -1};
  }

  // Contacts: every touching point pair across two patches, counted once per ordered pair.
  const float t2 = options.tolerance_m * options.tolerance_m;
  std::vector<std::uint64_t> pairs;
  for (std::uint32_t i = 0; i < n; ++i) {
    const std::uint32_t a = graph.patch_of_point[i];
    for (std::uint32_t j : neighbours.Of(i)) {
      const std::uint32_t b = graph.patch_of_point[j];
      if (a >= b || Distance2(points[i], points[j]) > t2) continue;
      pairs.push_back((static_cast<std::uint64_t>(a) << 32) | b);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  for (std::size_t k = 0; k < pairs.size();) {
    std::size_t end = k;
    while (end < pairs.size() && pairs[end] == pairs[k]) ++end;
    graph.contacts.push_back(PatchContact{static_cast<std::uint32_t>(pairs[k] >> 32),
                                          static_cast<std::uint32_t>(pairs[k] & 0xFFFFFFFFU),
                                          static_cast<std::uint32_t>(end - k)});
    k = end;
  }
  return graph;
}

}  // namespace pointcull::service
