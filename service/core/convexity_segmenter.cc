#include "core/convexity_segmenter.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace pointcull::service {
namespace {

constexpr float kDegrees = 180.0F / 3.14159265F;

using Vec = std::array<float, 3>;

float Dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec Minus(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec Cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

class DisjointSets {
 public:
  explicit DisjointSets(std::size_t n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0U); }
  std::uint32_t Find(std::uint32_t x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }
  void Join(std::uint32_t a, std::uint32_t b) {
    a = Find(a), b = Find(b);
    if (a != b) parent_[std::max(a, b)] = std::min(a, b);
  }

 private:
  std::vector<std::uint32_t> parent_;
};

// One pass over the segments the convexity left: touching ones of nearly one mean colour join
// (decided on the colours before any of these joins, so the order of contacts does not matter).
void JoinSameColouredSegments(const PatchGraph& graph, float distance, DisjointSets& segments) {
  const std::size_t patches = graph.patches.size();
  std::vector<std::array<double, 4>> colour(patches, {0, 0, 0, 0});  // r, g, b sums and points
  for (std::uint32_t p = 0; p < patches; ++p) {
    const auto& patch = graph.patches[p];
    const double n = static_cast<double>(patch.indices.size());
    auto& c = colour[segments.Find(p)];
    for (int k = 0; k < 3; ++k) c[static_cast<std::size_t>(k)] += patch.colour[static_cast<std::size_t>(k)] * n;
    c[3] += n;
  }
  std::vector<std::pair<std::uint32_t, std::uint32_t>> joins;
  for (const PatchContact& contact : graph.contacts) {
    const std::uint32_t a = segments.Find(contact.a), b = segments.Find(contact.b);
    if (a == b) continue;
    double d2 = 0;
    for (std::size_t k = 0; k < 3; ++k) {
      const double d = colour[a][k] / colour[a][3] - colour[b][k] / colour[b][3];
      d2 += d * d;
    }
    if (d2 < static_cast<double>(distance) * distance) joins.emplace_back(a, b);
  }
  for (const auto& [a, b] : joins) segments.Join(a, b);
}

// Each segment's size and, per pair of touching segments, the point pairs between them.
struct SegmentContacts {
  std::vector<std::uint32_t> size;
  std::vector<std::pair<std::uint64_t, std::uint32_t>> between;  // (a << 32 | b, pairs), a != b, sorted
};

SegmentContacts ContactsBetweenSegments(const PatchGraph& graph, DisjointSets& segments) {
  SegmentContacts out;
  out.size.assign(graph.patches.size(), 0);
  for (std::uint32_t p = 0; p < graph.patches.size(); ++p) {
    out.size[segments.Find(p)] += static_cast<std::uint32_t>(graph.patches[p].indices.size());
  }
  for (const PatchContact& c : graph.contacts) {
    const std::uint32_t a = segments.Find(c.a), b = segments.Find(c.b);
    if (a == b) continue;
    out.between.emplace_back((std::uint64_t{a} << 32) | b, c.pairs);
    out.between.emplace_back((std::uint64_t{b} << 32) | a, c.pairs);
  }
  std::sort(out.between.begin(), out.between.end());
  return out;
}

// One pass: each segment for which joins(its size, that neighbour's size) holds joins the touching
// segment it shares most point pairs with (sizes and neighbours as before the pass). Returns
// whether any segment joined another.
template <typename Joins>
bool JoinToStrongestNeighbour(const PatchGraph& graph, DisjointSets& segments, Joins joins) {
  const SegmentContacts contacts = ContactsBetweenSegments(graph, segments);
  std::vector<std::pair<std::uint32_t, std::uint32_t>> chosen;
  const auto& between = contacts.between;
  for (std::size_t k = 0; k < between.size();) {
    const auto part = static_cast<std::uint32_t>(between[k].first >> 32);
    std::uint32_t best = part, best_pairs = 0;
    while (k < between.size() && static_cast<std::uint32_t>(between[k].first >> 32) == part) {
      const std::uint64_t key = between[k].first;
      std::uint32_t pairs = 0;
      for (; k < between.size() && between[k].first == key; ++k) pairs += between[k].second;
      if (pairs > best_pairs) best_pairs = pairs, best = static_cast<std::uint32_t>(key);
    }
    if (best != part && joins(contacts.size[part], contacts.size[best])) chosen.emplace_back(part, best);
  }
  bool joined = false;
  for (const auto& [part, whole] : chosen) {
    joined = joined || segments.Find(part) != segments.Find(whole);
    segments.Join(part, whole);
  }
  return joined;
}

}  // namespace

bool ConvexlyConnected(const Vec& centroid_a, const Vec& normal_a, const Vec& centroid_b, const Vec& normal_b,
                       const ConnectionRule& rule) {
  const float cos_normals = std::clamp(Dot(normal_a, normal_b), -1.0F, 1.0F);
  const float normal_angle = std::acos(cos_normals) * kDegrees;
  Vec d = Minus(centroid_a, centroid_b);
  const float length = std::sqrt(Dot(d, d));
  if (length <= 0) return true;
  if (normal_angle < rule.concave_tolerance_deg) {
    if (rule.max_step_m <= 0) return true;
    Vec mean{normal_a[0] + normal_b[0], normal_a[1] + normal_b[1], normal_a[2] + normal_b[2]};
    const float mean_length = std::sqrt(Dot(mean, mean));
    return mean_length <= 0 || std::abs(Dot(d, mean)) / mean_length <= rule.max_step_m;
  }
  for (float& c : d) c /= length;
  if (Dot(Minus(normal_a, normal_b), d) <= 0) return false;  // concave beyond the tolerance
  if (!rule.sanity_criterion) return true;
  // LCCP's singular configuration: the centroids' line nearly along the planes' intersection.
  // The allowed angle to it grows with the angle between the normals (a sigmoid from 0 to 60
  // degrees centred at 25), as in Stein et al.
  Vec s = Cross(normal_a, normal_b);
  const float s_length = std::sqrt(Dot(s, s));
  if (s_length <= 1e-6F) return true;
  for (float& c : s) c /= s_length;
  const float to_intersection = std::acos(std::min(1.0F, std::abs(Dot(d, s)))) * kDegrees;
  const float threshold = 60.0F / (1.0F + std::exp(-0.25F * (normal_angle - 25.0F)));
  return to_intersection >= threshold;
}

std::vector<std::vector<std::uint32_t>> SegmentByConvexity(std::span<const PointXYZRGB> points,
                                                           const Neighbourhood& neighbours,
                                                           std::span<const Normal> normals,
                                                           std::span<const float> curvature,
                                                           const ConvexitySegmenterOptions& options) {
  const PatchGraph graph = BuildSurfacePatches(points, neighbours, normals, curvature, options.patches);
  const std::size_t patches = graph.patches.size();
  DisjointSets segments(patches);
  for (const PatchContact& c : graph.contacts) {
    const SurfacePatch& a = graph.patches[c.a];
    const SurfacePatch& b = graph.patches[c.b];
    const ConnectionRule& rule = a.face == b.face ? options.within_face : options.between_faces;
    if (ConvexlyConnected(a.centroid, a.normal, b.centroid, b.normal, rule)) {
      segments.Join(c.a, c.b);
    }
  }

  // Pieces of one surface that a nearer object cuts apart (occlusion_gaps.h): the same test.
  if (options.occlusion.max_gap_m > 0) {
    std::vector<std::uint32_t> segment_of_patch(patches);
    for (std::uint32_t p = 0; p < patches; ++p) segment_of_patch[p] = segments.Find(p);
    const auto connects = [&](std::uint32_t a, std::uint32_t b) {
      const SurfacePatch& pa = graph.patches[a];
      const SurfacePatch& pb = graph.patches[b];
      return ConvexlyConnected(pa.centroid, pa.normal, pb.centroid, pb.normal, options.between_faces);
    };
    for (const auto& [a, b] : PatchesAcrossOcclusions(points, graph, segment_of_patch, options.patches.tolerance_m,
                                                      options.occlusion, connects)) {
      segments.Join(a, b);
    }
  }

  if (options.colour_join_distance > 0) JoinSameColouredSegments(graph, options.colour_join_distance, segments);
  // A part hanging off an object at a concave joint joins it (one pass).
  if (options.attached_part_ratio > 0) {
    JoinToStrongestNeighbour(graph, segments, [&](std::uint32_t part, std::uint32_t whole) {
      return static_cast<float>(part) < options.attached_part_ratio * static_cast<float>(whole);
    });
  }

  // Small segments (noise, crease slivers) join the neighbour they share most point pairs with, in
  // passes until none is left that touches another.
  while (JoinToStrongestNeighbour(graph, segments, [&](std::uint32_t part, std::uint32_t) {
    return part < options.min_segment_points;
  })) {
  }

  std::vector<std::vector<std::uint32_t>> clusters;
  std::vector<std::uint32_t> cluster_of_root(patches, 0xFFFFFFFFU);
  for (std::uint32_t p = 0; p < patches; ++p) {
    const std::uint32_t root = segments.Find(p);
    if (cluster_of_root[root] == 0xFFFFFFFFU) {
      cluster_of_root[root] = static_cast<std::uint32_t>(clusters.size());
      clusters.emplace_back();
    }
    auto& cluster = clusters[cluster_of_root[root]];
    cluster.insert(cluster.end(), graph.patches[p].indices.begin(), graph.patches[p].indices.end());
  }
  std::erase_if(clusters, [&](const auto& c) {
    return c.size() < options.min_cluster_points || c.size() > options.max_cluster_points;
  });
  for (auto& c : clusters) std::sort(c.begin(), c.end());
  std::stable_sort(clusters.begin(), clusters.end(), [](const auto& a, const auto& b) { return a.size() > b.size(); });
  return clusters;
}

}  // namespace pointcull::service
