#include "pointcull/scene_entropy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <random>
#include <vector>

namespace pointcull {
namespace {

TEST(SceneEntropyTest, UniformOccupancyOfNVoxelsIsLogN) {
  for (std::size_t n : {1U, 2U, 10U, 1000U, 40000U}) {
    std::vector<std::uint32_t> counts(n, 7);
    EXPECT_NEAR(SceneEntropy(counts), std::log(static_cast<double>(n)), 1e-9) << n;
    EXPECT_NEAR(SceneEntropy(counts, LogBase::kBits), std::log2(static_cast<double>(n)), 1e-9) << n;
  }
}

TEST(SceneEntropyTest, OneVoxelAndNoPointsAreZero) {
  std::vector<std::uint32_t> one = {12345};
  EXPECT_EQ(SceneEntropy(one), 0.0);
  EXPECT_EQ(SceneEntropy(std::vector<std::uint32_t>{}), 0.0);
  EXPECT_EQ(SceneEntropy(std::vector<std::uint32_t>{0, 0, 0}), 0.0);
}

TEST(SceneEntropyTest, MatchesTheDefinitionOnASkewedDistribution) {
  std::vector<std::uint32_t> counts = {1, 2, 3, 50, 0, 7};
  const double total = std::accumulate(counts.begin(), counts.end(), 0.0);
  double h = 0;
  for (std::uint32_t d : counts) {
    if (d > 0) h -= (d / total) * std::log(d / total);
  }
  EXPECT_NEAR(SceneEntropy(counts), h, 1e-12);
}

TEST(SceneEntropyTest, ParallelReductionAgreesWithTheSerialSum) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::uint32_t> d(0, 200);
  std::vector<std::uint32_t> counts(200000);
  for (auto& c : counts) c = d(rng);
  EXPECT_NEAR(SceneEntropy(counts, LogBase::kNats, true), SceneEntropy(counts), 1e-9);
}

}  // namespace
}  // namespace pointcull
