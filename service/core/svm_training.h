#ifndef POINTCULL_SERVICE_CORE_SVM_TRAINING_H_
#define POINTCULL_SERVICE_CORE_SVM_TRAINING_H_

// Training and evaluating the descriptor SVM: deterministic stratified k-fold grid search over C and
// gamma, the final probability model, and confusion-matrix evaluation.

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/svm_classifier.h"

namespace pointcull::service {

struct TrainingSample {
  LogVector x{};
  int label = 0;      ///< index into the label names
  std::string group;  ///< where it came from (a capture or scene), for leave-one-group-out
};

struct GridSearchOptions {
  std::vector<double> log2_c = {-1, 1, 3, 5, 7, 9, 11};
  std::vector<double> log2_gamma = {-11, -9, -7, -5, -3, -1, 1};
  int folds = 5;
  std::uint64_t seed = 1;
  /// Called after each (C, gamma) cell with (done, total).
  std::function<void(int, int)> progress;
};

struct GridSearchResult {
  double c = 1, gamma = 1;
  double cv_accuracy = 0;
};

/// Picks the (C, gamma) with the best k-fold accuracy (ties: smaller C, then smaller gamma).
GridSearchResult GridSearch(const std::vector<TrainingSample>& samples, const GridSearchOptions& options);

struct ModelIdentity {
  std::string model_id;
  std::string version;
  std::vector<std::string> labels;
};

/// The out-of-fold prediction of every sample (same folds as GridSearch for the same seed).
std::vector<int> CrossValidate(const std::vector<TrainingSample>& samples, double c, double gamma,
                               int folds, std::uint64_t seed);

/// The out-of-fold prediction of every sample by probability models (same folds as GridSearch):
/// the most probable label and its probability, before any unknown rule.
std::vector<Prediction> CrossValidateProbabilities(const std::vector<TrainingSample>& samples, double c,
                                                   double gamma, int folds, std::uint64_t seed);

/// Right under the open-set rule of SvmClassifier::Predict with threshold `unknown_below`: a known
/// sample when its label is predicted with at least that probability, a sample of
/// `unknown_label` (-1: none in the data) when it is predicted unknown.
double OpenSetAccuracy(const std::vector<TrainingSample>& samples, const std::vector<Prediction>& predicted,
                       int unknown_label, double unknown_below);

/// The threshold of `candidates` with the best OpenSetAccuracy (ties: the smaller).
double ChooseUnknownThreshold(const std::vector<TrainingSample>& samples, const std::vector<Prediction>& predicted,
                              int unknown_label, const std::vector<double>& candidates);

/// C-SVC, RBF kernel, probability estimates, deterministic for `seed`.
Result<std::unique_ptr<SvmClassifier>> TrainClassifier(const std::vector<TrainingSample>& samples,
                                                       double c, double gamma,
                                                       const ModelIdentity& identity,
                                                       const DescriptorSettings& descriptor,
                                                       std::uint64_t seed);

struct Evaluation {
  std::vector<std::vector<int>> confusion;  ///< [true][predicted]
  double accuracy = 0;
  std::vector<double> precision, recall;
};

Evaluation Evaluate(const std::vector<int>& truth, const std::vector<int>& predicted, std::size_t classes);
/// Confusion matrix and per-class precision/recall as an aligned text table.
std::string FormatEvaluation(const Evaluation& e, const std::vector<std::string>& labels);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_SVM_TRAINING_H_
