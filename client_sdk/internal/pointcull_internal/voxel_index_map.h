#ifndef POINTCULL_INTERNAL_VOXEL_INDEX_MAP_H_
#define POINTCULL_INTERNAL_VOXEL_INDEX_MAP_H_

// Not public API (shared by the SDK filter and the service's neighbour search).
// An open-addressing hash map from packed voxel keys to dense indices, cleared in O(1) between
// frames by a generation stamp. It replaces std::unordered_map on the per-point hot path, where the
// node allocations and pointer chasing cost more than the rest of the filter.

#include <cmath>
#include <cstdint>
#include <vector>

namespace pointcull::detail {

inline constexpr std::int32_t kVoxelKeyOffset = 1 << 20;  // +-1,048,575 voxels on each axis
inline constexpr int kVoxelKeyFieldBits = 21;             // a packed key's field per axis: x, y, z
inline constexpr std::uint64_t kVoxelKeyField = (std::uint64_t{1} << kVoxelKeyFieldBits) - 1;

/// False when the voxel coordinates do not fit the 21-bit packed key.
inline bool VoxelInKeyRange(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  auto ok = [](std::int64_t v) { return v > -kVoxelKeyOffset && v < kVoxelKeyOffset; };
  return ok(ix) && ok(iy) && ok(iz);
}

/// Packs coordinates that already carry kVoxelKeyOffset (all in [0, 2^21)).
inline std::uint64_t PackOffsetVoxelKey(std::uint64_t ox, std::uint64_t oy, std::uint64_t oz) {
  return (ox << (2 * kVoxelKeyFieldBits)) | (oy << kVoxelKeyFieldBits) | oz;
}

inline std::uint64_t PackVoxelKey(std::int64_t ix, std::int64_t iy, std::int64_t iz) {
  return PackOffsetVoxelKey(static_cast<std::uint64_t>(ix + kVoxelKeyOffset),
                            static_cast<std::uint64_t>(iy + kVoxelKeyOffset),
                            static_cast<std::uint64_t>(iz + kVoxelKeyOffset));
}

class VoxelIndexMap {
 public:
  static constexpr std::uint32_t kNotFound = 0xFFFFFFFFU;

  /// Forgets every entry (O(1) amortised).
  void Clear() {
    size_ = 0;
    if (++generation_ == 0) {  // wrapped: stamps from 2^32 frames ago could look current
      for (Slot& s : slots_) s.stamp = 0;
      generation_ = 1;
    }
    if (slots_.empty()) Allocate(1U << 14);
  }

  std::uint32_t size() const { return size_; }

  /// The index of `key`, inserting it as index size() when absent.
  std::uint32_t FindOrInsert(std::uint64_t key, bool& inserted) {
    if ((size_ + 1) * 2 > slots_.size()) Grow();
    std::size_t i = SlotOf(key);
    for (;;) {
      Slot& s = slots_[i];
      if (s.stamp != generation_) {
        s = Slot{key, size_, generation_};
        inserted = true;
        return size_++;
      }
      if (s.key == key) {
        inserted = false;
        return s.value;
      }
      i = (i + 1) & mask_;
    }
  }

  std::uint32_t Find(std::uint64_t key) const {
    std::size_t i = SlotOf(key);
    while (slots_[i].stamp == generation_) {
      if (slots_[i].key == key) return slots_[i].value;
      i = (i + 1) & mask_;
    }
    return kNotFound;
  }

 private:
  // Key, value and stamp share one 16-byte slot: a probe touches one cache line, not three.
  struct Slot {
    std::uint64_t key;
    std::uint32_t value;
    std::uint32_t stamp;
  };

  std::size_t SlotOf(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ULL) >> shift_) & mask_;
  }

  void Allocate(std::size_t capacity) {
    slots_.assign(capacity, Slot{0, 0, 0});
    mask_ = capacity - 1;
    shift_ = 64 - static_cast<int>(std::log2(static_cast<double>(capacity)));
  }

  void Grow() {
    std::vector<Slot> old = std::move(slots_);
    const std::uint32_t old_generation = generation_;
    Allocate(old.size() * 2);
    generation_ = 1;
    for (const Slot& s : old) {
      if (s.stamp != old_generation) continue;
      std::size_t i = SlotOf(s.key);
      while (slots_[i].stamp == generation_) i = (i + 1) & mask_;
      slots_[i] = Slot{s.key, s.value, generation_};
    }
  }

  std::vector<Slot> slots_;
  std::size_t mask_ = 0;
  int shift_ = 50;
  std::uint32_t size_ = 0;
  std::uint32_t generation_ = 0;
};

}  // namespace pointcull::detail

#endif  // POINTCULL_INTERNAL_VOXEL_INDEX_MAP_H_
