#ifndef POINTCULL_SERVICE_CORE_CONVEXITY_SEGMENTER_H_
#define POINTCULL_SERVICE_CORE_CONVEXITY_SEGMENTER_H_

// Objects as the convexly connected parts of the surface-patch graph (surface_patches.h): the
// criterion of LCCP (Stein et al., CVPR 2014) on our own patches of the 1 cm voxel graph.
//
// Why: objects that touch (a box on a box, a mug against a box) meet in concave creases, while an
// object's own edges are convex and its concavities (a bowl's inside) are shallow. Two touching
// patches stay together when the connection is convex, (n_a - n_b) . (c_a - c_b) > 0, or when their
// normals differ by less than concave_tolerance_deg (and they are no step apart, which LCCP's
// smoothness check also refuses); a convex verdict is refused where the line
// between the centroids runs almost along the planes' intersection (LCCP's sanity criterion: then
// the two could as well be side by side as over an edge). Segments smaller than
// min_segment_points are noise or crease slivers and join the segment they touch most.

#include <cstdint>
#include <span>
#include <vector>

#include "core/occlusion_gaps.h"
#include "core/surface_patches.h"

namespace pointcull::service {

/// When two touching patches belong together.
struct ConnectionRule {
  /// Concave connections with normals apart by more than this cut.
  float concave_tolerance_deg = 10.0F;
  bool sanity_criterion = true;
  /// Patches whose normals agree (within concave_tolerance_deg) but whose centroids lie this far
  /// apart along the normals are a step, not one surface: a box's top beside a lower tin's lid.
  /// 0: no step test.
  float max_step_m = 0.006F;
};

struct ConvexitySegmenterOptions {
  SurfacePatchOptions patches;
  /// Between patches of different faces: a crease between faces is where objects meet.
  ConnectionRule between_faces{15.0F, true, 0.006F};
  /// Within one smooth face, where concavity is the object's shape (a bowl's inside).
  ConnectionRule within_face{40.0F, true, 0.006F};
  /// Touching segments whose mean colours lie closer than this (Euclidean, 0..1 a channel) join
  /// whatever their connection: the parts of one object meeting in a concave crease (a wing on a
  /// fuselage) are often one colour, two objects less often. 0: colour is no cue.
  float colour_join_distance = 0.0F;
  /// Patches that do not touch only because a nearer surface hides the gap between them
  /// (occlusion_gaps.h) are tested as if they touched, on the between-faces rule.
  OcclusionGapOptions occlusion;
  /// A segment smaller than this fraction of the neighbour it touches most joins it: a part hanging
  /// off an object at a concave joint (a wing on a fuselage, a handle on a mug). 0: never.
  float attached_part_ratio = 0.15F;
  /// Segments with fewer points join the one they touch most (if they touch one).
  std::uint32_t min_segment_points = 30;
  std::uint32_t min_cluster_points = 40;
  std::uint32_t max_cluster_points = 40000;
};

/// Clusters as point index lists, largest first (as ExtractClusters). `normals` and `curvature`
/// are EstimateNormals' for `points`. Thread-safety: pure function.
std::vector<std::vector<std::uint32_t>> SegmentByConvexity(std::span<const PointXYZRGB> points,
                                                           const Neighbourhood& neighbours,
                                                           std::span<const Normal> normals,
                                                           std::span<const float> curvature,
                                                           const ConvexitySegmenterOptions& options);

/// The connection test alone, for two patches (centroids and unit normals).
bool ConvexlyConnected(const std::array<float, 3>& centroid_a, const std::array<float, 3>& normal_a,
                       const std::array<float, 3>& centroid_b, const std::array<float, 3>& normal_b,
                       const ConnectionRule& rule);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_CONVEXITY_SEGMENTER_H_
