#ifndef POINTCULL_SERVICE_CORE_SEGMENTER_H_
#define POINTCULL_SERVICE_CORE_SEGMENTER_H_

// Euclidean cluster extraction on a voxelized frame: connected components of the "within
// tolerance" graph, keeping components of min..max points.
//
// With normals, an edge is also cut where two neighbours meet in a sharp concave crease (the local
// convexity test of LCCP, Stein et al. 2014): (n_i - n_j) . (p_i - p_j) < 0 and the normals differ
// by more than max_concave_angle_deg. Objects standing against each other or on each other meet in
// such creases; an object's own edges are convex and its smooth concavities (a bowl's inside) are
// shallow, so they stay connected. Plain Euclidean clustering cannot tell touching objects apart.

#include <cstdint>
#include <vector>

#include "core/covariance_descriptor.h"
#include "core/voxel_neighbourhood.h"

namespace pointcull::service {

struct SegmenterOptions {
  /// Points closer than this join one cluster (capped by the voxel neighbourhood, see
  /// voxel_neighbourhood.h).
  float tolerance_m = 0.015F;
  /// Concave creases sharper than this cut clusters apart (0 = plain Euclidean clustering).
  float max_concave_angle_deg = 35.0F;
  std::uint32_t min_cluster_points = 40;
  std::uint32_t max_cluster_points = 40000;
};

/// Clusters as point index lists, largest first. `neighbours` must have been built with a radius of
/// at least the tolerance; only neighbours within the tolerance are followed.
std::vector<std::vector<std::uint32_t>> ExtractClusters(std::span<const PointXYZRGB> points,
                                                        const Neighbourhood& neighbours,
                                                        const SegmenterOptions& options,
                                                        std::span<const Normal> normals = {});

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_SEGMENTER_H_
