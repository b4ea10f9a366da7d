// A session's pipeline options: the robot's voxel edge (SessionStart.culling.voxel_size_m) sets how
// its frames are analysed, and PipelineOptions::tracker is what its tracker is built with.
#include <gtest/gtest.h>

#include "core/frame_pipeline.h"

namespace pointcull::service {
namespace {

// A flat n x n patch facing the sensor at 1.5 m, one point at the centre of each voxel of edge
// `spacing`: what a robot filtering at that edge sends of a wall.
PointCloud GridPatch(float spacing, int n) {
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      cloud.points.push_back(PointXYZRGB{(static_cast<float>(i) + 0.5F) * spacing,
                                         (static_cast<float>(j) + 0.5F) * spacing, 1.5F, 120, 90, 60, 255});
    }
  }
  return cloud;
}

TEST(SessionPipelineTest, TheRobotsVoxelEdgeSetsTheGridAndScalesNeighboursOfCoarseFrames) {
  const PipelineOptions server;
  ASSERT_FLOAT_EQ(server.voxel_size_m, 0.01F);
  for (const float unchanged : {0.0F, 0.01F}) {
    const PipelineOptions o = SessionPipelineOptions(server, unchanged);
    EXPECT_FLOAT_EQ(o.voxel_size_m, server.voxel_size_m) << unchanged;
    EXPECT_FLOAT_EQ(o.neighbour_radius_m, server.neighbour_radius_m) << unchanged;
    EXPECT_FLOAT_EQ(o.segmenter.patches.tolerance_m, server.segmenter.patches.tolerance_m) << unchanged;
  }
  // Coarser: the same number of voxel edges (2 and 1.5), so touching voxels stay connected.
  const PipelineOptions coarse = SessionPipelineOptions(server, 0.02F);
  EXPECT_FLOAT_EQ(coarse.voxel_size_m, 0.02F);
  EXPECT_FLOAT_EQ(coarse.neighbour_radius_m, 0.04F);
  EXPECT_FLOAT_EQ(coarse.segmenter.patches.tolerance_m, 0.03F);
  EXPECT_FLOAT_EQ(coarse.segmenter.patches.patch_size_m, 2 * server.segmenter.patches.patch_size_m);
  // Finer: the distances in metres stay (a 1-cm gap still joins an object's pieces).
  const PipelineOptions fine = SessionPipelineOptions(server, 0.005F);
  EXPECT_FLOAT_EQ(fine.voxel_size_m, 0.005F);
  EXPECT_FLOAT_EQ(fine.neighbour_radius_m, server.neighbour_radius_m);
  EXPECT_FLOAT_EQ(fine.segmenter.patches.tolerance_m, server.segmenter.patches.tolerance_m);
  EXPECT_FLOAT_EQ(fine.segmenter.patches.patch_size_m, server.segmenter.patches.patch_size_m);
  // The rest is the server's.
  EXPECT_EQ(coarse.segmenter.min_cluster_points, server.segmenter.min_cluster_points);
  EXPECT_EQ(coarse.remove_leftover_plane, server.remove_leftover_plane);
  EXPECT_DOUBLE_EQ(coarse.tracker.gate_distance, server.tracker.gate_distance);
}

// The same 2-cm frame: a session at 2 cm finds the patch as one object; at the server's 1 cm its
// points have no neighbours (they lie two voxels apart) and nothing is found.
TEST(SessionPipelineTest, AFrameIsAnalysedAtItsSessionsVoxelEdge) {
  const FramePipeline pipeline(PipelineOptions{}, nullptr);
  const PointCloud patch = GridPatch(0.02F, 12);
  SessionVision at_2cm(SessionPipelineOptions(pipeline.options(), 0.02F), ThresholdPolicyConfig{}, 0.02);
  SessionVision at_default(SessionPipelineOptions(pipeline.options(), 0.0F), ThresholdPolicyConfig{}, 0.02);
  StageTimes times;
  const FrameAnalysis coarse = pipeline.Analyze(patch, std::nullopt, at_2cm, times);
  ASSERT_EQ(coarse.objects.size(), 1U);
  EXPECT_EQ(coarse.objects[0].point_count, patch.size());
  EXPECT_TRUE(pipeline.Analyze(patch, std::nullopt, at_default, times).objects.empty());
}

LogVector At(double x) {
  LogVector v{};
  v[0] = x;
  return v;
}

// PipelineOptions::tracker reaches the session's tracker: a gate of 0.5 renumbers a cluster that
// moved by 1.0 in descriptor space, the default gate (4.0) keeps its id.
TEST(SessionPipelineTest, TheSessionsTrackerIsBuiltWithThePipelinesTrackerOptions) {
  PipelineOptions narrow;
  narrow.tracker.gate_distance = 0.5;
  SessionVision gated(narrow, ThresholdPolicyConfig{}, 0.02);
  SessionVision standard(PipelineOptions{}, ThresholdPolicyConfig{}, 0.02);
  for (SessionVision* s : {&gated, &standard}) s->tracker.Update({{At(0), 1}});
  const std::uint32_t kept = standard.tracker.Update({{At(1.0), 1}})[0].track_id;
  const std::uint32_t renumbered = gated.tracker.Update({{At(1.0), 1}})[0].track_id;
  EXPECT_EQ(kept, 1U);
  EXPECT_NE(renumbered, 1U);
}

}  // namespace
}  // namespace pointcull::service
