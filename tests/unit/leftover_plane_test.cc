// The server's leftover-plane removal (PipelineOptions::remove_leftover_plane): a frame that still
// holds its floor loses it, but a frame whose robot removed its support plane and said so keeps its
// objects' large faces.
#include <gtest/gtest.h>

#include <algorithm>

#include "core/frame_pipeline.h"

namespace pointcull::service {
namespace {

// A 60 x 50 cm face at 1.5 m facing the sensor (a large box's side, 3,000 voxels), and a 10 cm
// cube's front and top beside it, one point per 1 cm voxel.
PointCloud FaceAndCube() {
  PointCloud cloud;
  for (int i = 0; i < 60; ++i) {
    for (int j = 0; j < 50; ++j) {
      cloud.points.push_back(PointXYZRGB{-0.6F + 0.01F * static_cast<float>(i) + 0.005F,
                                         -0.25F + 0.01F * static_cast<float>(j) + 0.005F, 1.5F, 150, 110, 70, 255});
    }
  }
  for (int i = 0; i < 10; ++i) {
    for (int j = 0; j < 10; ++j) {
      const float a = 0.01F * static_cast<float>(i) + 0.005F, b = 0.01F * static_cast<float>(j) + 0.005F;
      cloud.points.push_back(PointXYZRGB{0.2F + a, 0.15F + b, 1.3F, 200, 40, 40, 255});   // front
      cloud.points.push_back(PointXYZRGB{0.2F + a, 0.15F, 1.3F + b + 0.005F, 200, 40, 40, 255});  // top
    }
  }
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  return cloud;
}

std::size_t LargestCluster(const FramePipeline::DescribedFrame& d) {
  std::size_t largest = 0;
  for (const auto& c : d.clusters) largest = std::max(largest, c.indices.size());
  return largest;
}

TEST(LeftoverPlaneTest, GoesOnlyWhenTheRobotRemovedNoPlaneOfItsOwn) {
  const PointCloud frame = FaceAndCube();
  const FramePipeline pipeline(PipelineOptions{}, nullptr);

  const auto unfiltered = pipeline.Describe(frame, std::nullopt);
  EXPECT_TRUE(unfiltered.plane_removed);
  EXPECT_LT(unfiltered.points(frame).size(), 400U);  // the face taken for the floor, the cube left
  EXPECT_LT(LargestCluster(unfiltered), 400U);

  // The robot removed its floor (y = 0.4 m, the camera's y pointing down) and sent it: the face is
  // an object's, and stays one.
  const SupportPlane floor = std::array<float, 4>{0, -1, 0, 0.4F};
  const auto filtered = pipeline.Describe(frame, floor);
  EXPECT_FALSE(filtered.plane_removed);
  EXPECT_EQ(filtered.points(frame).size(), frame.size());
  EXPECT_GE(LargestCluster(filtered), 2900U);
}

}  // namespace
}  // namespace pointcull::service
