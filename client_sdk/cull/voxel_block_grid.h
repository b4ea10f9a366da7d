#ifndef POINTCULL_CLIENT_SDK_CULL_VOXEL_BLOCK_GRID_H_
#define POINTCULL_CLIENT_SDK_CULL_VOXEL_BLOCK_GRID_H_

// Voxel lookup in two levels: a hash of 4x4x4-voxel blocks, each a small dense table of voxel
// indices. Consecutive pixels of a frame walk through neighbouring voxels, which share a block, so
// the hash (and its cache misses) is paid per block change rather than per voxel change. The block
// is also the outlier filter's coarse cell, so its point count comes for free.

#include <array>
#include <cstdint>
#include <vector>

#include "pointcull_internal/voxel_index_map.h"

namespace pointcull::detail {

class VoxelBlockGrid {
 public:
  static constexpr std::uint32_t kNotFound = VoxelIndexMap::kNotFound;
  static constexpr int kBlockBits = 2;  // 4 voxels a side
  static constexpr std::uint32_t kBlockVoxels = 1U << (3 * kBlockBits);

  void Clear() {
    blocks_.Clear();
    used_blocks_ = 0;
    voxels_ = 0;
    last_block_key_ = ~0ULL;
  }

  std::uint32_t voxels() const { return voxels_; }
  std::uint32_t blocks() const { return used_blocks_; }

  /// Voxel index for a packed offset key (PackOffsetVoxelKey), inserting when absent; `block`
  /// receives the voxel's block index. Inline up to the block (the binning calls it per run of
  /// points; a call's register saves cost more than the lookup), the hash out of line.
  [[gnu::always_inline]] std::uint32_t FindOrInsert(std::uint64_t key, bool& inserted, std::uint32_t& block) {
    // Each 21-bit field shifted down by kBlockBits, the bits that crossed into the field below
    // masked off: the block's own packed key.
    constexpr int kBits = kVoxelKeyFieldBits;
    constexpr std::uint64_t kField = kVoxelKeyField >> kBlockBits;
    constexpr std::uint64_t kBlockKeyMask = kField | (kField << kBits) | (kField << (2 * kBits));
    const std::uint64_t block_key = (key >> kBlockBits) & kBlockKeyMask;
    if (block_key != last_block_key_) SwitchBlock(block_key);
    block = last_block_;
    constexpr std::uint64_t mask = (1U << kBlockBits) - 1U;
    const auto local = static_cast<std::uint32_t>((((key >> (2 * kBits)) & mask) << (2 * kBlockBits)) |
                                                  (((key >> kBits) & mask) << kBlockBits) | (key & mask));
    std::uint32_t& slot = pool_[last_block_][local];
    inserted = slot == kNotFound;
    if (inserted) slot = voxels_++;
    return slot;
  }

 private:
  [[gnu::noinline]] void SwitchBlock(std::uint64_t block_key) {
    bool new_block = false;
    last_block_ = blocks_.FindOrInsert(block_key, new_block);
    if (new_block) {
      if (last_block_ >= pool_.size()) pool_.emplace_back();
      pool_[last_block_].fill(kNotFound);
      ++used_blocks_;
    }
    last_block_key_ = block_key;
  }

  VoxelIndexMap blocks_;
  std::vector<std::array<std::uint32_t, kBlockVoxels>> pool_;
  std::uint32_t used_blocks_ = 0;
  std::uint32_t voxels_ = 0;
  std::uint64_t last_block_key_ = ~0ULL;
  std::uint32_t last_block_ = 0;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_CULL_VOXEL_BLOCK_GRID_H_
