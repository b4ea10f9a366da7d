// "unknown": the classifier's own class for fragments and merges, and its probability threshold.
#include <gtest/gtest.h>

#include <random>

#include "core/svm_classifier.h"
#include "core/svm_training.h"

namespace pointcull::service {
namespace {

// Three clouds of descriptors around three centres: "a", "b" and the model's "unknown".
std::vector<TrainingSample> Samples(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0, 0.05);
  std::vector<TrainingSample> out;
  for (int label = 0; label < 3; ++label) {
    for (int k = 0; k < 30; ++k) {
      TrainingSample s;
      for (int i = 0; i < kLogVectorDim; ++i) s.x[static_cast<std::size_t>(i)] = (i % 3 == label ? 1.0 : 0.0) + noise(rng);
      s.label = label;
      out.push_back(s);
    }
  }
  return out;
}

LogVector Centre(int label) {
  LogVector x{};
  for (int i = 0; i < kLogVectorDim; ++i) x[static_cast<std::size_t>(i)] = i % 3 == label ? 1.0 : 0.0;
  return x;
}

std::unique_ptr<SvmClassifier> Train() {
  auto model = TrainClassifier(Samples(3), 1, 0.5, {"test", "1", {"a", "b", kUnknownLabel}}, DescriptorSettings{}, 1);
  EXPECT_TRUE(model.ok()) << model.status().ToString();
  return model.ok() ? std::move(model).value() : nullptr;
}

TEST(UnknownLabelTest, TheModelsUnknownClassIsLabelIdMinusOne) {
  const auto model = Train();
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->Predict(Centre(0)).label_id, 0);
  EXPECT_EQ(model->Predict(Centre(1)).label_id, 1);
  const Prediction unknown = model->Predict(Centre(2));
  EXPECT_EQ(unknown.label_id, -1);
  EXPECT_GT(unknown.confidence, 0.5F) << "the confidence is the unknown class's probability";
}

TEST(UnknownLabelTest, BelowTheThresholdAKnownClassIsUnknownAndTheThresholdRoundTrips) {
  auto model = Train();
  ASSERT_NE(model, nullptr);
  // Halfway between a and b: neither is sure.
  LogVector between{};
  for (std::size_t i = 0; i < between.size(); ++i) between[i] = 0.5 * (Centre(0)[i] + Centre(1)[i]);
  const Prediction before = model->Predict(between);
  ASSERT_GE(before.label_id, 0);
  model->set_unknown_below(std::min(0.99, before.confidence + 0.01));
  EXPECT_EQ(model->Predict(between).label_id, -1);
  EXPECT_EQ(model->Predict(Centre(0)).label_id, model->Predict(Centre(0)).confidence >= model->unknown_below() ? 0 : -1);
  auto parsed = SvmClassifier::Parse(model->Serialize());
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_DOUBLE_EQ((*parsed)->unknown_below(), model->unknown_below());
  EXPECT_EQ((*parsed)->Predict(between).label_id, -1);
}

TEST(UnknownLabelTest, AThresholdOutsideZeroToOneIsRefused) {
  const auto model = Train();
  ASSERT_NE(model, nullptr);
  std::string text = model->Serialize();
  text.replace(text.find("\nlibsvm\n"), 8, "\nunknown_below 1.5\nlibsvm\n");
  const auto parsed = SvmClassifier::Parse(text);
  ASSERT_FALSE(parsed.ok());
  EXPECT_NE(parsed.status().message().find("unknown_below"), std::string::npos);
}

TEST(UnknownLabelTest, TheThresholdIsChosenForOpenSetAccuracy) {
  // Out-of-fold: a right and sure, b right but unsure, an unknown sample predicted a, unsure.
  const std::vector<TrainingSample> samples{{{}, 0, ""}, {{}, 1, ""}, {{}, 2, ""}};
  const std::vector<Prediction> predicted{{0, 0.9F}, {1, 0.6F}, {0, 0.45F}};
  EXPECT_DOUBLE_EQ(OpenSetAccuracy(samples, predicted, 2, 0), 2.0 / 3);
  EXPECT_DOUBLE_EQ(OpenSetAccuracy(samples, predicted, 2, 0.5), 1.0);
  EXPECT_DOUBLE_EQ(OpenSetAccuracy(samples, predicted, 2, 0.7), 2.0 / 3);
  EXPECT_DOUBLE_EQ(ChooseUnknownThreshold(samples, predicted, 2, {0, 0.3, 0.5, 0.7}), 0.5);
}

}  // namespace
}  // namespace pointcull::service
