#include "provisional_voxels.h"

#include <algorithm>
#include <utility>

#include "pointcull_internal/voxel_index_map.h"
#include "vector_clones.h"
#include "voxel_block_grid.h"

namespace pointcull::detail {
namespace {

constexpr int kFieldBits = kVoxelKeyFieldBits;
constexpr std::uint64_t kField = kVoxelKeyField;
// A block is the block grid's (the outlier filter's cell, whichever path bins): kBlockBits a side.
constexpr int kBlockBits = VoxelBlockGrid::kBlockBits;
constexpr std::uint64_t kInBlock = (1U << kBlockBits) - 1;
constexpr int kLocalBits = 3 * kBlockBits;  // a voxel's place in its block

int BitWidth(std::uint64_t v) { return v == 0 ? 0 : 64 - __builtin_clzll(v); }

// LSD radix sort of `values` ((key << 32) | id, ids ascending) by the key: stable, so equal keys
// keep their ids ascending. `histograms` holds every pass's digit counts, counted by the caller as
// it filled `values` (one read of the data, not one a pass).
void RadixSortHigh(std::vector<std::uint64_t>& values, std::vector<std::uint64_t>& spare,
                   std::vector<std::uint32_t>& histograms, int passes, int digit) {
  const std::uint64_t mask = (1ULL << digit) - 1;
  const std::size_t buckets = std::size_t{1} << digit;
  spare.resize(values.size());
  for (int p = 0; p < passes; ++p) {
    const int shift = 32 + p * digit;
    std::uint32_t* count = histograms.data() + p * buckets;
    std::uint32_t start = 0;
    for (std::size_t d = 0; d < buckets; ++d) start += std::exchange(count[d], start);
    for (const std::uint64_t v : values) spare[count[(v >> shift) & mask]++] = v;
    values.swap(spare);
  }
}

// Over voxels sorted by block-major key (equal keys in ascending id): which share a key (the first
// of them is the voxel: first_of) and which block each is in (block_of, blocks numbered in sorted
// order). Without branches: whether the next voxel repeats a key or a block follows no pattern a
// predictor could learn. Returns the number of blocks.
template <typename KeyAt, typename IdAt>
std::uint32_t GroupSorted(std::size_t n, KeyAt key_at, IdAt id_at, ProvisionalMergeScratch& scratch) {
  std::uint32_t* first_of = scratch.first_of.data();
  std::uint32_t* block_of = scratch.block_of.data();
  std::uint64_t last_key = key_at(0) ^ (1ULL << kLocalBits);  // another block than the first
  std::uint32_t first = 0, block = ~0U;
  for (std::size_t t = 0; t < n; ++t) {
    const std::uint32_t id = id_at(t);
    const std::uint64_t key = key_at(t);
    first = key != last_key ? id : first;
    block += (key >> kLocalBits) != (last_key >> kLocalBits) ? 1U : 0U;
    last_key = key;
    first_of[id] = first;
    block_of[id] = block;
  }
  return block + 1;
}

// (In the anonymous namespace: GCC gives a cloned function's resolver default visibility.)
POINTCULL_VECTOR_CLONES std::size_t Merge(std::span<const std::uint64_t> keys, std::span<VoxelAccumulator> acc,
                                          ProvisionalMergeScratch& scratch, std::vector<std::uint32_t>& cell_points,
                                          std::vector<std::uint32_t>* voxel_of) {
  const std::size_t n = keys.size();
  if (voxel_of != nullptr) voxel_of->resize(n);
  if (n == 0) {
    cell_points.clear();
    return 0;
  }
  // The frame's box in voxels, its corner on a block boundary so that a voxel's place in the box
  // keeps its place in its block.
  std::uint64_t lo[3] = {kField, kField, kField}, hi[3] = {0, 0, 0};
  for (const std::uint64_t k : keys) {
    const std::uint64_t c[3] = {k >> (2 * kFieldBits), (k >> kFieldBits) & kField, k & kField};
    for (int d = 0; d < 3; ++d) lo[d] = std::min(lo[d], c[d]), hi[d] = std::max(hi[d], c[d]);
  }
  int block_bits[3];
  for (int d = 0; d < 3; ++d) {
    lo[d] &= ~kInBlock;
    block_bits[d] = BitWidth((hi[d] - lo[d]) >> kBlockBits);
  }
  // Block-major keys, so that a block's voxels are neighbours in the sorted order. The corner is
  // taken off all three fields in one subtraction (none borrows: every field is at or above it).
  const std::uint64_t corner = (lo[0] << (2 * kFieldBits)) | (lo[1] << kFieldBits) | lo[2];
  auto compact = [&, corner](std::uint64_t k) {
    constexpr std::uint64_t kBlockField = kField >> kBlockBits;
    const std::uint64_t d = k - corner;
    const std::uint64_t block = ((((d >> (2 * kFieldBits + kBlockBits)) << block_bits[1]) |
                                  ((d >> (kFieldBits + kBlockBits)) & kBlockField))
                                 << block_bits[2]) |
                                ((d >> kBlockBits) & kBlockField);
    const std::uint64_t local = ((d >> (2 * kFieldBits - 2 * kBlockBits)) & (kInBlock << (2 * kBlockBits))) |
                                ((d >> (kFieldBits - kBlockBits)) & (kInBlock << kBlockBits)) | (d & kInBlock);
    return (block << kLocalBits) | local;
  };
  const int key_bits = block_bits[0] + block_bits[1] + block_bits[2] + kLocalBits;
  scratch.first_of.resize(n);
  scratch.block_of.resize(n);
  std::uint32_t blocks = 0;
  if (key_bits <= 32) {  // a room or a tabletop: key and id in one word, two or three radix passes
    const int passes = std::max(1, (key_bits + 12) / 13);  // digits of at most 13 bits: counts in 32 KB
    const int digit = (key_bits + passes - 1) / passes;
    const std::uint64_t mask = (1ULL << digit) - 1;
    std::vector<std::uint32_t>& histograms = scratch.digit_count;
    histograms.assign(static_cast<std::size_t>(passes) << digit, 0);
    std::vector<std::uint64_t>& sorted = scratch.sorted;
    sorted.resize(n);
    // The digits' counts as the words are made, for a known number of passes (a loop over a
    // variable one cost a fifth of the merge).
    auto fill = [&]<int kPasses>() {
      std::uint32_t* count = histograms.data();
      const std::size_t buckets = std::size_t{1} << digit;
      for (std::size_t i = 0; i < n; ++i) {
        const std::uint64_t v = (compact(keys[i]) << 32) | i;
        sorted[i] = v;
        for (int p = 0; p < kPasses; ++p) ++count[p * buckets + ((v >> (32 + p * digit)) & mask)];
      }
    };
    if (passes == 1) fill.template operator()<1>();
    if (passes == 2) fill.template operator()<2>();
    if (passes == 3) fill.template operator()<3>();
    RadixSortHigh(sorted, scratch.spare, histograms, passes, digit);
    blocks = GroupSorted(
        n, [&](std::size_t t) { return sorted[t] >> 32; },
        [&](std::size_t t) { return static_cast<std::uint32_t>(sorted[t]); }, scratch);
  } else {  // points kilometres apart (a hostile or broken frame): correct, not fast
    std::vector<std::pair<std::uint64_t, std::uint32_t>> pairs(n);
    for (std::size_t i = 0; i < n; ++i) pairs[i] = {compact(keys[i]), static_cast<std::uint32_t>(i)};
    std::sort(pairs.begin(), pairs.end());
    blocks = GroupSorted(
        n, [&](std::size_t t) { return pairs[t].first; }, [&](std::size_t t) { return pairs[t].second; }, scratch);
  }
  std::uint32_t* first_of = scratch.first_of.data();
  const std::uint32_t* block_of = scratch.block_of.data();
  scratch.block_points.assign(blocks, 0);
  std::uint32_t* block_points = scratch.block_points.data();
  // In index order, every voxel before its duplicates: each moves down to its final place or adds
  // into its first's, which is already there. first_of[id] becomes id's final place as it goes.
  std::uint32_t next = 0;
  for (std::uint32_t id = 0; id < n; ++id) {
    const std::uint32_t first = first_of[id];
    const bool fresh = first == id;
    const std::uint32_t place = fresh ? next : first_of[first];
    next += fresh ? 1U : 0U;
    first_of[id] = place;
    const VoxelAccumulator a = acc[id];
    block_points[block_of[id]] += a.count;
    VoxelAccumulator& out = acc[place];
    const std::uint32_t add = 0U - static_cast<std::uint32_t>(!fresh);  // a duplicate adds, a voxel moves
    out.sum = a.sum + reinterpret_cast<F4>(reinterpret_cast<I4>(out.sum) & static_cast<std::int32_t>(add));
    out.sr = a.sr + (out.sr & add);
    out.sg = a.sg + (out.sg & add);
    out.sb = a.sb + (out.sb & add);
    out.count = a.count + (out.count & add);
  }
  cell_points.resize(next);
  for (std::uint32_t id = 0; id < n; ++id) cell_points[first_of[id]] = block_points[block_of[id]];
  if (voxel_of != nullptr) std::copy(first_of, first_of + n, voxel_of->begin());
  return next;
}

}  // namespace

std::size_t MergeProvisionalVoxels(std::span<const std::uint64_t> keys, std::span<VoxelAccumulator> acc,
                                   ProvisionalMergeScratch& scratch, std::vector<std::uint32_t>& cell_points,
                                   std::vector<std::uint32_t>* voxel_of) {
  return Merge(keys, acc, scratch, cell_points, voxel_of);
}

}  // namespace pointcull::detail
