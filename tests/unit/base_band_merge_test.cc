#include "core/base_band_merge.h"
#include "core/frame_pipeline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace pointcull::service {
namespace {

// The table is z = 1 m in front of a camera looking along +z: heights grow toward the camera.
constexpr std::array<float, 4> kTable{0, 0, 1, -1};
constexpr float kPi = 3.14159265F;

using Clusters = std::vector<std::vector<std::uint32_t>>;

// Points 1 cm apart on a vertical wall of radius r around (cx, cy), heights [low, high], over the
// angles [from, to) (radians).
std::vector<std::uint32_t> Wall(std::vector<PointXYZRGB>& points, float cx, float cy, float r, float low,
                                float high, float from, float to) {
  std::vector<std::uint32_t> cluster;
  for (float a = from; a < to; a += 0.01F / r) {
    for (float h = low; h <= high + 1e-4F; h += 0.01F) {
      cluster.push_back(static_cast<std::uint32_t>(points.size()));
      points.push_back(PointXYZRGB{cx + r * std::cos(a), cy + r * std::sin(a), 1.0F - h, 128, 128, 128, 255});
    }
  }
  return cluster;
}

// A horizontal slab (a box's top) over [x0, x1] x [y0, y1] at the heights [low, high].
std::vector<std::uint32_t> Slab(std::vector<PointXYZRGB>& points, float x0, float x1, float y0, float y1, float low,
                                float high) {
  std::vector<std::uint32_t> cluster;
  for (float x = x0; x <= x1 + 1e-4F; x += 0.01F) {
    for (float y = y0; y <= y1 + 1e-4F; y += 0.01F) {
      for (float h = low; h <= high + 1e-4F; h += 0.01F) {
        cluster.push_back(static_cast<std::uint32_t>(points.size()));
        points.push_back(PointXYZRGB{x, y, 1.0F - h, 90, 90, 90, 255});
      }
    }
  }
  return cluster;
}

TEST(BaseBandMergeTest, ConvexHullAndFootprintDistance) {
  std::vector<std::array<double, 2>> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}, {0.5, 0.5}, {0.5, 0}, {0.2, 0.7}};
  const auto hull = ConvexHull(square);
  ASSERT_EQ(hull.size(), 4U);  // the interior point and the one on an edge are not vertices
  const Footprint footprint(hull);
  EXPECT_NEAR(footprint.Outside({0.5, 0.5}), -0.5, 1e-12);
  EXPECT_NEAR(footprint.Outside({1.25, 0.5}), 0.25, 1e-12);
  EXPECT_NEAR(footprint.Outside({0.5, -0.1}), 0.1, 1e-12);
  const auto segment = ConvexHull({{0, 0}, {1, 1}, {2, 2}, {1, 1}});  // collinear: the two ends
  ASSERT_EQ(segment.size(), 2U);
  const Footprint line(segment);
  EXPECT_NEAR(line.Outside({1, 1}), 0.0, 1e-12);
  EXPECT_NEAR(line.Outside({0, 1}), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(line.Outside({3, 2}), 1.0, 1e-12);  // beyond an end: to the end
  EXPECT_TRUE(footprint.Within({1.1, 0.5}, 0.15));
  EXPECT_FALSE(footprint.Within({1.2, 0.5}, 0.15));
  EXPECT_TRUE(line.Within({0, 1}, 0.75));
  EXPECT_FALSE(line.Within({0, 1}, 0.7));
}

TEST(BaseBandMergeTest, LargeHullsAreExactAfterTheInteriorIsSkipped) {
  // Over 64 points the hull first drops those strictly inside the polygon of extreme points.
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<std::array<double, 2>> square{{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int i = 0; i < 2000; ++i) square.push_back({u(rng) * 0.999, u(rng) * 0.999});
  const auto four = ConvexHull(square);
  ASSERT_EQ(four.size(), 4U);
  std::vector<std::array<double, 2>> circle;
  for (int i = 0; i < 500; ++i) {
    const double a = 2 * 3.14159265358979 * i / 500;
    circle.push_back({std::cos(a), std::sin(a)});
    circle.push_back({0.5 * u(rng), 0.5 * u(rng)});  // inside
  }
  EXPECT_EQ(ConvexHull(circle).size(), 500U);  // every point on the circle is a vertex
}

TEST(BaseBandMergeTest, JoinsTheBaseOfTheObjectStandingOnIt) {
  // A water heater's front half, 4-40 cm above the table, and its base band 2-3 cm above it
  // (just above the robot's 1.5 cm plane cut), parted from it.
  std::vector<PointXYZRGB> points;
  Clusters clusters{Wall(points, 0, 0, 0.15F, 0.04F, 0.40F, kPi, 2 * kPi),
                    Wall(points, 0, 0, 0.15F, 0.02F, 0.03F, 1.1F * kPi, 1.9F * kPi)};
  const std::size_t total = clusters[0].size() + clusters[1].size();
  EXPECT_EQ(JoinBaseBands(points, kTable, BaseBandOptions{}, clusters), 1U);
  ASSERT_EQ(clusters.size(), 1U);
  EXPECT_EQ(clusters[0].size(), total);
}

TEST(BaseBandMergeTest, LeavesAThinObjectBesideAnotherAlone) {
  // A book (its top centimetre left above the plane cut) lying 2 cm beside a box.
  std::vector<PointXYZRGB> points;
  Clusters clusters{Slab(points, 0.0F, 0.10F, 0.0F, 0.10F, 0.15F, 0.15F),
                    Slab(points, 0.12F, 0.30F, 0.0F, 0.12F, 0.02F, 0.03F)};
  EXPECT_EQ(JoinBaseBands(points, kTable, BaseBandOptions{}, clusters), 0U);
  EXPECT_EQ(clusters.size(), 2U);
}

TEST(BaseBandMergeTest, NeedsMostOfTheBandInTheFootprint) {
  // Half of the thin segment lies under the box, half beyond it: not the box's base.
  std::vector<PointXYZRGB> points;
  Clusters clusters{Slab(points, 0.0F, 0.20F, 0.0F, 0.20F, 0.15F, 0.15F),
                    Slab(points, 0.10F, 0.40F, 0.05F, 0.10F, 0.02F, 0.03F)};
  EXPECT_EQ(JoinBaseBands(points, kTable, BaseBandOptions{}, clusters), 0U);
  // Wholly under it: joined.
  Clusters under{clusters[0], Slab(points, 0.05F, 0.15F, 0.05F, 0.10F, 0.02F, 0.03F)};
  EXPECT_EQ(JoinBaseBands(points, kTable, BaseBandOptions{}, under), 1U);
}

TEST(BaseBandMergeTest, ATallerObjectInsideAFootprintIsNoBand) {
  // A can 8 cm tall standing inside a bowl's footprint stays an object of its own, and so does a
  // band when the option is off.
  std::vector<PointXYZRGB> points;
  const auto bowl = Wall(points, 0, 0, 0.12F, 0.0F, 0.10F, 0, 2 * kPi);
  const auto can = Wall(points, 0, 0, 0.03F, 0.02F, 0.08F, 0, 2 * kPi);
  Clusters clusters{bowl, can};
  EXPECT_EQ(JoinBaseBands(points, kTable, BaseBandOptions{}, clusters), 0U);
  Clusters band{bowl, Wall(points, 0, 0, 0.12F, 0.02F, 0.03F, 0, kPi)};
  BaseBandOptions off;
  off.enabled = false;
  EXPECT_EQ(JoinBaseBands(points, kTable, off, band), 0U);
  EXPECT_EQ(JoinBaseBands(points, kTable, BaseBandOptions{}, band), 1U);
}

}  // namespace
}  // namespace pointcull::service

namespace pointcull::service {
namespace {

// Through the pipeline: a box's front face standing on the floor the robot removed, and what the
// plane cut left of its base, a band 2-3 cm high that a gap parts from the face (as a bevelled base
// would): one object when the pipeline knows the support plane, two without the join.
TEST(BaseBandMergeTest, ThePipelineJoinsTheBandWhenItKnowsTheSupportPlane) {
  // Camera looking along +z, y down; the floor is y = 0.4 m, so a point h above it has y = 0.4 - h.
  const SupportPlane floor = std::array<float, 4>{0, -1, 0, 0.4F};
  PointCloud frame;
  auto row = [&](float height) {
    for (int i = 0; i < 30; ++i) {
      frame.points.push_back(
          PointXYZRGB{-0.15F + 0.01F * static_cast<float>(i) + 0.005F, 0.4F - height, 1.5F, 120, 80, 40, 255});
    }
  };
  row(0.02F);
  row(0.03F);
  for (float h = 0.055F; h < 0.30F; h += 0.01F) row(h);
  frame.width = static_cast<std::uint32_t>(frame.points.size());

  const FramePipeline pipeline(PipelineOptions{}, nullptr);
  const auto joined = pipeline.Describe(frame, floor);
  ASSERT_EQ(joined.clusters.size(), 1U);
  EXPECT_EQ(joined.clusters[0].indices.size(), frame.size());

  PipelineOptions without;
  without.base_bands.enabled = false;
  const auto apart = FramePipeline(without, nullptr).Describe(frame, floor);
  ASSERT_EQ(apart.clusters.size(), 2U);
  EXPECT_EQ(apart.clusters[1].indices.size(), 60U);  // the band
}

}  // namespace
}  // namespace pointcull::service
