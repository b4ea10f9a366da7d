#ifndef POINTCULL_CLIENT_SDK_WIRE_MORTON_H_
#define POINTCULL_CLIENT_SDK_WIRE_MORTON_H_

// Morton (z-order) codes of voxel coordinates: sorted codes list an octree's leaves depth-first,
// so neighbours in the list are neighbours in space, and a code's top bits name its ancestors.

#include <algorithm>
#include <array>
#include <cstdint>
#include <vector>

#include "uninitialized_vector.h"

namespace pointcull::detail {

inline constexpr int kMortonMaxDepth = 21;  // 3 * 21 = 63 bits

constexpr std::uint64_t MortonSpread(std::uint64_t v) {
  // Inserts two zero bits between each of the low 21 bits.
  v &= 0x1FFFFF;
  v = (v | (v << 32)) & 0x1F00000000FFFFULL;
  v = (v | (v << 16)) & 0x1F0000FF0000FFULL;
  v = (v | (v << 8)) & 0x100F00F00F00F00FULL;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ULL;
  v = (v | (v << 2)) & 0x1249249249249249ULL;
  return v;
}

namespace morton_internal {
// MortonSpread of every byte: three table lookups per coordinate instead of five shift-mask steps.
inline constexpr auto kSpreadByte = [] {
  std::array<std::uint32_t, 256> t{};
  for (std::uint32_t v = 0; v < 256; ++v) t[v] = static_cast<std::uint32_t>(MortonSpread(v));
  return t;
}();
inline std::uint64_t SpreadByTable(std::uint32_t v) {
  return std::uint64_t{kSpreadByte[v & 0xFF]} | (std::uint64_t{kSpreadByte[(v >> 8) & 0xFF]} << 24) |
         (std::uint64_t{kSpreadByte[(v >> 16) & 0x1F]} << 48);
}
// MortonSpread of every 10-bit value: one lookup per coordinate for grids up to 1024 voxels a side
// (10 m at 1 cm, beyond any depth sensor's range), a 4 kB table that stays in L1.
inline constexpr int kSmallMortonBits = 10;
inline constexpr auto kSpreadSmall = [] {
  std::array<std::uint32_t, 1U << kSmallMortonBits> t{};
  for (std::uint32_t v = 0; v < t.size(); ++v) t[v] = static_cast<std::uint32_t>(MortonSpread(v));
  return t;
}();
}  // namespace morton_internal

inline std::uint64_t MortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  using morton_internal::SpreadByTable;
  return SpreadByTable(x) | (SpreadByTable(y) << 1) | (SpreadByTable(z) << 2);
}

/// MortonCode for coordinates below 2^kSmallMortonBits (the caller guarantees it).
inline std::uint64_t SmallMortonCode(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
  using morton_internal::kSpreadSmall;
  return std::uint64_t{kSpreadSmall[x]} | (std::uint64_t{kSpreadSmall[y]} << 1) |
         (std::uint64_t{kSpreadSmall[z]} << 2);
}
inline constexpr int kSmallMortonDepth = morton_internal::kSmallMortonBits;

/// Sorts 64-bit keys by their bits [low, low + bits), stably: an LSD radix sort in digits of up
/// to 11 bits, or 15 for large arrays (fewer passes outweigh the bigger histogram there). On the
/// 30-bit codes of a 33k-point filtered frame that is 2 linear passes where std::sort on
/// (code, index) pairs took 2 ms.
inline void SortBitRange(UninitializedVector<std::uint64_t>& keys, int low, int bits) {
  const int max_digit_bits = keys.size() >= 8192 ? 15 : 11;
  const int passes = (bits + max_digit_bits - 1) / max_digit_bits;
  if (passes == 0) return;
  const int digit_bits = (bits + passes - 1) / passes;
  const std::size_t buckets = std::size_t{1} << digit_bits;
  UninitializedVector<std::uint64_t> scratch(keys.size());
  UninitializedVector<std::uint32_t> offset_table(buckets);
  std::uint32_t* const offsets = offset_table.data();
  for (int pass = 0; pass < passes; ++pass) {
    const int shift = low + pass * digit_bits;
    std::fill_n(offsets, buckets, 0U);
    for (const std::uint64_t k : keys) ++offsets[(k >> shift) & (buckets - 1)];
    std::uint32_t at = 0;
    for (std::size_t b = 0; b < buckets; ++b) {
      const std::uint32_t c = offsets[b];
      offsets[b] = at;
      at += c;
    }
    for (const std::uint64_t k : keys) scratch[offsets[(k >> shift) & (buckets - 1)]++] = k;
    keys.swap(scratch);
  }
}

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_WIRE_MORTON_H_
