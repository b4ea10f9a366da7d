#include "core/rim_merge.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace pointcull::service {
namespace {

// The table is z = 1 m in front of a camera looking along +z: heights grow toward the camera.
constexpr std::array<float, 4> kTable{0, 0, 1, -1};
constexpr float kPi = 3.14159265F;

// Points 1 cm apart on a vertical wall of radius r around (cx, cy), from the table up to `height`,
// over the angles [from, to) (radians, 0 along +x).
void AddWall(std::vector<PointXYZRGB>& points, std::vector<std::uint32_t>& cluster, float cx, float cy,
             float r, float height, float from, float to) {
  const float step = 0.01F / r;
  for (float a = from; a < to; a += step) {
    for (float h = 0.0F; h <= height + 1e-4F; h += 0.01F) {
      cluster.push_back(static_cast<std::uint32_t>(points.size()));
      points.push_back(PointXYZRGB{cx + r * std::cos(a), cy + r * std::sin(a), 1.0F - h, 128, 128, 128, 255});
    }
  }
}

// A box's visible faces: front wall and top, 1 cm sampling.
void AddBox(std::vector<PointXYZRGB>& points, std::vector<std::uint32_t>& cluster, float x0, float y0,
            float size, float height) {
  for (float x = x0; x <= x0 + size; x += 0.01F) {
    for (float y = y0; y <= y0 + size; y += 0.01F) {
      cluster.push_back(static_cast<std::uint32_t>(points.size()));
      points.push_back(PointXYZRGB{x, y, 1.0F - height, 90, 90, 90, 255});
    }
    for (float h = 0.0F; h < height; h += 0.01F) {
      cluster.push_back(static_cast<std::uint32_t>(points.size()));
      points.push_back(PointXYZRGB{x, y0, 1.0F - h, 90, 90, 90, 255});
    }
  }
}

TEST(RimMergeTest, FitCircleRecoversAnArcsCircle) {
  std::vector<std::array<double, 2>> arc;
  for (double a = 0.2; a < 1.6; a += 0.05) arc.push_back({0.1 + 0.08 * std::cos(a), -0.2 + 0.08 * std::sin(a)});
  const RimCircle c = FitCircle(arc);
  ASSERT_TRUE(c.valid);
  EXPECT_NEAR(c.centre_u, 0.1, 1e-9);
  EXPECT_NEAR(c.centre_v, -0.2, 1e-9);
  EXPECT_NEAR(c.radius, 0.08, 1e-9);
  EXPECT_LT(c.rms, 1e-9);
}

TEST(RimMergeTest, FitCircleRefusesCollinearAndTooFewPoints) {
  EXPECT_FALSE(FitCircle(std::vector<std::array<double, 2>>{{0, 0}, {1, 1}}).valid);
  EXPECT_FALSE(FitCircle(std::vector<std::array<double, 2>>{{0, 0}, {1, 1}, {2, 2}, {3, 3}}).valid);
}

TEST(RimMergeTest, TheNearAndFarWallsOfABowlBecomeOneCluster) {
  std::vector<PointXYZRGB> points;
  std::vector<std::vector<std::uint32_t>> clusters(2);
  // Near and far halves of an 8 cm tall bowl of radius 8 cm; the rim's ends (the sensor's grazing
  // views) are missing, so the halves are 3 cm apart.
  AddWall(points, clusters[0], 0, 0, 0.08F, 0.08F, 0.2F, kPi - 0.2F);
  AddWall(points, clusters[1], 0, 0, 0.08F, 0.08F, kPi + 0.2F, 2 * kPi - 0.2F);
  const std::size_t total = points.size();
  EXPECT_EQ(MergeClustersSharingARim(points, kTable, RimMergeOptions{}, clusters), 1U);
  ASSERT_EQ(clusters.size(), 1U);
  EXPECT_EQ(clusters[0].size(), total);
}

TEST(RimMergeTest, TwoMugsSideBySideStayApart) {
  std::vector<PointXYZRGB> points;
  std::vector<std::vector<std::uint32_t>> clusters(2);
  AddWall(points, clusters[0], -0.05F, 0, 0.04F, 0.1F, 0, 2 * kPi);
  AddWall(points, clusters[1], 0.05F, 0, 0.04F, 0.1F, 0, 2 * kPi);
  EXPECT_EQ(MergeClustersSharingARim(points, kTable, RimMergeOptions{}, clusters), 0U);
  EXPECT_EQ(clusters.size(), 2U);
}

TEST(RimMergeTest, TwoBoxesOfOneHeightStayApart) {
  std::vector<PointXYZRGB> points;
  std::vector<std::vector<std::uint32_t>> clusters(2);
  AddBox(points, clusters[0], -0.12F, 0, 0.1F, 0.1F);
  AddBox(points, clusters[1], 0.02F, 0, 0.1F, 0.1F);
  EXPECT_EQ(MergeClustersSharingARim(points, kTable, RimMergeOptions{}, clusters), 0U);
  EXPECT_EQ(clusters.size(), 2U);
}

TEST(RimMergeTest, HalvesAtDifferentHeightsOrWithMergingOffStayApart) {
  std::vector<PointXYZRGB> points;
  std::vector<std::vector<std::uint32_t>> clusters(2);
  AddWall(points, clusters[0], 0, 0, 0.08F, 0.08F, 0.2F, kPi - 0.2F);
  AddWall(points, clusters[1], 0, 0, 0.08F, 0.12F, kPi + 0.2F, 2 * kPi - 0.2F);  // 4 cm taller
  EXPECT_EQ(MergeClustersSharingARim(points, kTable, RimMergeOptions{}, clusters), 0U);

  std::vector<PointXYZRGB> same;
  std::vector<std::vector<std::uint32_t>> halves(2);
  AddWall(same, halves[0], 0, 0, 0.08F, 0.08F, 0.2F, kPi - 0.2F);
  AddWall(same, halves[1], 0, 0, 0.08F, 0.08F, kPi + 0.2F, 2 * kPi - 0.2F);
  RimMergeOptions off;
  off.enabled = false;
  EXPECT_EQ(MergeClustersSharingARim(same, kTable, off, halves), 0U);
  EXPECT_EQ(halves.size(), 2U);
}

}  // namespace
}  // namespace pointcull::service
