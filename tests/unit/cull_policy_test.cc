#include "pointcull/cull_policy.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <set>
#include <thread>
#include <vector>

namespace pointcull {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<CullVerdict> Verdicts(CullPolicy& policy, const std::vector<double>& entropies,
                             std::chrono::milliseconds step = std::chrono::milliseconds(100)) {
  std::vector<CullVerdict> out;
  Clock::time_point t{};
  for (double h : entropies) {
    out.push_back(policy.Decide(h, t));
    t += step;
  }
  return out;
}

constexpr CullVerdict S = CullVerdict::kSend;
constexpr CullVerdict C = CullVerdict::kCull;
constexpr CullVerdict F = CullVerdict::kSendForced;

TEST(CullPolicyTest, DeltaComparesWithTheLastSentFrameSoDriftIsSeen) {
  CullPolicy policy({.mode = CullMode::kDelta, .initial_threshold = 0.05});
  // A drift of 0.02 per frame: below the threshold each step, but it accumulates.
  EXPECT_EQ(Verdicts(policy, {1.00, 1.02, 1.04, 1.06, 1.08, 1.10, 1.12}),
            (std::vector{S, C, C, S, C, C, S}));
}

TEST(CullPolicyTest, DeltaPreviousComparesWithThePreviousCapturedFrameAndMissesDrift) {
  CullPolicy policy({.mode = CullMode::kDeltaPrevious, .initial_threshold = 0.05});
  EXPECT_EQ(Verdicts(policy, {1.00, 1.02, 1.04, 1.06, 1.08, 1.10, 1.20}),
            (std::vector{S, C, C, C, C, C, S}));
}

TEST(CullPolicyTest, AbsoluteSendsWhenEntropyReachesTheThreshold) {
  CullPolicy policy({.mode = CullMode::kAbsolute, .initial_threshold = 5.0});
  EXPECT_EQ(Verdicts(policy, {4.9, 5.0, 5.1, 3.0, 5.0}), (std::vector{C, S, S, C, S}));
}

TEST(CullPolicyTest, SendAllSendsEverything) {
  CullPolicy policy({.mode = CullMode::kSendAll, .initial_threshold = 100});
  EXPECT_EQ(Verdicts(policy, {1, 1, 1}), (std::vector{S, S, S}));
}

TEST(CullPolicyTest, SafetyNetForcesAFrameAfterKCulledFrames) {
  CullPolicy policy({.mode = CullMode::kDelta, .initial_threshold = 1.0, .force_after_frames = 3});
  EXPECT_EQ(Verdicts(policy, {2, 2, 2, 2, 2, 2, 2, 2, 2}), (std::vector{S, C, C, C, F, C, C, C, F}));
}

TEST(CullPolicyTest, SafetyNetForcesAFrameAfterTSeconds) {
  CullPolicy policy({.mode = CullMode::kDelta,
                     .initial_threshold = 1.0,
                     .force_after = std::chrono::milliseconds(250)});
  // Frames every 100 ms: after 300 ms without a send, one is forced.
  EXPECT_EQ(Verdicts(policy, {2, 2, 2, 2, 2, 2, 2}), (std::vector{S, C, C, F, C, C, F}));
}

TEST(CullPolicyTest, ThresholdUpdatesChangeTheNextDecision) {
  CullPolicy policy({.mode = CullMode::kDelta, .initial_threshold = 0.5});
  Clock::time_point t{};
  EXPECT_EQ(policy.Decide(1.0, t), S);
  EXPECT_EQ(policy.Decide(1.1, t), C);
  ASSERT_TRUE(policy.SetThreshold(0.05).ok());
  EXPECT_EQ(policy.Decide(1.1, t), S);
  EXPECT_FALSE(policy.SetThreshold(-1).ok());
  EXPECT_FALSE(policy.SetThreshold(std::nan("")).ok());
  EXPECT_DOUBLE_EQ(policy.threshold(), 0.05);
}

TEST(CullPolicyTest, ThresholdSetFromAnotherThreadIsAppliedWhole) {
  CullPolicy policy({.mode = CullMode::kAbsolute, .initial_threshold = 0.0});
  const std::set<double> allowed = {0.0, 0.25, 0.5, 0.75};
  std::atomic<bool> stop{false};
  std::atomic<int> refused{0};
  std::thread server([&] {
    for (int i = 0; !stop.load(); ++i) refused += policy.SetThreshold(0.25 * (i % 3 + 1)).ok() ? 0 : 1;
  });
  Clock::time_point t{};
  for (int i = 0; i < 200000; ++i) {
    const double seen = policy.threshold();
    ASSERT_TRUE(allowed.count(seen)) << seen;  // never a torn value
    policy.Decide(0.6, t);
  }
  stop = true;
  server.join();
  EXPECT_EQ(refused.load(), 0);
  ASSERT_TRUE(policy.SetThreshold(0.75).ok());
  EXPECT_EQ(policy.Decide(0.6, t), C);
}

TEST(CullPolicyTest, AChangedObjectCountSendsTheFrameWithoutMovingTheEntropyReference) {
  CullPolicy policy({.mode = CullMode::kDelta, .initial_threshold = 0.1});
  const Clock::time_point t{};
  EXPECT_EQ(policy.Decide(1.00, t), S);
  EXPECT_EQ(policy.Decide(1.05, t, /*objects_changed=*/true), CullVerdict::kSendObjects);
  EXPECT_EQ(policy.Decide(1.06, t), C);
  // 0.1 from the entropy test's own last send (1.00), 0.05 from the guard's: the test still sees it.
  EXPECT_EQ(policy.Decide(1.10, t), S);
  // A frame the entropy test sends anyway is the test's, whatever the guard says.
  EXPECT_EQ(policy.Decide(1.30, t, true), S);
  EXPECT_EQ(policy.Decide(1.35, t), C);
}

TEST(CullPolicyTest, ModeNamesRoundTrip) {
  for (CullMode m : {CullMode::kDelta, CullMode::kDeltaPrevious, CullMode::kAbsolute,
                     CullMode::kSendAll}) {
    EXPECT_EQ(*ParseCullMode(CullModeName(m)), m);
  }
  EXPECT_FALSE(ParseCullMode("sometimes").ok());
}

}  // namespace
}  // namespace pointcull
