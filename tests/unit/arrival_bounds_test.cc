// The server's cost follows the scene, not what a client chose to send: a frame denser than the
// session's voxel grid is voxelized on arrival, and no frame goes on with more than
// max_frame_voxels voxels (the nearest, by depth, are kept), one sent unfiltered with no more than
// max_unfiltered_voxels.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
  // Tilt it so that the voxels' depths differ: deeper along x.
  for (PointXYZRGB& p : frame.points) p.z += p.x;
  const auto described = pipeline.Describe(frame);
  const PointCloud& kept = described.points(frame);
  ASSERT_EQ(kept.size(), 300U);
  // Each point is its own voxel: those the nearest-first voxelization never binned plus those the
  // cap dropped after it are the other 600.
  EXPECT_EQ(described.voxels_left_out + described.points_left_out, 600U);
  EXPECT_GT(described.analysed_depth_m, 0.0F);
  std::vector<float> all;
  for (const PointXYZRGB& p : frame.points) all.push_back(p.z);
  std::sort(all.begin(), all.end());
  float deepest_kept = 0;
  for (const PointXYZRGB& p : kept.points) deepest_kept = std::max(deepest_kept, p.z);
  EXPECT_LE(deepest_kept, all[299]);
}

// A frame sent unfiltered goes on with at most max_unfiltered_voxels voxels, the nearest; one the
// robot filtered keeps up to max_frame_voxels.
TEST(ArrivalBoundsTest, AnUnfilteredFrameIsAnalysedNearestFirstWithinItsOwnBudget) {
  PipelineOptions options = WithoutPlaneRemoval();
  options.max_unfiltered_voxels = 250;
  const FramePipeline pipeline(options, nullptr);
  PointCloud dense = BoxFace(6, 4);
  for (PointXYZRGB& p : dense.points) p.z += p.x;  // tilted: the voxels' depths differ
  const auto described = pipeline.Describe(dense);
  EXPECT_TRUE(described.voxelized);
  const PointCloud& kept = described.points(dense);
  ASSERT_EQ(kept.size(), 250U);
  FilterOptions grid;
  grid.range_enabled = grid.outlier_enabled = grid.plane_enabled = false;
  FrameFilter voxelize(grid);
  FilteredFrame all;
  voxelize.Apply(dense, all);
  EXPECT_EQ(described.voxels_left_out, all.stats.kept_voxels - 250U);
  // The kept are the nearest: no voxel left out lies before the reported depth.
  std::size_t before = 0, up_to = 0;
  for (const PointXYZRGB& v : all.cloud.points) {
    before += v.z < described.analysed_depth_m ? 1 : 0;
    up_to += v.z <= described.analysed_depth_m ? 1 : 0;
  }
  EXPECT_LE(before, 250U);
  EXPECT_GT(up_to, 250U);
  float deepest_kept = 0;
  for (const PointXYZRGB& p : kept.points) deepest_kept = std::max(deepest_kept, p.z);
  EXPECT_LE(deepest_kept, described.analysed_depth_m);
  EXPECT_GT(described.analysed_depth_m, 1.0F);
  // A frame as the robot's filter sends it (one point a voxel), larger than the unfiltered budget,
  // is not cut to it: max_frame_voxels bounds it.
  PointCloud filtered;
  for (int i = 0; i < 40; ++i) {
    for (int j = 0; j < 40; ++j) {
      filtered.points.push_back(PointXYZRGB{0.01F * (static_cast<float>(i) + 0.5F),
                                            0.01F * (static_cast<float>(j) + 0.5F), 1.005F + 0.01F * i, 9, 9, 9, 255});
    }
  }
  filtered.width = static_cast<std::uint32_t>(filtered.points.size());
  filtered.height = 1;
  const auto as_sent = pipeline.Describe(filtered);
  EXPECT_FALSE(as_sent.voxelized);
  EXPECT_EQ(as_sent.points(filtered).size(), 1600U);
  EXPECT_EQ(as_sent.analysed_depth_m, 0.0F);
}

// Real VGA frames sent whole (NaN pixels dropped, as the server does): a room is voxelized nearest
// first and analysed within the unfiltered budget; a tabletop's voxels off the table fit it whole.
TEST(ArrivalBoundsTest, RealUnfilteredFramesStayWithinTheBudgets) {
  const PipelineOptions options;
  const FramePipeline pipeline(options, nullptr);
  for (const std::string file : {"real/office1.pcd", "real/milk_cartoon_all_small_clorox.pcd"}) {
    POINTCULL_NEED_DATA(file);
    auto raw = LoadPcd(::pointcull::testing::DataPath(file));
    ASSERT_TRUE(raw.ok()) << file << ": " << raw.status().ToString();
    std::erase_if(raw->points, [](const PointXYZRGB& p) { return !p.IsFinite(); });
    raw->width = static_cast<std::uint32_t>(raw->points.size());
    raw->height = 1;
    const auto described = pipeline.Describe(*raw);
    EXPECT_TRUE(described.voxelized) << file;
    const std::size_t analysed = described.points(*raw).size();
    EXPECT_LE(analysed, options.max_unfiltered_voxels) << file;
    if (file == "real/office1.pcd") {
      // 181 k voxels in all: the voxelization stopped near max_frame_voxels, the cap took max_unfiltered_voxels.
      EXPECT_GT(described.points_left_out, 100000U) << file;
      EXPECT_EQ(analysed, options.max_unfiltered_voxels) << file;
      EXPECT_GT(described.analysed_depth_m, 1.0F) << file;
      EXPECT_FALSE(described.clusters.empty()) << file;
    } else {
      EXPECT_EQ(described.points_left_out, 0U) << file;
      EXPECT_EQ(described.voxels_left_out, 0U) << file;
      EXPECT_EQ(described.analysed_depth_m, 0.0F) << file;
      EXPECT_GE(described.clusters.size(), 3U) << file;
    }
  }
}

}  // namespace
}  // namespace pointcull::service
