#ifndef POINTCULL_SCENE_ENTROPY_H_
#define POINTCULL_SCENE_ENTROPY_H_

/// \file
/// Scene entropy (the paper's Eq. 2 / Algorithm 1): H = -sum_i (d_i/d_t) log(d_i/d_t) over the point
/// counts d_i of the occupied voxels, d_t = sum_i d_i. Uniform occupancy of N voxels gives log N;
/// a single voxel gives 0.

#include <cstdint>
#include <span>

#include "pointcull/export.h"

namespace pointcull {

enum class LogBase {
  kNats,  ///< natural log (default; thresholds in this SDK are in nats)
  kBits,  ///< log2
};

/// Entropy of `voxel_counts` (zeros are ignored). 0 for no points. With `parallel`, the sum is an
/// OpenMP reduction (worth it only for large grids; the result can differ in the last bits).
/// Thread-safety: pure function.
POINTCULL_EXPORT double SceneEntropy(std::span<const std::uint32_t> voxel_counts, LogBase base = LogBase::kNats,
                                     bool parallel = false);

}  // namespace pointcull

#endif  // POINTCULL_SCENE_ENTROPY_H_
