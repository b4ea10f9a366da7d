// The classifier, its model file and the built-in model, against simulated views.
#include <gtest/gtest.h>

#include <fstream>

#include "core/frame_pipeline.h"
#include "core/svm_classifier.h"
#include "core/svm_training.h"
#include "core/training_data.h"
#include "models/default_model.h"
#include "sim/simulation.h"
#include "train/clutter_scenes.h"

namespace pointcull::service {
namespace {

// Held-out views: other noise seed, and poses halfway between the training views.
std::vector<TrainingSample> HeldOutViews(int per_object, std::uint64_t seed) {
  FrameFilter filter;
  const FramePipeline pipeline(PipelineOptions{}, nullptr);
  std::vector<TrainingSample> out;
  sim::Renderer renderer;
  sim::SimFrame frame;
  const auto classes = sim::AllClasses();
  for (std::size_t c = 0; c < classes.size(); ++c) {
    sim::Capture capture;
    capture.scene = sim::MakeSingleObjectScene(classes[c]);
    auto orbit = sim::TrainingOrbit(per_object);
    orbit.start_angle_rad = static_cast<float>(0.5 * 2 * M_PI / 36);
    orbit.radius_m = 1.45F;
    capture.poses = sim::Orbit(0, 0, orbit);
    for (std::size_t k = 0; k < capture.poses.size(); ++k) {
      sim::RenderCaptureFrame(renderer, capture, k, seed, frame);
      if (auto s = SampleFromView(frame.cloud, filter, pipeline, static_cast<int>(c), "held-out")) {
        out.push_back(*s);
      }
    }
  }
  return out;
}

TEST(DefaultModelTest, ParsesAndNamesThePapersSixObjects) {
  auto model = SvmClassifier::Parse(DefaultModelText());
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  EXPECT_EQ((*model)->model_id(), "default-sim6");
  EXPECT_EQ((*model)->labels(),
            (std::vector<std::string>{"box", "coffee_can", "water_heater", "paper_roll", "shoe", "shuttle"}));
}

TEST(DefaultModelTest, RecognisesHeldOutSimulatedViews) {
  auto model = SvmClassifier::Parse(DefaultModelText());
  ASSERT_TRUE(model.ok());
  const auto views = HeldOutViews(8, 4242);
  ASSERT_EQ(views.size(), 48U);
  int correct = 0;
  for (const auto& s : views) {
    const Prediction p = (*model)->Predict(s.x);
    correct += p.label_id == s.label ? 1 : 0;
    EXPECT_GE(p.confidence, 0.0F);
    EXPECT_LE(p.confidence, 1.0F);
  }
  EXPECT_GE(correct, 46) << "at least 95% of 48 held-out views";
}

TEST(SvmTrainingTest, TrainingIsDeterministicAndTheModelRoundTrips) {
  auto views = HeldOutViews(6, 7);
  GridSearchOptions grid;
  grid.log2_c = {1, 5};
  grid.log2_gamma = {-7, -3};
  const auto best = GridSearch(views, grid);
  EXPECT_GT(best.cv_accuracy, 0.8);
  const ModelIdentity id{"test", "t1", {"box", "coffee_can", "water_heater", "paper_roll", "shoe", "shuttle"}};
  auto a = TrainClassifier(views, best.c, best.gamma, id, DescriptorSettings{}, 3);
  auto b = TrainClassifier(views, best.c, best.gamma, id, DescriptorSettings{}, 3);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ((*a)->Serialize(), (*b)->Serialize());
  auto reparsed = SvmClassifier::Parse((*a)->Serialize());
  ASSERT_TRUE(reparsed.ok()) << reparsed.status().ToString();
  for (const auto& s : views) EXPECT_EQ((*reparsed)->Predict(s.x).label_id, (*a)->Predict(s.x).label_id);
}

TEST(SvmClassifierTest, RefusesModelsItCannotReproduce) {
  const std::string good = DefaultModelText();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    text.replace(text.find(from), from.size(), to);
    return SvmClassifier::Parse(text);
  };
  auto other_descriptor = with(DescriptorSettings::kName, "cov9-some-other-features-v7");
  ASSERT_FALSE(other_descriptor.ok());
  EXPECT_NE(other_descriptor.status().message().find("trained on descriptor"), std::string::npos);
  auto other_format = with("pointcull-model 1", "pointcull-model 2");
  ASSERT_FALSE(other_format.ok());
  EXPECT_NE(other_format.status().message().find("format 2"), std::string::npos);
  EXPECT_FALSE(SvmClassifier::Parse("hello").ok());
  EXPECT_FALSE(with("probA", "nothing").ok()) << "no probability estimates";
  EXPECT_EQ(SvmClassifier::Load("/nonexistent/model").status().code(), ErrorCode::kIo);
}

TEST(ClutterSceneSamplesTest, ClustersOfRandomTablesAreLabelledByTheSimulatorsTruth) {
  FrameFilter filter;
  const FramePipeline pipeline(PipelineOptions{}, nullptr);
  train::ClutterSceneOptions options;
  options.layouts = 2;
  options.views_per_layout = 3;
  train::ClutterSampleCounts counts;
  const auto samples = train::ClutterSceneSamples(options, 5, filter, pipeline, 6, &counts);
  ASSERT_FALSE(samples.empty());
  EXPECT_GT(counts.objects, 0);
  int known = 0, unknown = 0;
  for (const auto& s : samples) {
    ASSERT_GE(s.label, 0);
    ASSERT_LE(s.label, 6);
    (s.label == 6 ? unknown : known) += 1;
  }
  EXPECT_EQ(known, counts.objects);
  EXPECT_EQ(unknown, counts.fragments + counts.merges + counts.floor);
  // The same seed gives the same samples.
  const auto again = train::ClutterSceneSamples(options, 5, filter, pipeline, 6);
  ASSERT_EQ(again.size(), samples.size());
  for (std::size_t i = 0; i < samples.size(); ++i) EXPECT_EQ(again[i].x, samples[i].x);
  // The default model names most of the whole objects right.
  auto model = SvmClassifier::Parse(DefaultModelText());
  ASSERT_TRUE(model.ok());
  int right = 0;
  for (const auto& s : samples) right += s.label < 6 && (*model)->Predict(s.x).label_id == s.label ? 1 : 0;
  EXPECT_GE(right * 10, known * 7) << right << " of " << known;
}

}  // namespace
}  // namespace pointcull::service
