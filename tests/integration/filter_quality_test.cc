// The filter on the 45 labelled real mOSD tabletop scenes: object points survive, table points go.
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "pointcull/frame_filter.h"
#include "pointcull/pcd_io.h"
#include "support/test_data.h"

namespace pointcull::testing {
namespace {

TEST(FilterQualityTest, ObjectsSurviveAndTheTableIsRemovedOnEveryMosdScene) {
  POINTCULL_NEED_DATA("real/mosd/learn/learn0.pcd");
  FilterOptions options;
  options.min_range_m = 0.4F;  // mOSD depths start at 0.46 m, nearer than an Xtion sees
  FrameFilter filter(options);
  std::vector<double> survival;
  for (int i = 0; i < 45; ++i) {
    const std::string file = "real/mosd/learn/learn" + std::to_string(i) + ".pcd";
    std::vector<std::uint32_t> labels;
    auto cloud = LoadPcd(DataPath(file), &labels);
    ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
    ASSERT_EQ(labels.size(), cloud->size()) << file;
    FilteredFrame out;
    std::vector<std::uint8_t> kept;
    filter.Apply(*cloud, out, &kept);
    std::uint64_t objects = 0, objects_kept = 0, table = 0, table_kept = 0;
    for (std::size_t p = 0; p < labels.size(); ++p) {
      if (!cloud->points[p].IsFinite()) continue;
      if (labels[p] >= 1 && labels[p] <= 9) {
        ++table;
        table_kept += kept[p];
      } else if (labels[p] >= 20) {
        ++objects;
        objects_kept += kept[p];
      }
    }
    ASSERT_GT(objects, 0U) << file;
    ASSERT_GT(table, 0U) << file;
    const double s = static_cast<double>(objects_kept) / static_cast<double>(objects);
    const double removed = 1.0 - static_cast<double>(table_kept) / static_cast<double>(table);
    EXPECT_GE(s, 0.85) << file;
    EXPECT_GE(removed, 0.95) << file;
    survival.push_back(s);
  }
  std::sort(survival.begin(), survival.end());
  EXPECT_GE(survival[survival.size() / 2], 0.92) << "median object survival";
}

}  // namespace
}  // namespace pointcull::testing
