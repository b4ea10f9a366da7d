#ifndef POINTCULL_CLIENT_SDK_CULL_VOXEL_ACCUMULATOR_H_
#define POINTCULL_CLIENT_SDK_CULL_VOXEL_ACCUMULATOR_H_

#include <cstdint>

#include "lane4.h"

namespace pointcull::detail {

/// A voxel's sums: coordinates as a vector (lane 3 zero), colours and the point count as integers.
struct alignas(16) VoxelAccumulator {
  F4 sum;
  std::uint32_t sr, sg, sb, count;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_CULL_VOXEL_ACCUMULATOR_H_
