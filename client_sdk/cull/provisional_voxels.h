#ifndef POINTCULL_CLIENT_SDK_CULL_PROVISIONAL_VOXELS_H_
#define POINTCULL_CLIENT_SDK_CULL_PROVISIONAL_VOXELS_H_

// Binning an organized frame without a lookup per voxel: a run of pixels whose voxel is not the one
// above it opens a provisional voxel, and the few voxels a frame enters twice that way (a surface
// seen again rows later, not straight above) are merged once at the end, by sorting the keys.
// Most of a room's runs open a voxel no pixel has entered before; asking a hash table about each
// of them cost more than the rest of the binning (a mispredicted branch or two per run).

#include <cstdint>
#include <span>
#include <vector>

#include "voxel_accumulator.h"

namespace pointcull::detail {

struct ProvisionalMergeScratch {
  std::vector<std::uint64_t> sorted, spare;
  std::vector<std::uint32_t> first_of;  // per provisional voxel: the smallest id with its key
  std::vector<std::uint32_t> block_of;  // per provisional voxel: its block, numbered in sorted order
  std::vector<std::uint32_t> block_points;
  std::vector<std::uint32_t> digit_count;
};

/// Merges provisional voxels (`acc[i]` with packed offset key `keys[i]`, PackOffsetVoxelKey) that
/// share a key into the one with the smallest index, in place: on return acc[0, n) hold the n
/// distinct voxels in the order of their first index, cell_points[v] the points of voxel v's block
/// (VoxelBlockGrid's 4x4x4 voxels, the outlier filter's cell), and, when given, voxel_of[i]
/// provisional voxel i's voxel. Returns n.
std::size_t MergeProvisionalVoxels(std::span<const std::uint64_t> keys, std::span<VoxelAccumulator> acc,
                                   ProvisionalMergeScratch& scratch, std::vector<std::uint32_t>& cell_points,
                                   std::vector<std::uint32_t>* voxel_of);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_CULL_PROVISIONAL_VOXELS_H_
