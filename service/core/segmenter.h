#ifndef POINTCULL_SERVICE_CORE_SEGMENTER_H_
#define POINTCULL_SERVICE_CORE_SEGMENTER_H_

// Euclidean cluster extraction on a voxelized frame: connected components of the "within
// tolerance" graph, keeping components of min..max points.

#include <cstdint>
#include <vector>

#include "service/core/voxel_neighbourhood.h"

namespace pointcull::service {

struct SegmenterOptions {
  /// Points closer than this join one cluster (capped by the voxel neighbourhood, see
  /// voxel_neighbourhood.h).
  float tolerance_m = 0.02F;
  std::uint32_t min_cluster_points = 40;
  std::uint32_t max_cluster_points = 40000;
};

/// Clusters as point index lists, largest first. `neighbours` must have been built with a radius of
/// at least the tolerance; only neighbours within the tolerance are followed.
std::vector<std::vector<std::uint32_t>> ExtractClusters(std::span<const PointXYZRGB> points,
                                                        const Neighbourhood& neighbours,
                                                        const SegmenterOptions& options);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_SEGMENTER_H_
