#include "pointcull/frame_filter.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <map>
#include <set>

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

// The binning takes an organized frame row by row, a row in chunks of a few thousand pixels, and
// adds up runs of neighbouring pixels in one voxel at once; whatever the runs, chunks and gaps, the
// voxels must be those of putting every point into its voxel one by one.
TEST(FrameFilterTest, RunsRowsAndGapsGiveThePointByPointVoxels) {
  constexpr std::uint32_t kWidth = 9000, kHeight = 3;  // rows longer than the binning's chunk
  std::mt19937 rng(11);
  std::uniform_int_distribution<int> run_length(1, 12), kind(0, 9), colour(0, 255);
  PointCloud frame;
  frame.width = kWidth;
  frame.height = kHeight;
  const float nan = std::numeric_limits<float>::quiet_NaN();
  float x = -1.0F;
  while (frame.points.size() < std::size_t{kWidth} * kHeight) {
    const int n = run_length(rng);
    const int k = kind(rng);
    for (int i = 0; i < n; ++i) {
      auto c = [&] { return static_cast<std::uint8_t>(colour(rng)); };
      PointXYZRGB p{x, 0.1F, 1.5F, c(), c(), c(), 255};
      if (k == 0 && i % 2 == 1) p.x = p.y = p.z = nan;  // NaN pixels inside a run of one voxel
      if (k == 1 && i % 3 == 2) p.z = 9.0F;              // out of range inside a run
      frame.points.push_back(p);
      x += 0.0011F;  // about nine pixels a voxel
      if (x > 1.0F) x = -1.0F;
    }
  }
  frame.points.resize(std::size_t{kWidth} * kHeight);
  FilterOptions options;
  options.outlier_enabled = false;
  options.plane_enabled = false;

  struct Expected {
    std::uint32_t count = 0;
    double sx = 0, sy = 0, sz = 0;
    std::uint32_t sr = 0;
  };
  std::map<std::array<std::int64_t, 3>, std::size_t> index_of;
  std::vector<Expected> expected;
  std::vector<std::uint32_t> expected_output(frame.points.size(), FrameFilter::kDropped);
  const double inv = 1.0 / static_cast<double>(options.voxel_size_m);
  for (std::size_t i = 0; i < frame.points.size(); ++i) {
    const PointXYZRGB& p = frame.points[i];
    if (!(p.z >= options.min_range_m && p.z <= options.max_range_m)) continue;
    const std::array<std::int64_t, 3> key{static_cast<std::int64_t>(std::floor(p.x * inv)),
                                         static_cast<std::int64_t>(std::floor(p.y * inv)),
                                         static_cast<std::int64_t>(std::floor(p.z * inv))};
    const auto [it, fresh] = index_of.emplace(key, expected.size());
    if (fresh) expected.emplace_back();
    Expected& e = expected[it->second];
    ++e.count;
    e.sx += p.x, e.sy += p.y, e.sz += p.z;
    e.sr += p.r;
    expected_output[i] = static_cast<std::uint32_t>(it->second);
  }

  for (const bool organized : {true, false}) {
    PointCloud input = frame;
    if (!organized) input.width = static_cast<std::uint32_t>(input.points.size()), input.height = 1;
    FrameFilter filter(options);
    FilteredFrame out;
    std::vector<std::uint32_t> point_to_output;
    filter.Apply(input, out, nullptr, &point_to_output);
    ASSERT_EQ(out.cloud.size(), expected.size()) << "organized " << organized;
    for (std::size_t v = 0; v < expected.size(); ++v) {
      const Expected& e = expected[v];
      ASSERT_EQ(out.voxel_counts[v], e.count) << v;
      EXPECT_NEAR(out.cloud.points[v].x, e.sx / e.count, 1e-5) << v;
      EXPECT_NEAR(out.cloud.points[v].y, e.sy / e.count, 1e-5) << v;
      EXPECT_NEAR(out.cloud.points[v].z, e.sz / e.count, 1e-5) << v;
      EXPECT_EQ(out.cloud.points[v].r, (e.sr + e.count / 2) / e.count) << v;
    }
    EXPECT_EQ(point_to_output, expected_output) << "organized " << organized;
  }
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

// A voxel size ValidateFilterOptions refuses can still reach a FrameFilter built directly: it bins
// nothing, and defined (its reciprocal is infinite or NaN, which the keys' arithmetic must not see).
TEST(FrameFilterTest, AVoxelSizeTheValidationRefusesBinsNothing) {
  const PointCloud cloud = FloorWithBox(11);
  for (const float size : {0.0F, -0.0F, std::numeric_limits<float>::quiet_NaN(), -0.01F}) {
    for (const bool range : {true, false}) {
      FilterOptions o;
      o.voxel_size_m = size;
      o.range_enabled = range;
      ASSERT_FALSE(ValidateFilterOptions(o).ok());
      FrameFilter filter(o);
      FilteredFrame out;
      filter.Apply(cloud, out);
      EXPECT_EQ(out.stats.in_range_points, 0U) << size << " " << range;
      EXPECT_TRUE(out.cloud.empty()) << size << " " << range;
    }
  }
}

// The voxel budget: binning goes nearest first and stops after the slab that fills the budget.
FilterOptions BudgetOnly(std::uint32_t max_voxels) {
  FilterOptions o;
  o.range_enabled = false;
  o.outlier_enabled = false;
  o.plane_enabled = false;
  o.max_voxels = max_voxels;
  return o;
}

// The budget bins through a hash of blocks, the rest through provisional voxels merged at the end:
// the outlier filter's cells (blocks of voxels) must be the same either way.
TEST(FrameFilterTest, BothBinningPathsFindTheSameOutliers) {
  PointCloud cloud = FloorWithBox(6);
  std::mt19937 rng(2);
  std::uniform_real_distribution<float> u(-1.0F, 1.0F);
  for (int i = 0; i < 300; ++i) cloud.points.push_back(PointXYZRGB{u(rng), u(rng), 2.0F + u(rng), 5, 5, 5, 255});
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  FilterOptions o;
  o.range_enabled = false;
  o.plane_enabled = false;
  FrameFilter provisional(o);
  o.max_voxels = static_cast<std::uint32_t>(cloud.size()) - 1;  // the budget's path, never reached
  FrameFilter exact(o);
  FilteredFrame a, b;
  provisional.Apply(cloud, a);
  exact.Apply(cloud, b);
  ASSERT_EQ(b.stats.beyond_budget_points, 0U);
  ASSERT_GT(a.stats.outlier_points, 0U);
  EXPECT_EQ(a.stats.outlier_points, b.stats.outlier_points);
  EXPECT_EQ(a.stats.kept_voxels, b.stats.kept_voxels);
  // The same voxels with the same counts (in another order: the budget bins nearest first).
  auto cells = [](const FilteredFrame& f) {
    std::map<std::array<long, 3>, std::uint32_t> m;
    for (std::size_t v = 0; v < f.cloud.size(); ++v) {
      const PointXYZRGB& c = f.cloud.points[v];
      m[{std::lround(std::floor(c.x / 0.01F)), std::lround(std::floor(c.y / 0.01F)),
         std::lround(std::floor(c.z / 0.01F))}] = f.voxel_counts[v];
    }
    return m;
  };
  EXPECT_EQ(cells(a), cells(b));
}

TEST(FrameFilterTest, AVoxelBudgetKeepsTheNearestVoxelsAndCountsTheRest) {
  const PointCloud cloud = FloorWithBox(4);  // the floor reaches from 1 to 3 m
  FrameFilter unbounded(BudgetOnly(0));
  FilteredFrame all;
  unbounded.Apply(cloud, all);
  ASSERT_GT(all.stats.kept_voxels, 20000U);
  EXPECT_EQ(all.stats.beyond_budget_points, 0U);
  EXPECT_EQ(all.stats.budget_depth_m, 0.0F);

  const std::uint32_t budget = 5000;
  FrameFilter bounded(BudgetOnly(budget));
  FilteredFrame near;
  std::vector<std::uint8_t> kept;
  bounded.Apply(cloud, near, &kept);
  // At least the budget, and at most one more slab (4 cm of floor, 2 m wide: < 1000 voxels).
  EXPECT_GE(near.stats.kept_voxels, budget);
  EXPECT_LT(near.stats.kept_voxels, budget + 1000);
  const float cut = near.stats.budget_depth_m;
  EXPECT_GT(cut, 1.0F);
  EXPECT_LT(cut, 3.0F);
  std::uint32_t beyond = 0;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const float z = cloud.points[i].z;
    // Slabs are whole: kept points lie before the cut, left-out ones after it.
    if (kept[i]) {
      EXPECT_LT(z, cut + 1e-4F) << i;
    } else {
      EXPECT_GE(z, cut - 1e-4F) << i;
      ++beyond;
    }
  }
  EXPECT_EQ(near.stats.beyond_budget_points, beyond);
  EXPECT_EQ(near.stats.kept_points + beyond, static_cast<std::uint32_t>(cloud.size()));
  // The voxels it kept wholly inside the cut are the unbounded filter's: the same cells with the same
  // point counts.
  auto cell = [](const PointXYZRGB& c) {
    return std::array<long, 3>{std::lround(std::floor(c.x / 0.01F)), std::lround(std::floor(c.y / 0.01F)),
                               std::lround(std::floor(c.z / 0.01F))};
  };
  std::map<std::array<long, 3>, std::uint32_t> near_cells;
  for (std::size_t v = 0; v < near.cloud.size(); ++v) near_cells[cell(near.cloud.points[v])] = near.voxel_counts[v];
  std::size_t compared = 0;
  for (std::size_t v = 0; v < all.cloud.size(); ++v) {
    if (all.cloud.points[v].z >= cut - 0.01F) continue;  // a voxel the cut may cross
    const auto it = near_cells.find(cell(all.cloud.points[v]));
    ASSERT_NE(it, near_cells.end()) << v;
    EXPECT_EQ(it->second, all.voxel_counts[v]) << v;
    ++compared;
  }
  EXPECT_GT(compared, budget / 2);
}

TEST(FrameFilterTest, ABudgetTheFrameDoesNotFillChangesNoVoxel) {
  const PointCloud cloud = FloorWithBox(5);
  FrameFilter unbounded(BudgetOnly(0)), roomy(BudgetOnly(1000000));
  FilteredFrame a, b;
  unbounded.Apply(cloud, a);
  roomy.Apply(cloud, b);
  EXPECT_EQ(a.stats.kept_voxels, b.stats.kept_voxels);
  EXPECT_EQ(b.stats.beyond_budget_points, 0U);
  EXPECT_EQ(std::accumulate(b.voxel_counts.begin(), b.voxel_counts.end(), 0U), static_cast<std::uint32_t>(cloud.size()));
  // A budget under the point count but over the voxel count: the slower nearest-first path, the
  // same voxels.
  FrameFilter tight(BudgetOnly(a.stats.kept_voxels + 1));
  FilteredFrame c;
  tight.Apply(cloud, c);
  EXPECT_EQ(c.stats.kept_voxels, a.stats.kept_voxels);
  EXPECT_EQ(c.stats.beyond_budget_points, 0U);
  std::vector<std::uint32_t> ca = a.voxel_counts, cc = c.voxel_counts;
  std::sort(ca.begin(), ca.end());
  std::sort(cc.begin(), cc.end());
  EXPECT_EQ(ca, cc);
}

TEST(FrameFilterTest, ABudgetOnHostileCoordinatesStaysBoundedAndDefined) {
  PointCloud cloud;
  const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
  for (int i = 0; i < 2000; ++i) {
    const float f = static_cast<float>(i);
    cloud.points.push_back(PointXYZRGB{0.01F * f + 0.005F, 0, 1.0F + 0.001F * f, 1, 2, 3, 255});  // voxel centres
  }
  cloud.points.push_back(PointXYZRGB{0, 0, 3e38F, 0, 0, 0, 255});  // far beyond any slab count
  cloud.points.push_back(PointXYZRGB{0, 0, -3e38F, 0, 0, 0, 255});
  cloud.points.push_back(PointXYZRGB{0, 0, inf, 0, 0, 0, 255});
  cloud.points.push_back(PointXYZRGB{nan, nan, nan, 0, 0, 0, 255});
  cloud.width = static_cast<std::uint32_t>(cloud.size());
  FrameFilter filter(BudgetOnly(100));
  FilteredFrame out;
  filter.Apply(cloud, out);
  EXPECT_EQ(out.stats.finite_points, 2003U);
  // The -3e38 point shares the first slab (and is off the voxel grid), the 3e38 one the last; the
  // real ones, one a voxel and 40 to a 4 cm slab from z = 1 m, fill the budget in the third slab.
  EXPECT_GE(out.stats.kept_voxels, 100U);
  EXPECT_LE(out.stats.kept_voxels, 121U);
  EXPECT_NEAR(out.stats.budget_depth_m, 1.12F, 0.001F);
  EXPECT_EQ(out.stats.beyond_budget_points + out.stats.kept_points, 2001U);  // and the 3e38 one
  // A degenerate edge (the constructor does not validate) must not make the slab index undefined.
  FilterOptions degenerate = BudgetOnly(100);
  degenerate.voxel_size_m = 1e-42F;
  FrameFilter odd(degenerate);
  odd.Apply(cloud, out);
  EXPECT_EQ(out.stats.finite_points, 2003U);
}

}  // namespace
}  // namespace pointcull
