// The SDK's world-aligned voxel entropy against a direct pcl::octree::OctreePointCloudPointVector
// computation on the same fixed grid.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "pointcull/frame_filter.h"
#include "pointcull/pcd_io.h"
#include "pointcull/scene_entropy.h"
#include "support/test_data.h"
#include "reference/pcl_reference.h"

namespace pointcull {
namespace {

// The SDK's voxelization alone: no range cut, outliers or plane.
FilteredFrame VoxelizeOnly(const PointCloud& cloud) {
  FilterOptions options;
  options.range_enabled = false;
  options.outlier_enabled = false;
  options.plane_enabled = false;
  FrameFilter filter(options);
  FilteredFrame out;
  filter.Apply(cloud, out);
  return out;
}

TEST(EntropyParityTest, SyntheticCloudMatchesThePclOctreeOnTheSameGrid) {
  std::mt19937 rng(5);
  std::normal_distribution<float> n(0.0F, 0.2F);
  PointCloud cloud;
  for (int i = 0; i < 20000; ++i) cloud.points.push_back(PointXYZRGB{n(rng), n(rng), 1.5F + n(rng)});
  const FilteredFrame ours = VoxelizeOnly(cloud);
  std::uint32_t leaves = 0;
  const double reference = reference::OctreeEntropy(cloud, static_cast<double>(0.01F), &leaves);
  EXPECT_NEAR(static_cast<double>(ours.stats.kept_voxels), leaves, 1.0);
  EXPECT_NEAR(SceneEntropy(ours.voxel_counts), reference, 1e-4);
}

TEST(EntropyParityTest, RealFramesMatchThePclOctreeOnTheSameGrid) {
  for (const std::string& file : testing::RealFrameFiles()) {
    POINTCULL_NEED_DATA(file);
    auto cloud = LoadPcd(testing::DataPath(file));
    ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
    const FilteredFrame ours = VoxelizeOnly(*cloud);
    std::uint32_t leaves = 0;
    // The same grid: the SDK's voxel edge is the float 0.01F.
    const double reference = reference::OctreeEntropy(*cloud, static_cast<double>(0.01F), &leaves);
    const double h = SceneEntropy(ours.voxel_counts);
    // Float rounding at a voxel boundary may put a rare point on the other side in one of the two.
    EXPECT_NEAR(static_cast<double>(ours.stats.kept_voxels), leaves, 2.0) << file;
    EXPECT_NEAR(h, reference, 1e-4) << file;
    // PCL's default box starts where the data starts, which moves every boundary: the entropy
    // changes by far more than the parity tolerance above (the reason the SDK fixes the origin).
    const double shifted = reference::OctreeEntropyDataAligned(*cloud, static_cast<double>(0.01F));
    std::printf("%s: H=%.5f pcl-fixed-grid=%.5f pcl-data-aligned=%.5f (shift %.4f)\n",
                file.c_str(), h, reference, shifted, std::abs(shifted - reference));
  }
}

TEST(EntropyParityTest, WorldAlignedGridIgnoresWhereTheDataStarts) {
  // Adding far-away points changes PCL's data-aligned box but not our grid: the entropy of the
  // original points' voxels is unchanged.
  std::mt19937 rng(6);
  std::uniform_real_distribution<float> u(-0.3F, 0.3F);
  PointCloud cloud;
  for (int i = 0; i < 5000; ++i) cloud.points.push_back(PointXYZRGB{u(rng), u(rng), 1.2F + u(rng)});
  const double before = SceneEntropy(VoxelizeOnly(cloud).voxel_counts);
  PointCloud shifted = cloud;
  for (auto& p : shifted.points) p.x += 0.01F * 7;  // exactly seven voxels
  const double after = SceneEntropy(VoxelizeOnly(shifted).voxel_counts);
  EXPECT_NEAR(before, after, 2e-3);
}

}  // namespace
}  // namespace pointcull
