#include "pointcull/object_guard.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <vector>

namespace pointcull {
namespace {

// Voxel centres of a box on a 1 cm grid, `n` per side, from (x0, y0, z0).
void AddBox(PointCloud& cloud, float x0, int n, float y0 = 0.0F, float z0 = 1.5F) {
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        cloud.points.push_back({x0 + 0.01F * static_cast<float>(i), y0 + 0.01F * static_cast<float>(j),
                                z0 + 0.01F * static_cast<float>(k), 1, 2, 3, 255});
      }
    }
  }
}

TEST(ObjectGuardTest, CountsSeparateObjectsAndJoinsTouchingOnes) {
  ObjectCounter counter;  // 3 cm links, 100 points at least
  PointCloud cloud;
  EXPECT_EQ(counter.Count(cloud, {}), 0U);
  AddBox(cloud, 0.0F, 10);
  EXPECT_EQ(counter.Count(cloud, {}), 1U);
  AddBox(cloud, 0.30F, 10);  // 20 cm of air between them
  EXPECT_EQ(counter.Count(cloud, {}), 2U);
  AddBox(cloud, 0.11F, 10);  // fills most of the gap: 1 cm from the first box, 10 from the second
  EXPECT_EQ(counter.Count(cloud, {}), 2U);
  AddBox(cloud, 0.21F, 10);  // now every gap is 1 cm: one object
  EXPECT_EQ(counter.Count(cloud, {}), 1U);
}

// A workspace's cells are looked up in a table of their box, a frame spread over tens of metres in
// a hash: both must join and part alike.
TEST(ObjectGuardTest, ABoxTooLargeForTheTableCountsTheSame) {
  ObjectCounter counter;
  PointCloud near;
  AddBox(near, 0.0F, 10);
  AddBox(near, 0.11F, 10);  // touches the first
  AddBox(near, 0.40F, 10);  // apart
  ASSERT_EQ(counter.Count(near, {}), 2U);
  PointCloud far = near;
  PointCloud corner;  // 30 m away on two axes: a box of some 10^6 cells
  AddBox(corner, 30.0F, 10);
  for (PointXYZRGB p : corner.points) {
    p.y += 30.0F;
    far.points.push_back(p);
  }
  EXPECT_EQ(counter.Count(far, {}), 3U);
  PointCloud far_touching = far;
  for (PointXYZRGB p : corner.points) {  // a second box touching the far one
    p.x += 0.11F;
    p.y += 30.0F;
    far_touching.points.push_back(p);
  }
  EXPECT_EQ(counter.Count(far_touching, {}), 3U);
  EXPECT_EQ(counter.Count(near, {}), 2U);  // and back to the table
}

// What the counter should find, the plain way: every point's cell (as the counter computes it),
// cells joined breadth first through their 26 neighbours, pieces of at least min_points points.
std::uint32_t ReferenceCount(const PointCloud& cloud, const ObjectGuardOptions& options = {}) {
  std::map<std::array<std::int64_t, 3>, std::uint32_t> points_in;
  const double inverse = 1.0 / options.link_m;
  for (const PointXYZRGB& p : cloud.points) {
    ++points_in[{static_cast<std::int64_t>(std::floor(p.x * inverse)),
                 static_cast<std::int64_t>(std::floor(p.y * inverse)),
                 static_cast<std::int64_t>(std::floor(p.z * inverse))}];
  }
  std::set<std::array<std::int64_t, 3>> seen;
  std::uint32_t objects = 0;
  for (const auto& [start, unused] : points_in) {
    if (!seen.insert(start).second) continue;
    std::uint64_t points = 0;
    std::vector<std::array<std::int64_t, 3>> open{start};
    while (!open.empty()) {
      const auto c = open.back();
      open.pop_back();
      points += points_in.at(c);
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            const std::array<std::int64_t, 3> n{c[0] + dx, c[1] + dy, c[2] + dz};
            if (points_in.count(n) != 0 && seen.insert(n).second) open.push_back(n);
          }
        }
      }
    }
    objects += points >= options.min_points ? 1U : 0U;
  }
  return objects;
}

// A room-sized frame: some 14 k voxels in a box of 0.6 M cells, which the counter looks up in a
// table of the box (too large for it before: through the hash a room's guard took 2.7 times as
// long). Shelves of small boxes with random gaps, some touching, some not; the count must be the
// plain way's, and the same again with a speck a kilometre away (which sends it to the hash).
TEST(ObjectGuardTest, ARoomSizedBoxCountsLikeThePlainWay) {
  PointCloud shelves;
  std::mt19937 random(12345);
  std::uniform_int_distribution<int> gap_cm(0, 8);
  for (int shelf = 0; shelf < 4; ++shelf) {
    const float y = 0.8F * static_cast<float>(shelf), z = 1.0F + 0.8F * static_cast<float>(shelf);
    for (float x = 0.0F; x < 2.5F; x += 0.05F + 0.01F * static_cast<float>(gap_cm(random))) AddBox(shelves, x, 5, y, z);
  }
  ASSERT_GT(shelves.size(), 12000U);
  const std::uint32_t expected = ReferenceCount(shelves);
  ASSERT_GT(expected, 20U);   // most boxes apart ...
  ASSERT_LT(expected, 100U);  // ... and some joined (of 111)
  ObjectCounter counter;
  EXPECT_EQ(counter.Count(shelves, {}), expected);
  PointCloud with_speck = shelves;
  with_speck.points.push_back({1000.0F, 0.0F, 1.0F, 1, 2, 3, 255});  // one point: not an object
  EXPECT_EQ(counter.Count(with_speck, {}), expected);
  EXPECT_EQ(counter.Count(shelves, {}), expected);
}

// Thin pieces, each held together by single joins: random walks through 3 cm cells (one point a
// cell, each step to one of the 26 neighbours), the points shuffled so that cells are met in no
// order. A join missed, a neighbour not looked at or a root lost splits a piece, which the boxes
// above (joined through many cells at once) would not show. A region of 80 x 60 x 70 cells (no
// two sides alike, so that a table's sides mixed up shows too), a box of 0.35 M cells, which takes
// the table (from 1.4 k points); with the far speck, the hash.
TEST(ObjectGuardTest, ThinPiecesJoinedCellByCellCountLikeThePlainWay) {
  constexpr std::array<int, 3> kSides = {80, 60, 70};
  for (const unsigned seed : {1U, 2U, 3U}) {
    std::mt19937 random(seed);
    std::uniform_int_distribution<int> step(-1, 1);
    std::set<std::array<int, 3>> cells;
    for (int walk = 0; walk < 120; ++walk) {
      std::array<int, 3> c{};
      for (int d = 0; d < 3; ++d) c[d] = std::uniform_int_distribution<int>(0, kSides[d] - 1)(random);
      for (int s = 0; s < 80; ++s) {
        cells.insert(c);
        for (int d = 0; d < 3; ++d) c[d] = std::clamp(c[d] + step(random), 0, kSides[d] - 1);
      }
    }
    PointCloud walks;
    for (const auto& c : cells) {
      walks.points.push_back({0.03F * (static_cast<float>(c[0]) + 0.5F), 0.03F * (static_cast<float>(c[1]) + 0.5F),
                              1.0F + 0.03F * (static_cast<float>(c[2]) + 0.5F), 1, 2, 3, 255});
    }
    std::shuffle(walks.points.begin(), walks.points.end(), random);
    ASSERT_GT(walks.size(), 5500U) << "fewer cells than the walks have always made";
    PointCloud with_speck = walks;
    with_speck.points.push_back({1000.0F, 0.0F, 1.0F, 1, 2, 3, 255});
    for (const std::uint32_t min_points : {1U, 100U}) {
      const ObjectGuardOptions options{.min_points = min_points};
      const std::uint32_t expected = ReferenceCount(walks, options);
      ASSERT_GT(expected, 1U) << "seed " << seed;
      ObjectCounter counter(options);
      EXPECT_EQ(counter.Count(walks, {}), expected) << "seed " << seed << ", min_points " << min_points;
      EXPECT_EQ(counter.Count(with_speck, {}), expected + (min_points <= 1 ? 1U : 0U))
          << "seed " << seed << ", min_points " << min_points << ", through the hash";
    }
  }
}

// Coordinates at the ends of what a float holds, or cells at the ends of int64 with a long link,
// are counted without overflowing the box of cells (which threw, and is undefined behaviour that
// the sanitizer job would report). Cells beyond +-2^20 share keys in the hash, so how many objects
// such points make is not asserted, only that they count as something.
TEST(ObjectGuardTest, CoordinatesAtTheExtremesAreCountedWithoutOverflow) {
  ObjectCounter counter;
  PointCloud huge;
  huge.points = {PointXYZRGB{1e30F, 0, 1}, PointXYZRGB{0, 0, 1}, PointXYZRGB{-1e30F, 0, 1}};
  std::uint32_t objects = 0;
  EXPECT_NO_THROW(objects = counter.Count(huge, {200, 200, 200}));
  EXPECT_GE(objects, 1U);
  EXPECT_LE(objects, 3U);
  ObjectGuardOptions long_link;
  long_link.link_m = 1.0F;
  ObjectCounter metres(long_link);
  PointCloud ends;
  ends.points = {PointXYZRGB{-5e18F, 0, 1}, PointXYZRGB{5e18F, 0, 1}};
  EXPECT_NO_THROW(objects = metres.Count(ends, {200, 200}));
  EXPECT_GE(objects, 1U);
  EXPECT_LE(objects, 2U);
  // And a workspace after them is counted as ever (the table path).
  PointCloud box;
  AddBox(box, 0.0F, 10);
  EXPECT_EQ(counter.Count(box, {}), 1U);
}

TEST(ObjectGuardTest, SmallPiecesCountByTheirSensorPoints) {
  ObjectCounter counter;
  PointCloud cloud;
  AddBox(cloud, 0.0F, 10);  // 1000 voxels
  AddBox(cloud, 0.5F, 3);   // 27 voxels: below 100 as one point each...
  EXPECT_EQ(counter.Count(cloud, {}), 1U);
  std::vector<std::uint32_t> points(cloud.points.size(), 1);
  for (std::size_t i = 1000; i < points.size(); ++i) points[i] = 4;  // ...108 sensor points as voxels
  EXPECT_EQ(counter.Count(cloud, points), 2U);
  ObjectCounter strict(ObjectGuardOptions{.min_points = 200});
  EXPECT_EQ(strict.Count(cloud, points), 1U);
}

TEST(ObjectGuardTest, NonFinitePointsAreIgnored) {
  ObjectCounter counter;
  PointCloud cloud;
  AddBox(cloud, 0.0F, 10);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int i = 0; i < 500; ++i) cloud.points.push_back({nan, nan, nan, 0, 0, 0, 255});
  cloud.points.push_back({std::numeric_limits<float>::infinity(), 0.0F, 1.0F, 0, 0, 0, 255});
  EXPECT_EQ(counter.Count(cloud, {}), 1U);
}

// The Culler refuses such links; a counter built with one directly must still be defined (0 * inf
// made a NaN cell to convert to an integer), and counts nothing.
TEST(ObjectGuardTest, AZeroOrNaNLinkCountsNothing) {
  PointCloud cloud;
  AddBox(cloud, 0.0F, 10);  // x = 0 exactly in its first layer
  const float nan = std::numeric_limits<float>::quiet_NaN();
  cloud.points.push_back({nan, 0.0F, 1.0F, 0, 0, 0, 255});
  for (const float link : {0.0F, -0.0F, nan}) {
    EXPECT_EQ(ObjectCounter(ObjectGuardOptions{.link_m = link}).Count(cloud, {}), 0U) << link;
  }
  EXPECT_EQ(ObjectCounter(ObjectGuardOptions{.link_m = 0.03F}).Count(cloud, {}), 1U);
}

TEST(ObjectGuardTest, ALongerLinkJoinsWhatAShorterOneKeepsApart) {
  PointCloud cloud;
  AddBox(cloud, 0.0F, 10);
  AddBox(cloud, 0.15F, 10);  // 6 cm of air
  EXPECT_EQ(ObjectCounter(ObjectGuardOptions{.link_m = 0.03F}).Count(cloud, {}), 2U);
  EXPECT_EQ(ObjectCounter(ObjectGuardOptions{.link_m = 0.08F}).Count(cloud, {}), 1U);
}

}  // namespace
}  // namespace pointcull
