// The binning's end-of-frame merge of provisional voxels (client_sdk/cull/provisional_voxels.h):
// voxels a frame opened twice become one, in the order of their first opening, with their sums
// and their 4x4x4 block's points.
#include "provisional_voxels.h"

#include <gtest/gtest.h>

#include <array>
#include <map>
#include <random>
#include <vector>

#include "pointcull_internal/voxel_index_map.h"

namespace pointcull::detail {
namespace {

struct Opened {
  std::array<std::int64_t, 3> voxel;
  std::uint32_t points;
};

struct Merged {
  std::vector<VoxelAccumulator> acc;
  std::vector<std::uint32_t> cell_points, voxel_of;
  std::size_t voxels = 0;
};

// Each provisional voxel holds `points` points at its own coordinates (x sums to x * points).
Merged Merge(const std::vector<Opened>& opened) {
  std::vector<std::uint64_t> keys;
  Merged m;
  for (const Opened& o : opened) {
    keys.push_back(PackVoxelKey(o.voxel[0], o.voxel[1], o.voxel[2]));
    VoxelAccumulator a{};
    a.sum = F4{static_cast<float>(o.voxel[0] * o.points), static_cast<float>(o.voxel[1] * o.points),
               static_cast<float>(o.voxel[2] * o.points), 0.0F};
    a.sr = 10 * o.points, a.sg = 0, a.sb = 0, a.count = o.points;
    m.acc.push_back(a);
  }
  ProvisionalMergeScratch scratch;
  m.voxels = MergeProvisionalVoxels(keys, m.acc, scratch, m.cell_points, &m.voxel_of);
  return m;
}

void ExpectTheSmallFrame(std::int64_t far) {
  // Block (0,0,0) holds voxels (0,0,0), (1,0,0) and (3,3,3); (5,0,0) and (-1,0,0) have blocks of
  // their own, as (far,0,0) has: 9 voxels or kilometres away (where the keys no longer fit the fast
  // sort).
  const std::vector<Opened> opened = {{{0, 0, 0}, 2}, {{1, 0, 0}, 3}, {{0, 0, 0}, 4}, {{5, 0, 0}, 1},
                                      {{1, 0, 0}, 1}, {{3, 3, 3}, 7}, {{-1, 0, 0}, 2}, {{far, 0, 0}, 5}};
  const Merged m = Merge(opened);
  ASSERT_EQ(m.voxels, 6U);
  const std::vector<std::uint32_t> counts = {6, 4, 1, 7, 2, 5};
  const std::vector<std::uint32_t> cells = {17, 17, 1, 17, 2, 5};
  for (std::size_t v = 0; v < m.voxels; ++v) {
    EXPECT_EQ(m.acc[v].count, counts[v]) << v;
    EXPECT_EQ(m.acc[v].sr, 10 * counts[v]) << v;
    EXPECT_EQ(m.cell_points[v], cells[v]) << v;
  }
  EXPECT_FLOAT_EQ(m.acc[1].sum[0], 4.0F);  // (1,0,0): 3 + 1 points at x = 1
  EXPECT_FLOAT_EQ(m.acc[3].sum[1], 21.0F);
  EXPECT_EQ(m.voxel_of, (std::vector<std::uint32_t>{0, 1, 0, 2, 1, 3, 4, 5}));
}

TEST(ProvisionalVoxelsTest, DuplicatesJoinTheirFirstInFirstOpenedOrder) { ExpectTheSmallFrame(9); }

TEST(ProvisionalVoxelsTest, KeysKilometresApartMergeTheSame) { ExpectTheSmallFrame(900000); }

TEST(ProvisionalVoxelsTest, NothingOpenedIsNothingMerged) {
  const Merged m = Merge({});
  EXPECT_EQ(m.voxels, 0U);
  EXPECT_TRUE(m.cell_points.empty());
  EXPECT_TRUE(m.voxel_of.empty());
}

TEST(ProvisionalVoxelsTest, ManyVoxelsMatchAMapOfTheirKeys) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> coordinate(-40, 40), points(1, 9);
  std::vector<Opened> opened;
  for (int i = 0; i < 20000; ++i) opened.push_back({{coordinate(rng), coordinate(rng), coordinate(rng) + 100}, 0});
  for (Opened& o : opened) o.points = static_cast<std::uint32_t>(points(rng));
  std::map<std::array<std::int64_t, 3>, std::uint32_t> first, count;
  std::map<std::array<std::int64_t, 3>, std::uint32_t> block_points;
  auto floor4 = [](std::int64_t c) { return c >= 0 ? c / 4 : -((-c + 3) / 4); };  // a coordinate's block
  std::vector<std::array<std::int64_t, 3>> order;
  for (const Opened& o : opened) {
    if (first.emplace(o.voxel, 0).second) order.push_back(o.voxel);
    count[o.voxel] += o.points;
    block_points[{floor4(o.voxel[0]), floor4(o.voxel[1]), floor4(o.voxel[2])}] += o.points;
  }
  const Merged m = Merge(opened);
  ASSERT_EQ(m.voxels, order.size());
  for (std::size_t v = 0; v < order.size(); ++v) {
    const auto& k = order[v];
    ASSERT_EQ(m.acc[v].count, count[k]) << v;
    EXPECT_FLOAT_EQ(m.acc[v].sum[2], static_cast<float>(k[2] * count[k])) << v;
    EXPECT_EQ(m.cell_points[v], (block_points[{floor4(k[0]), floor4(k[1]), floor4(k[2])}])) << v;
  }
  for (std::size_t i = 0; i < opened.size(); ++i) ASSERT_EQ(order[m.voxel_of[i]], opened[i].voxel) << i;
}

}  // namespace
}  // namespace pointcull::detail
