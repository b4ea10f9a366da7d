#include "pointcull/frame_filter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numeric>
#include <random>

#include "pointcull/scene_entropy.h"

namespace pointcull {
namespace {

// A floor plane (y = 0.4, camera y points down) 1-3 m ahead and a 20 cm box standing on it.
PointCloud FloorWithBox(std::uint32_t seed, int* box_points = nullptr) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> fx(-1.0F, 1.0F), fz(1.0F, 3.0F), u(0.0F, 1.0F);
  std::normal_distribution<float> noise(0.0F, 0.002F);
  PointCloud cloud;
  for (int i = 0; i < 60000; ++i) {
    cloud.points.push_back(PointXYZRGB{fx(rng), 0.4F + noise(rng), fz(rng), 90, 90, 90, 255});
  }
  int box = 0;
  for (int i = 0; i < 15000; ++i) {  // front face and top of a box at x 0..0.2, z 1.5..1.7
    const bool top = i % 3 == 0;
    const float a = u(rng) * 0.2F, b = u(rng) * 0.2F;
    PointXYZRGB p = top ? PointXYZRGB{a, 0.2F + noise(rng), 1.5F + b, 200, 30, 30, 255}
                        : PointXYZRGB{a, 0.2F + b, 1.5F + noise(rng), 200, 30, 30, 255};
    cloud.points.push_back(p);
    ++box;
  }
  if (box_points) *box_points = box;
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  return cloud;
}

TEST(FrameFilterTest, RemovesTheDominantPlaneAndKeepsTheObject) {
  int box = 0;
  const PointCloud cloud = FloorWithBox(1, &box);
  FrameFilter filter;
  FilteredFrame out;
  std::vector<std::uint8_t> kept;
  filter.Apply(cloud, out, &kept);
  ASSERT_TRUE(out.stats.plane_found);
  // Normal along y, offset -0.4: the floor.
  EXPECT_NEAR(std::abs(out.stats.plane[1]), 1.0, 0.01);
  EXPECT_NEAR(std::abs(out.stats.plane[3]), 0.4, 0.01);
  const std::size_t floor_points = cloud.size() - static_cast<std::size_t>(box);
  const std::size_t floor_kept = std::accumulate(kept.begin(), kept.begin() + floor_points, 0U);
  const std::size_t box_kept = std::accumulate(kept.begin() + floor_points, kept.end(), 0U);
  EXPECT_LT(floor_kept, floor_points / 100);
  // The box's lowest 1.5 cm is within the plane tolerance, by design.
  EXPECT_GT(box_kept, static_cast<std::size_t>(box * 0.85));
  for (const PointXYZRGB& p : out.cloud.points) EXPECT_LT(p.y, 0.39F);
}

TEST(FrameFilterTest, CountsAndMaskAgree) {
  const PointCloud cloud = FloorWithBox(2);
  FrameFilter filter;
  FilteredFrame out;
  std::vector<std::uint8_t> kept;
  filter.Apply(cloud, out, &kept);
  const std::uint64_t counted = std::accumulate(out.voxel_counts.begin(), out.voxel_counts.end(), 0ULL);
  EXPECT_EQ(counted, out.stats.kept_points);
  EXPECT_EQ(std::accumulate(kept.begin(), kept.end(), 0ULL), out.stats.kept_points);
  EXPECT_EQ(out.cloud.size(), out.voxel_counts.size());
  EXPECT_EQ(out.stats.in_range_points,
            out.stats.kept_points + out.stats.outlier_points + out.stats.plane_points);
}

TEST(FrameFilterTest, RangeCutIsOnDepth) {
  PointCloud cloud;
  for (float z : {0.5F, 0.79F, 0.8F, 2.0F, 3.5F, 3.51F, 5.0F}) {
    for (int i = 0; i < 50; ++i) cloud.points.push_back(PointXYZRGB{0.001F * i, 0, z});
  }
  FilterOptions options;
  options.outlier_enabled = false;
  options.plane_enabled = false;
  FrameFilter filter(options);
  FilteredFrame out;
  filter.Apply(cloud, out);
  EXPECT_EQ(out.stats.in_range_points, 3U * 50);
  for (const PointXYZRGB& p : out.cloud.points) {
    EXPECT_GE(p.z, 0.8F);
    EXPECT_LE(p.z, 3.5F);
  }
}

TEST(FrameFilterTest, NonFiniteEmptyAndOutOfRangeInputsGiveDefinedEmptyResults) {
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const float inf = std::numeric_limits<float>::infinity();
  FrameFilter filter;
  FilteredFrame out;
  std::vector<std::uint8_t> kept;

  filter.Apply(PointCloud{}, out, &kept);
  EXPECT_TRUE(out.cloud.empty());
  EXPECT_EQ(SceneEntropy(out.voxel_counts), 0.0);
  EXPECT_TRUE(kept.empty());

  PointCloud bad;
  bad.points = {PointXYZRGB{nan, nan, nan}, PointXYZRGB{inf, 0, 1}, PointXYZRGB{0, -inf, 1},
                PointXYZRGB{0, 0, inf}, PointXYZRGB{1e30F, 0, 1}, PointXYZRGB{0, nan, 1.5F}};
  filter.Apply(bad, out, &kept);
  EXPECT_TRUE(out.cloud.empty());
  EXPECT_EQ(out.stats.in_range_points, 0U);
  EXPECT_EQ(kept, std::vector<std::uint8_t>(bad.size(), 0));

  PointCloud far;
  for (int i = 0; i < 1000; ++i) far.points.push_back(PointXYZRGB{0.01F * i, 0, 9.0F});
  filter.Apply(far, out);
  EXPECT_TRUE(out.cloud.empty());
  EXPECT_EQ(out.stats.finite_points, 1000U);
}

TEST(FrameFilterTest, OrganizedAndUnorganizedInputGiveTheSameVoxels) {
  PointCloud organized = FloorWithBox(3);
  organized.points.resize(300 * 250);
  organized.width = 300;
  organized.height = 250;
  PointCloud unorganized = organized;
  unorganized.width = static_cast<std::uint32_t>(unorganized.size());
  unorganized.height = 1;
  FrameFilter a, b;
  FilteredFrame oa, ob;
  a.Apply(organized, oa);
  b.Apply(unorganized, ob);
  EXPECT_EQ(oa.voxel_counts, ob.voxel_counts);
  EXPECT_DOUBLE_EQ(SceneEntropy(oa.voxel_counts), SceneEntropy(ob.voxel_counts));
}

TEST(FrameFilterTest, IsolatedPointsAreOutliers) {
  PointCloud cloud;
  for (int i = 0; i < 4000; ++i) {  // a dense 20x20 cm patch
    cloud.points.push_back(PointXYZRGB{0.005F * (i % 40), 0.005F * static_cast<float>(i / 40), 2.0F});
  }
  for (int i = 0; i < 20; ++i) cloud.points.push_back(PointXYZRGB{-0.5F - 0.1F * i, 0.3F, 1.2F + 0.1F * i});
  FilterOptions options;
  options.plane_enabled = false;
  FrameFilter filter(options);
  FilteredFrame out;
  filter.Apply(cloud, out);
  EXPECT_EQ(out.stats.outlier_points, 20U);
  EXPECT_EQ(out.stats.kept_points, 4000U);
}

TEST(FrameFilterTest, ValidatesOptions) {
  FilterOptions o;
  EXPECT_TRUE(ValidateFilterOptions(o).ok());
  o.voxel_size_m = 0;
  EXPECT_FALSE(ValidateFilterOptions(o).ok());
  o = FilterOptions{};
  o.min_range_m = 4;
  EXPECT_FALSE(ValidateFilterOptions(o).ok());
  o = FilterOptions{};
  o.plane_iterations = 0;
  EXPECT_FALSE(ValidateFilterOptions(o).ok());
}

}  // namespace
}  // namespace pointcull
