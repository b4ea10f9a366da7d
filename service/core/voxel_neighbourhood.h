#ifndef POINTCULL_SERVICE_CORE_VOXEL_NEIGHBOURHOOD_H_
#define POINTCULL_SERVICE_CORE_VOXEL_NEIGHBOURHOOD_H_

// Fixed-radius neighbours of a voxelized cloud without a kd-tree. Frames arrive voxelized at a known
// resolution (about one point per voxel), so a point's neighbours within one voxel edge or so lie in
// its voxel and the 26 around it: 27 hash probes a point instead of a tree descent. The radius is
// capped at what those voxels hold (sqrt(3) voxel edges from the voxel, at least one edge).

#include <cstdint>
#include <span>
#include <vector>

#include "pointcull/point_cloud.h"

namespace pointcull::service {

/// Neighbour lists in compressed rows: the neighbours of point i are
/// neighbours[offsets[i] .. offsets[i + 1]) (the point itself excluded).
struct Neighbourhood {
  std::vector<std::uint32_t> offsets;
  std::vector<std::uint32_t> neighbours;

  std::span<const std::uint32_t> Of(std::size_t i) const {
    return {neighbours.data() + offsets[i], neighbours.data() + offsets[i + 1]};
  }
};

/// Neighbours within `radius` metres among the 27 voxels (edge `voxel` metres) around each point.
/// Points whose voxel or a neighbouring one lies off the packed key's grid (beyond ~2^20 voxel edges
/// from the origin: 10 km at 1 cm) get none. Each list runs voxel by voxel in (dx, dy, dz) order.
/// Thread-safety: pure function.
Neighbourhood FindNeighbours(std::span<const PointXYZRGB> points, float voxel, float radius);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_VOXEL_NEIGHBOURHOOD_H_
