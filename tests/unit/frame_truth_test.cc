// pointcull-bench's scoring of a result against a frame's truth, on objects placed by hand: the
// one matching rule (nearest true object within 15 cm) behind accuracy, phantom objects and the
// share of true objects labelled right.
#include "paper_bench/frame_truth.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "paper_bench/table_report.h"

namespace pointcull::paper_bench {
namespace {

ObjectLabel Found(const std::string& label, std::array<float, 3> centroid, std::uint32_t points = 500) {
  ObjectLabel o;
  o.label = label;
  o.centroid = centroid;
  o.point_count = points;
  return o;
}

const std::vector<TrueObject> kTwoObjects = {{1, "box", {0, 0, 1.5F}}, {2, "shoe", {0.5F, 0, 1.5F}}};

TEST(FrameTruthTest, EveryObjectLabelledAndNothingElseFound) {
  const ResultMatch m =
      MatchResult(kTwoObjects, {Found("box", {0.02F, 0, 1.52F}), Found("shoe", {0.48F, 0.01F, 1.5F})});
  EXPECT_EQ(m.phantoms, 0U);
  EXPECT_EQ(m.object_of, (std::vector<int>{1, 2}));
  const FrameScore s = ScoreFrame(kTwoObjects, m);
  EXPECT_EQ(s.true_objects, 2U);
  EXPECT_EQ(s.labelled_right, 2U);
  EXPECT_EQ(s.phantoms, 0U);
  EXPECT_TRUE(s.correct());
}

TEST(FrameTruthTest, AResultObjectWhereThereIsNoObjectIsAPhantomWhateverItsLabel) {
  // Both objects right, plus a "mug" 40 cm from anything and a fragment the classifier calls
  // "unknown" 20 cm from the box: two phantoms. The frame still counts as correct (accuracy asks
  // only that every true object carries its label).
  const std::vector<ObjectLabel> result = {Found("box", {0, 0, 1.5F}), Found("mug", {-0.4F, 0, 1.5F}),
                                           Found("shoe", {0.5F, 0, 1.5F}), Found("unknown", {0, 0.2F, 1.5F}, 2000)};
  const ResultMatch m = MatchResult(kTwoObjects, result);
  EXPECT_EQ(m.phantoms, 2U);
  EXPECT_EQ(m.object_of, (std::vector<int>{1, ResultMatch::kNoObject, 2, ResultMatch::kNoObject}));
  EXPECT_EQ(m.labels.at(1), "box") << "a phantom, however large, labels no object";
  const FrameScore s = ScoreFrame(kTwoObjects, m);
  EXPECT_EQ(s.phantoms, 2U);
  EXPECT_EQ(s.labelled_right, 2U);
  EXPECT_TRUE(s.correct());
  // An empty label (label_id -1 on the wire) is no different.
  EXPECT_EQ(MatchResult(kTwoObjects, {Found("", {0.3F, 0.3F, 1.5F})}).phantoms, 1U);
}

TEST(FrameTruthTest, AGlimpseOfAnObjectIsNotScoredButWhatLiesOnItIsNoPhantom) {
  // The shoe shows fewer than kMinVisiblePixels: its label is not asked for, and the large wrong
  // cluster on it neither is a phantom nor labels the box 12 cm away.
  const std::vector<TrueObject> truth = {{1, "box", {0, 0, 1.5F}}, {2, "shoe", {0.2F, 0, 1.5F}, false}};
  const ResultMatch m = MatchResult(truth, {Found("box", {0, 0, 1.5F}), Found("mug", {0.12F, 0, 1.5F}, 5000)});
  EXPECT_EQ(m.phantoms, 0U);
  EXPECT_EQ(m.labels.at(1), "box");
  const FrameScore s = ScoreFrame(truth, m);
  EXPECT_EQ(s.true_objects, 1U);
  EXPECT_TRUE(s.correct());
  // Scored, the shoe without its label makes the frame wrong.
  const std::vector<TrueObject> scored = {{1, "box", {0, 0, 1.5F}}, {2, "shoe", {0.2F, 0, 1.5F}}};
  EXPECT_FALSE(ScoreFrame(scored, MatchResult(scored, {Found("box", {0, 0, 1.5F})})).correct());
}

TEST(FrameTruthTest, TheFifteenCentimetreRuleDecidesBetweenLabelAndPhantom) {
  const std::vector<TrueObject> one = {{7, "box", {0, 0, 1.5F}}};
  EXPECT_EQ(MatchResult(one, {Found("box", {0.149F, 0, 1.5F})}).phantoms, 0U);
  EXPECT_EQ(MatchResult(one, {Found("box", {0.151F, 0, 1.5F})}).phantoms, 1U);
  EXPECT_EQ(MatchResult({}, {Found("box", {0, 0, 1.5F})}).phantoms, 1U) << "no object in view at all";
}

TEST(FrameTruthTest, AnUnlabelledOrMislabelledObjectCountsPerObjectAndFailsTheFrame) {
  const std::vector<TrueObject> three = {kTwoObjects[0], kTwoObjects[1], {3, "mug", {0, 0.5F, 1.5F}}};
  // The mug is not found; the shoe's cluster is "unknown".
  const ResultMatch m = MatchResult(three, {Found("box", {0, 0, 1.5F}), Found("unknown", {0.5F, 0, 1.5F})});
  EXPECT_EQ(m.phantoms, 0U) << "an unknown on a true object is a wrong label, not a phantom";
  const FrameScore s = ScoreFrame(three, m);
  EXPECT_EQ(s.true_objects, 3U);
  EXPECT_EQ(s.labelled_right, 1U);
  EXPECT_FALSE(s.correct());
  EXPECT_FALSE(AllLabelled(three, m.labels));
  // Of two clusters on one object the larger labels it, for the share as for accuracy.
  const ResultMatch split = MatchResult(kTwoObjects, {Found("shoe", {0, 0, 1.5F}, 40),
                                                      Found("box", {0, 0.01F, 1.5F}, 400),
                                                      Found("shoe", {0.5F, 0, 1.5F})});
  EXPECT_EQ(split.phantoms, 0U) << "a second cluster on an object is no phantom";
  EXPECT_EQ(ScoreFrame(kTwoObjects, split).labelled_right, 2U);
}

TEST(FrameTruthTest, ACulledFrameIsScoredOnTheLabelsInEffect) {
  // Matched on the transmitted frame (box, shoe and one phantom); the next, culled, capture has the
  // box and a mug that came into view: the mug is unlabelled, the phantom is still in effect.
  const ResultMatch in_effect = MatchResult(
      kTwoObjects, {Found("box", {0, 0, 1.5F}), Found("shoe", {0.5F, 0, 1.5F}), Found("box", {1, 1, 1.5F})});
  const std::vector<TrueObject> next = {{1, "box", {0.1F, 0, 1.4F}}, {3, "mug", {0.3F, 0, 1.4F}}};
  const FrameScore s = ScoreFrame(next, in_effect);
  EXPECT_EQ(s.true_objects, 2U);
  EXPECT_EQ(s.labelled_right, 1U);
  EXPECT_EQ(s.phantoms, 1U);
  EXPECT_FALSE(s.correct());
  // Before any result: nothing labelled, nothing found.
  const FrameScore none = ScoreFrame(next, ResultMatch{});
  EXPECT_EQ(none.labelled_right, 0U);
  EXPECT_EQ(none.phantoms, 0U);
}

TEST(FrameTruthTest, TotalsArePerCapturedFrameAndPerTrueObject) {
  SetRuns set{"C", true, {}};
  PolicyRun a, b;
  a.policy = b.policy = Policy::kSendAll;
  a.frames.resize(4);
  b.frames.resize(6);
  a.phantoms = 1, a.true_objects = 8, a.labelled_right = 6;
  b.phantoms = 2, b.true_objects = 12, b.labelled_right = 12;
  set.runs = {{1, a}, {2, b}};
  const PolicyTotals t = Totals(set, Policy::kSendAll);
  EXPECT_DOUBLE_EQ(t.phantoms_per_frame(), 0.3);
  EXPECT_DOUBLE_EQ(t.object_share(), 90.0);
  EXPECT_DOUBLE_EQ(Totals(set, Policy::kPaperLoop).phantoms_per_frame(), 0.0) << "no run, no figure";
}

}  // namespace
}  // namespace pointcull::paper_bench
