// The server's cost follows the scene, not what a client chose to send: a frame denser than the
// session's voxel grid is voxelized on arrival, and no frame goes on with more than
// max_frame_voxels voxels (the nearest are kept).
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/frame_pipeline.h"
#include "pointcull/frame_filter.h"
#include "pointcull/pcd_io.h"
#include "support/test_data.h"

namespace pointcull::service {
namespace {

// A 30 x 30 cm box face 1 m away, `per_voxel` points in each 1 cm voxel of it.
PointCloud BoxFace(int per_voxel, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> jitter(0.05F, 0.95F);
  PointCloud cloud;
  for (int i = 0; i < 30; ++i) {
    for (int j = 0; j < 30; ++j) {
      for (int k = 0; k < per_voxel; ++k) {
        const float x = 0.01F * (static_cast<float>(i) + (per_voxel > 1 ? jitter(rng) : 0.5F));
        const float y = 0.01F * (static_cast<float>(j) + (per_voxel > 1 ? jitter(rng) : 0.5F));
        cloud.points.push_back(PointXYZRGB{x, y, 1.005F, 200, 40, 40, 255});
      }
    }
  }
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  cloud.height = 1;
  return cloud;
}

PipelineOptions WithoutPlaneRemoval() {
  PipelineOptions o;
  o.remove_leftover_plane = false;  // the box face would be taken for the table
  return o;
}

TEST(ArrivalBoundsTest, AFrameDenserThanTheGridIsVoxelizedOnArrival) {
  const FramePipeline pipeline(WithoutPlaneRemoval(), nullptr);
  const PointCloud dense = BoxFace(12, 1);
  const auto described = pipeline.Describe(dense);
  EXPECT_TRUE(described.voxelized);
  EXPECT_EQ(described.points(dense).size(), 900U);  // one point per occupied voxel
  ASSERT_EQ(described.clusters.size(), 1U);
  EXPECT_EQ(described.clusters[0].indices.size(), 900U);
}

TEST(ArrivalBoundsTest, AFrameTheRobotFilteredPassesUnchanged) {
  const FramePipeline pipeline(WithoutPlaneRemoval(), nullptr);
  const PointCloud filtered = BoxFace(1, 2);
  const auto described = pipeline.Describe(filtered);
  EXPECT_FALSE(described.voxelized);
  EXPECT_EQ(&described.points(filtered), &filtered) << "a filtered frame must not be copied";
}

// The SDK's own output on real frames: voxel centroids, which float rounding can put a hair over a
// voxel's edge beside another centroid. Such a frame is still the robot's filtered frame and must
// reach the pipeline as it is (a re-voxelized copy would renumber the points its clusters name).
TEST(ArrivalBoundsTest, RealFramesTheSdkFilteredPassUnchanged) {
  std::vector<std::string> files = ::pointcull::testing::RealFrameFiles();
  for (int scene : {0, 7, 19, 33, 44}) files.push_back("real/mosd/learn/learn" + std::to_string(scene) + ".pcd");
  const FramePipeline pipeline(WithoutPlaneRemoval(), nullptr);
  for (const std::string& file : files) {
    POINTCULL_NEED_DATA(file);
    auto raw = LoadPcd(::pointcull::testing::DataPath(file));
    ASSERT_TRUE(raw.ok()) << file << ": " << raw.status().ToString();
    FilterOptions options;
    if (file.find("mosd") != std::string::npos) options.min_range_m = 0.4F;  // tabletop scenes are near
    FrameFilter filter(options);
    FilteredFrame filtered;
    filter.Apply(*raw, filtered);
    ASSERT_GT(filtered.cloud.size(), 100U) << file;
    const auto described = pipeline.Describe(filtered.cloud);
    EXPECT_FALSE(described.voxelized) << file << ": " << filtered.cloud.size() << " voxels";
    EXPECT_EQ(&described.points(filtered.cloud), &filtered.cloud) << file;
  }
}

TEST(ArrivalBoundsTest, NoFrameGoesOnWithMoreThanTheVoxelBudgetAndTheNearestAreKept) {
  PipelineOptions options = WithoutPlaneRemoval();
  options.max_frame_voxels = 300;
  const FramePipeline pipeline(options, nullptr);
  PointCloud frame = BoxFace(1, 3);
  // Tilt it so that the voxels' ranges differ: farther along x.
  for (PointXYZRGB& p : frame.points) p.z += p.x;
  const auto described = pipeline.Describe(frame);
  const PointCloud& kept = described.points(frame);
  ASSERT_EQ(kept.size(), 300U);
  EXPECT_EQ(described.voxels_left_out, 600U);
  auto range2 = [](const PointXYZRGB& p) { return p.x * p.x + p.y * p.y + p.z * p.z; };
  std::vector<float> all;
  for (const PointXYZRGB& p : frame.points) all.push_back(range2(p));
  std::sort(all.begin(), all.end());
  float farthest_kept = 0;
  for (const PointXYZRGB& p : kept.points) farthest_kept = std::max(farthest_kept, range2(p));
  EXPECT_LE(farthest_kept, all[299]);
}

}  // namespace
}  // namespace pointcull::service
