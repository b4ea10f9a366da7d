// FindNeighbours against its definition, computed the slow way: for every point, the other points
// within the radius whose voxel is one of the 27 around its own.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "core/voxel_neighbourhood.h"

namespace pointcull::service {
namespace {

std::vector<std::uint32_t> ByDefinition(const std::vector<PointXYZRGB>& pts, std::size_t i, float voxel,
                                        float radius) {
  const double inverse = 1.0 / static_cast<double>(voxel);  // the cell rule FindNeighbours uses
  auto cell = [&](float v) { return static_cast<std::int64_t>(std::floor(v * inverse)); };
  std::vector<std::uint32_t> out;
  const PointXYZRGB& p = pts[i];
  for (std::size_t j = 0; j < pts.size(); ++j) {
    const PointXYZRGB& q = pts[j];
    if (j == i || std::llabs(cell(p.x) - cell(q.x)) > 1 || std::llabs(cell(p.y) - cell(q.y)) > 1 ||
        std::llabs(cell(p.z) - cell(q.z)) > 1) {
      continue;
    }
    const float ex = q.x - p.x, ey = q.y - p.y, ez = q.z - p.z;
    if (ex * ex + ey * ey + ez * ez <= radius * radius) out.push_back(static_cast<std::uint32_t>(j));
  }
  return out;
}

// Clustered points, several to a voxel in places, sparse elsewhere, around the origin so voxel
// coordinates take both signs (the key's order must hold across zero).
std::vector<PointXYZRGB> Scatter(unsigned seed, std::size_t n) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> centre(-0.08F, 0.08F), jitter(-0.012F, 0.012F);
  std::vector<PointXYZRGB> pts;
  while (pts.size() < n) {
    const float cx = centre(rng), cy = centre(rng), cz = centre(rng);
    for (int k = 0; k < 6 && pts.size() < n; ++k) {
      pts.push_back(PointXYZRGB{cx + jitter(rng), cy + jitter(rng), cz + jitter(rng), 0, 0, 0, 255});
    }
  }
  return pts;
}

TEST(VoxelNeighbourhoodTest, EveryPointHasExactlyTheNeighboursOfTheDefinition) {
  for (const unsigned seed : {1U, 2U, 3U}) {
    const std::vector<PointXYZRGB> pts = Scatter(seed, 900);
    const Neighbourhood nb = FindNeighbours(pts, 0.01F, 0.02F);
    ASSERT_EQ(nb.offsets.size(), pts.size() + 1);
    std::size_t total = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      std::vector<std::uint32_t> got(nb.Of(i).begin(), nb.Of(i).end());
      std::sort(got.begin(), got.end());
      EXPECT_EQ(got, ByDefinition(pts, i, 0.01F, 0.02F)) << "seed " << seed << " point " << i;
      total += got.size();
    }
    EXPECT_GT(total, pts.size() * 3) << "the scatter should be dense enough to have neighbours";
  }
}

TEST(VoxelNeighbourhoodTest, ListsComeVoxelByVoxelInTheNeighbourCellsOrder) {
  // One point in each of the 27 cells around the centre voxel (and the centre): the centre's list
  // walks them dx, then dy, then dz, the order the segmenter's region growing has always seen.
  std::vector<PointXYZRGB> pts;
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        pts.push_back(PointXYZRGB{0.005F + 0.004F * dx, 0.005F + 0.004F * dy, 1.005F + 0.004F * dz, 0, 0, 0, 255});
      }
    }
  }
  // Stored in reverse so that the order cannot come from the input's.
  std::reverse(pts.begin(), pts.end());
  const Neighbourhood nb = FindNeighbours(pts, 0.004F, 0.02F);
  const std::size_t centre = 13;
  std::vector<std::uint32_t> expected;
  for (std::uint32_t k = 0; k < 27; ++k) {
    if (26 - k != centre) expected.push_back(26 - k);
  }
  EXPECT_EQ(std::vector<std::uint32_t>(nb.Of(centre).begin(), nb.Of(centre).end()), expected);
}

TEST(VoxelNeighbourhoodTest, PointsOffTheKeysGridHaveNoNeighboursAndAreNobodys) {
  std::vector<PointXYZRGB> pts = {{0.001F, 0.0F, 1.0F, 0, 0, 0, 255},
                                  {0.002F, 0.0F, 1.0F, 0, 0, 0, 255},
                                  {3e12F, 0.0F, 1.0F, 0, 0, 0, 255},
                                  {-3e12F, 0.0F, 1.0F, 0, 0, 0, 255},
                                  {0.003F, 0.0F, 1.0F, 0, 0, 0, 255}};
  const Neighbourhood nb = FindNeighbours(pts, 0.01F, 0.02F);
  EXPECT_TRUE(nb.Of(2).empty());
  EXPECT_TRUE(nb.Of(3).empty());
  EXPECT_EQ(nb.Of(0).size(), 2U);
  for (std::size_t i : {0U, 1U, 4U}) {
    for (std::uint32_t j : nb.Of(i)) EXPECT_TRUE(j == 0 || j == 1 || j == 4) << j;
  }
  EXPECT_TRUE(FindNeighbours({}, 0.01F, 0.02F).neighbours.empty());
}

TEST(VoxelNeighbourhoodTest, AtTheKeysGridEdgeTheOutermostCellsHaveNoNeighboursButAreNeighbours) {
  // 1 m voxels, one point a cell along x at both ends of the 21-bit key (cells -2^20+1 .. 2^20-1
  // fit it; a cell has neighbours only when the cells on either side fit too).
  constexpr float kEdge = 1 << 20;
  auto at = [](float cell) { return PointXYZRGB{cell + 0.5F, 0.5F, 0.5F, 0, 0, 0, 255}; };
  const std::vector<PointXYZRGB> pts = {at(kEdge - 3), at(kEdge - 2), at(kEdge - 1), at(kEdge),
                                        at(-kEdge + 2), at(-kEdge + 1), at(-kEdge)};
  const Neighbourhood nb = FindNeighbours(pts, 1.0F, 1.5F);
  auto of = [&](std::size_t i) { return std::vector<std::uint32_t>(nb.Of(i).begin(), nb.Of(i).end()); };
  EXPECT_EQ(of(0), (std::vector<std::uint32_t>{1}));
  EXPECT_EQ(of(1), (std::vector<std::uint32_t>{0, 2}));  // the outermost cell is still a neighbour
  EXPECT_TRUE(of(2).empty());
  EXPECT_TRUE(of(3).empty());  // off the grid
  EXPECT_EQ(of(4), (std::vector<std::uint32_t>{5}));
  EXPECT_TRUE(of(5).empty());
  EXPECT_TRUE(of(6).empty());  // off the grid, and nobody's neighbour
}

}  // namespace
}  // namespace pointcull::service
