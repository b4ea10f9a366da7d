// pointcull-bench's pieces: the policies' frame choice, the paper's accuracy criterion, and runs of
// the real stack (SDK session -> gRPC -> server with the built-in model) on a short set A lap.
#include <gtest/gtest.h>

#include <algorithm>

#include "support/test_server.h"
#include "paper_bench/policy_run.h"
#include "sim/simulation.h"

namespace pointcull::paper_bench {
namespace {

TEST(UniformChoiceTest, SpreadsTheRequestedCountEvenlyFromTheFirstFrame) {
  const std::vector<bool> c = UniformChoice(10, 4);
  EXPECT_EQ(std::count(c.begin(), c.end(), true), 4);
  EXPECT_TRUE(c[0]);
  EXPECT_TRUE(c[5]);
  EXPECT_FALSE(c[1]);
  const std::vector<bool> capped = UniformChoice(5, 9), none = UniformChoice(5, 0);
  EXPECT_EQ(std::count(capped.begin(), capped.end(), true), 5) << "never more than captured";
  EXPECT_EQ(std::count(none.begin(), none.end(), true), 0);
}

TEST(PoliciesTest, OnlyPointCullsLoopRunsTheObjectGuard) {
  for (const Policy p : AllPolicies()) {
    const SessionOptions o = SessionOptionsFor(p, "127.0.0.1:1", "r", 0.02);
    const bool culling = o.culler.policy.mode != CullMode::kSendAll;
    EXPECT_EQ(o.culler.object_guard.enabled && culling, p == Policy::kPaperLoop) << PolicyName(p);
  }
  ObjectGuardOptions custom;
  custom.link_m = 0.05F;
  EXPECT_EQ(SessionOptionsFor(Policy::kPaperLoop, "127.0.0.1:1", "r", 0.02, custom).culler.object_guard.link_m, 0.05F);
  EXPECT_EQ(SessionOptionsFor(Policy::kEntropyOnly, "127.0.0.1:1", "r", 0.02).culler.policy.mode, CullMode::kDelta)
      << "the same loop, without the guard";
}

TEST(AccuracyCriterionTest, EveryObjectInTheFrameMustCarryItsTrueLabel) {
  const std::vector<TrueObject> truth = {{1, "box", {0, 0, 1.5F}}, {2, "shoe", {0.5F, 0, 1.5F}}};
  std::vector<ObjectLabel> result(2);
  result[0].label = "box";
  result[0].centroid = {0.02F, 0, 1.52F};
  result[0].point_count = 500;
  result[1].label = "shoe";
  result[1].centroid = {0.48F, 0.01F, 1.5F};
  result[1].point_count = 300;
  EXPECT_TRUE(AllLabelled(truth, LabelsByObject(truth, result)));

  // A wrong label, a missing object, or a label too far away from any object fails the frame.
  result[1].label = "box";
  EXPECT_FALSE(AllLabelled(truth, LabelsByObject(truth, result)));
  result[1].label = "shoe";
  result[1].centroid = {0.9F, 0, 1.5F};
  EXPECT_FALSE(AllLabelled(truth, LabelsByObject(truth, result)));
  EXPECT_FALSE(AllLabelled(truth, LabelsByObject(truth, {result[0]})));
  // Of two clusters on one object, the larger decides.
  std::vector<ObjectLabel> split = {result[0], result[0]};
  split[1].label = "shoe";
  split[1].point_count = 40;
  const auto labels = LabelsByObject(truth, split);
  EXPECT_EQ(labels.at(1), "box");
}

std::vector<CapturedFrame> ShortLap() {
  const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA, 1, 8);
  sim::Renderer renderer;
  sim::SimFrame frame;
  std::vector<CapturedFrame> frames;
  for (std::size_t k = 0; k < lap.poses.size(); ++k) {
    sim::RenderCaptureFrame(renderer, lap, k, 1, frame);
    frames.push_back(CapturedFrame{"A/" + std::to_string(k), frame.cloud, true, ObjectsInFrame(lap.scene, frame)});
  }
  return frames;
}

TEST(PaperBenchRunTest, PoliciesRunThroughTheRealStackDeterministically) {
  testing::TestServer server;
  const std::vector<CapturedFrame> frames = ShortLap();
  ASSERT_GE(frames.size(), 8U);
  for (const auto& f : frames) ASSERT_FALSE(f.truth.empty()) << f.name << ": set A's objects are in view";
  RunSettings settings;
  settings.target = server.address();
  settings.robot_id = "bench-test";

  auto all = RunPolicy(frames, Policy::kSendAll, settings);
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  EXPECT_EQ(all->sent, frames.size());
  EXPECT_EQ(all->errors, 0U);
  EXPECT_GT(all->correct, frames.size() / 2) << "the built-in model labels set A";
  EXPECT_GT(all->wire_bytes, 0U);
  EXPECT_LT(all->wire_bytes * 1000, all->raw_bytes) << "over 1000x fewer bytes than raw frames";
  std::size_t phantoms = 0, right = 0, objects = 0;
  for (std::size_t t = 0; t < frames.size(); ++t) {
    const FrameRecord& f = all->frames[t];
    const auto scored = std::count_if(frames[t].truth.begin(), frames[t].truth.end(),
                                      [](const TrueObject& o) { return o.scored; });
    EXPECT_EQ(f.true_objects, static_cast<std::size_t>(scored)) << "objects under kMinVisiblePixels are not scored";
    EXPECT_LE(f.labelled_right, f.true_objects);
    EXPECT_EQ(f.correct, f.labelled_right == f.true_objects) << "per object and per frame: one criterion";
    phantoms += f.phantoms, right += f.labelled_right, objects += f.true_objects;
  }
  EXPECT_EQ(all->phantoms, phantoms);
  EXPECT_EQ(all->labelled_right, right);
  EXPECT_EQ(all->true_objects, objects);

  auto loop = RunPolicy(frames, Policy::kPaperLoop, settings);
  auto again = RunPolicy(frames, Policy::kPaperLoop, settings);
  ASSERT_TRUE(loop.ok() && again.ok());
  EXPECT_TRUE(loop->frames.front().sent) << "the first frame always goes";
  EXPECT_LE(loop->sent, frames.size());
  ASSERT_EQ(loop->frames.size(), again->frames.size());
  for (std::size_t t = 0; t < frames.size(); ++t) {
    EXPECT_EQ(loop->frames[t].sent, again->frames[t].sent) << t;
    EXPECT_EQ(loop->frames[t].correct, again->frames[t].correct) << t;
    EXPECT_DOUBLE_EQ(loop->frames[t].entropy, all->frames[t].entropy) << "same frames, same entropy";
  }

  settings.uniform_choice = UniformChoice(frames.size(), 3);
  auto uniform = RunPolicy(frames, Policy::kUniform, settings);
  ASSERT_TRUE(uniform.ok());
  EXPECT_EQ(uniform->sent, 3U);
  // The fixed-threshold rule keeps its threshold whatever the server pushes.
  auto reference = RunPolicy(frames, Policy::kReferenceRule, settings);
  ASSERT_TRUE(reference.ok());
  for (const FrameRecord& f : reference->frames) EXPECT_DOUBLE_EQ(f.threshold, settings.initial_threshold);
}

}  // namespace
}  // namespace pointcull::paper_bench
