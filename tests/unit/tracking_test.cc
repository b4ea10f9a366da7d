#include <gtest/gtest.h>

#include "core/threshold_controller.h"
#include "core/tracker.h"

namespace pointcull::service {
namespace {

LogVector At(double x) {
  LogVector v{};
  v[0] = x;
  return v;
}

ClusterVote Vote(int label, int match) { return ClusterVote{true, label, match}; }

TEST(ThresholdControllerTest, MismatchLowersMatchRaisesOneStepPerCluster) {
  ThresholdController c({.delta = 0.01, .initial = 0.05, .max = 0.08}, 0.05);
  auto step = c.Apply({Vote(1, 2)});
  EXPECT_NEAR(step.before, 0.05, 1e-12);
  EXPECT_NEAR(step.after, 0.04, 1e-12);
  EXPECT_EQ(step.mismatches, 1U);
  step = c.Apply({Vote(1, 1), Vote(2, 2)});
  EXPECT_NEAR(step.after, 0.06, 1e-12);
  EXPECT_EQ(step.matches, 2U);
  step = c.Apply({Vote(1, 1), Vote(2, 3), Vote(3, 3)});  // +1 -1 +1
  EXPECT_NEAR(step.after, 0.07, 1e-12);
}

TEST(ThresholdControllerTest, CappedAtMaxAndFlooredAtZero) {
  ThresholdController c({.delta = 0.03, .initial = 0.05, .max = 0.1}, 0.05);
  c.Apply({Vote(1, 1), Vote(1, 1), Vote(1, 1), Vote(1, 1)});
  EXPECT_NEAR(c.threshold(), 0.1, 1e-12);
  EXPECT_FALSE(c.Apply({Vote(1, 1)}).changed());
  c.Apply(std::vector<ClusterVote>(10, Vote(1, 2)));
  EXPECT_EQ(c.threshold(), 0.0);
  EXPECT_FALSE(c.Apply({Vote(1, 2)}).changed());
}

// The bounds apply to the frame's net move: clamped cluster by cluster, a net-match frame at the
// ceiling came out lower (matches lost to the cap, the mismatch after them not) and a tie drifted
// by rounding. Both are order-independent now.
TEST(ThresholdControllerTest, AtTheCeilingANetMatchFrameDoesNotLowerTheThreshold) {
  for (const std::vector<ClusterVote>& frame :
       {std::vector<ClusterVote>{Vote(1, 1), Vote(2, 2), Vote(3, 4)},
        std::vector<ClusterVote>{Vote(3, 4), Vote(1, 1), Vote(2, 2)}}) {
    ThresholdController c({.delta = 0.002, .initial = 0.02, .max = 0.1}, 0.1);
    const ThresholdStep step = c.Apply(frame);
    EXPECT_EQ(step.matches, 2U);
    EXPECT_EQ(step.mismatches, 1U);
    EXPECT_FALSE(step.changed()) << step.after;
    EXPECT_EQ(c.threshold(), 0.1);
  }
}

TEST(ThresholdControllerTest, ATieMovesNothingExactly) {
  ThresholdController c({.delta = 0.002, .initial = 0.02, .max = 0.1}, 0.02);
  const ThresholdStep step = c.Apply({Vote(1, 1), Vote(2, 3)});
  EXPECT_FALSE(step.changed());
  EXPECT_EQ(c.threshold(), 0.02);  // bit for bit: no +delta-delta rounding drift
}

TEST(ThresholdControllerTest, ClustersWithoutAMatchDoNotStep) {
  ThresholdController c({.delta = 0.01, .initial = 0.05, .max = 0.1}, 0.05);
  EXPECT_FALSE(c.Apply({ClusterVote{false, 1, -1}, ClusterVote{false, 2, -1}}).changed());
}

TEST(ThresholdControllerTest, UnknownObjectsDoNotVote) {
  ThresholdController c({.delta = 0.01, .initial = 0.05, .max = 0.1}, 0.05);
  // Unknown now, unknown before, and a known label against an unknown track: no step.
  const ThresholdStep step = c.Apply({ClusterVote{true, -1, 2}, ClusterVote{true, -1, -1}, ClusterVote{true, 3, -1}});
  EXPECT_FALSE(step.changed());
  EXPECT_EQ(step.matches + step.mismatches, 0U);
  // The control: a known mismatch among them still steps.
  EXPECT_TRUE(c.Apply({ClusterVote{true, -1, 2}, ClusterVote{true, 1, 2}}).changed());
}

TEST(TrackerTest, IdsPersistThroughSmallChangesAndNewObjectsGetNewIds) {
  Tracker t({.gate_distance = 1.0, .memory_frames = 2});
  auto r = t.Update({{At(0), 1}, {At(10), 2}});
  ASSERT_EQ(r.size(), 2U);
  EXPECT_FALSE(r[0].has_match);
  const std::uint32_t a = r[0].track_id, b = r[1].track_id;
  EXPECT_NE(a, b);
  r = t.Update({{At(10.2), 2}, {At(0.1), 1}, {At(20), 3}});  // order changes, a third appears
  EXPECT_EQ(r[0].track_id, b);
  EXPECT_EQ(r[1].track_id, a);
  EXPECT_NE(r[2].track_id, a);
  EXPECT_NE(r[2].track_id, b);
  EXPECT_TRUE(r[0].has_match);
  EXPECT_EQ(r[0].match_label_id, 2);
  // Algorithm 2's match is ungated: the newcomer still has a nearest previous cluster.
  EXPECT_TRUE(r[2].has_match);
  EXPECT_EQ(r[2].match_label_id, 2);
}

TEST(TrackerTest, ABriefOcclusionKeepsTheIdALongOneDoesNot) {
  Tracker t({.gate_distance = 1.0, .memory_frames = 2});
  const std::uint32_t id = t.Update({{At(0), 1}})[0].track_id;
  t.Update({{At(10), 2}});
  EXPECT_EQ(t.Update({{At(0.1), 1}})[0].track_id, id) << "gone for one frame";
  t.Update({{At(10), 2}});
  t.Update({{At(10), 2}});
  t.Update({{At(10), 2}});
  EXPECT_NE(t.Update({{At(0.1), 1}})[0].track_id, id) << "gone for three frames";
}

TEST(TrackerTest, TwoClustersCannotTakeTheSameTrack) {
  Tracker t({.gate_distance = 1.0, .memory_frames = 0});
  const std::uint32_t id = t.Update({{At(0), 1}})[0].track_id;
  const auto r = t.Update({{At(0.5), 1}, {At(0.2), 1}});
  EXPECT_EQ(r[1].track_id, id) << "the closer one keeps it";
  EXPECT_NE(r[0].track_id, id);
}

}  // namespace
}  // namespace pointcull::service
