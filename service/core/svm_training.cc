#include "core/svm_training.h"

#include <svm.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <random>
#include <sstream>

namespace pointcull::service {
namespace {

void Silence(const char*) {}

// A libsvm problem over samples[rows]; owns the node storage libsvm points into.
class Problem {
 public:
  Problem(const std::vector<TrainingSample>& samples, const std::vector<std::size_t>& rows) {
    nodes_.resize(rows.size() * (kLogVectorDim + 1));
    x_.resize(rows.size());
    y_.resize(rows.size());
    for (std::size_t r = 0; r < rows.size(); ++r) {
      svm_node* row = &nodes_[r * (kLogVectorDim + 1)];
      for (int i = 0; i < kLogVectorDim; ++i) row[i] = svm_node{i + 1, samples[rows[r]].x[static_cast<std::size_t>(i)]};
      row[kLogVectorDim] = svm_node{-1, 0};
      x_[r] = row;
      y_[r] = samples[rows[r]].label;
    }
    problem_.l = static_cast<int>(rows.size());
    problem_.x = x_.data();
    problem_.y = y_.data();
  }
  const svm_problem* get() const { return &problem_; }

 private:
  std::vector<svm_node> nodes_;
  std::vector<svm_node*> x_;
  std::vector<double> y_;
  svm_problem problem_{};
};

svm_parameter Parameters(double c, double gamma, bool probability) {
  svm_parameter p{};
  p.svm_type = C_SVC;
  p.kernel_type = RBF;
  p.gamma = gamma;
  p.C = c;
  p.cache_size = 64;
  p.eps = 1e-3;
  p.shrinking = 1;
  p.probability = probability ? 1 : 0;
  return p;
}

void ToNodes(const LogVector& v, std::vector<svm_node>& nodes) {
  nodes.resize(kLogVectorDim + 1);
  for (int i = 0; i < kLogVectorDim; ++i) nodes[static_cast<std::size_t>(i)] = svm_node{i + 1, v[static_cast<std::size_t>(i)]};
  nodes[kLogVectorDim] = svm_node{-1, 0};
}

// Stratified folds: each label's samples are shuffled and dealt round-robin.
std::vector<int> AssignFolds(const std::vector<TrainingSample>& samples, int folds, std::uint64_t seed) {
  std::map<int, std::vector<std::size_t>> by_label;
  for (std::size_t i = 0; i < samples.size(); ++i) by_label[samples[i].label].push_back(i);
  std::mt19937_64 rng(seed);
  std::vector<int> fold(samples.size(), 0);
  int next = 0;
  for (auto& [label, rows] : by_label) {
    std::shuffle(rows.begin(), rows.end(), rng);
    for (std::size_t r : rows) fold[r] = next++ % folds;
  }
  return fold;
}

}  // namespace

namespace {

// One model per fold (as AssignFolds deals them), then predict(model, i) for each sample i the fold
// held out. Probability models are seeded per fold: libsvm's calibration shuffles with rand().
template <typename Predict>
void ForEachFold(const std::vector<TrainingSample>& samples, double c, double gamma, int folds, std::uint64_t seed,
                 bool probability, Predict predict) {
  svm_set_print_string_function(Silence);
  folds = std::max(2, folds);
  const std::vector<int> fold = AssignFolds(samples, folds, seed);
  for (int f = 0; f < folds; ++f) {
    std::vector<std::size_t> train;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (fold[i] != f) train.push_back(i);
    }
    Problem problem(samples, train);
    const svm_parameter param = Parameters(c, gamma, probability);
    if (probability) std::srand(static_cast<unsigned>(seed) + static_cast<unsigned>(f));
    svm_model* model = svm_train(problem.get(), &param);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      if (fold[i] == f) predict(model, i);
    }
    svm_free_and_destroy_model(&model);
  }
}

}  // namespace

std::vector<int> CrossValidate(const std::vector<TrainingSample>& samples, double c, double gamma,
                               int folds, std::uint64_t seed) {
  std::vector<int> predicted(samples.size(), -1);
  std::vector<svm_node> nodes;
  ForEachFold(samples, c, gamma, folds, seed, false, [&](svm_model* model, std::size_t i) {
    ToNodes(samples[i].x, nodes);
    predicted[i] = static_cast<int>(svm_predict(model, nodes.data()));
  });
  return predicted;
}

std::vector<Prediction> CrossValidateProbabilities(const std::vector<TrainingSample>& samples, double c,
                                                   double gamma, int folds, std::uint64_t seed) {
  std::vector<Prediction> predicted(samples.size());
  std::vector<svm_node> nodes;
  ForEachFold(samples, c, gamma, folds, seed, true, [&](svm_model* model, std::size_t i) {
    const int classes = svm_get_nr_class(model);
    std::vector<int> ids(static_cast<std::size_t>(classes));
    svm_get_labels(model, ids.data());
    std::vector<double> prob(static_cast<std::size_t>(classes));
    ToNodes(samples[i].x, nodes);
    const int label = static_cast<int>(svm_predict_probability(model, nodes.data(), prob.data()));
    predicted[i].label_id = label;
    for (int k = 0; k < classes; ++k) {
      if (ids[static_cast<std::size_t>(k)] == label) predicted[i].confidence = static_cast<float>(prob[static_cast<std::size_t>(k)]);
    }
  });
  return predicted;
}

double OpenSetAccuracy(const std::vector<TrainingSample>& samples, const std::vector<Prediction>& predicted,
                       int unknown_label, double unknown_below) {
  if (samples.empty()) return 0;
  int right = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const bool unknown = predicted[i].label_id == unknown_label || predicted[i].confidence < unknown_below;
    right += samples[i].label == unknown_label ? unknown : (!unknown && predicted[i].label_id == samples[i].label);
  }
  return static_cast<double>(right) / static_cast<double>(samples.size());
}

double ChooseUnknownThreshold(const std::vector<TrainingSample>& samples, const std::vector<Prediction>& predicted,
                              int unknown_label, const std::vector<double>& candidates) {
  double best = 0, best_accuracy = -1;
  for (double t : candidates) {
    const double accuracy = OpenSetAccuracy(samples, predicted, unknown_label, t);
    if (accuracy > best_accuracy + 1e-12 || (std::abs(accuracy - best_accuracy) <= 1e-12 && t < best)) {
      best_accuracy = accuracy;
      best = t;
    }
  }
  return best;
}

GridSearchResult GridSearch(const std::vector<TrainingSample>& samples, const GridSearchOptions& options) {
  GridSearchResult best;
  best.cv_accuracy = -1;
  const int total = static_cast<int>(options.log2_c.size() * options.log2_gamma.size());
  int done = 0;
  for (double lc : options.log2_c) {
    for (double lg : options.log2_gamma) {
      const double c = std::exp2(lc), gamma = std::exp2(lg);
      const std::vector<int> predicted = CrossValidate(samples, c, gamma, options.folds, options.seed);
      int correct = 0;
      for (std::size_t i = 0; i < samples.size(); ++i) correct += predicted[i] == samples[i].label ? 1 : 0;
      const double accuracy = static_cast<double>(correct) / static_cast<double>(samples.size());
      if (accuracy > best.cv_accuracy + 1e-12) best = GridSearchResult{c, gamma, accuracy};
      if (options.progress) options.progress(++done, total);
    }
  }
  return best;
}

Result<std::unique_ptr<SvmClassifier>> TrainClassifier(const std::vector<TrainingSample>& samples,
                                                       double c, double gamma,
                                                       const ModelIdentity& identity,
                                                       const DescriptorSettings& descriptor,
                                                       std::uint64_t seed) {
  if (samples.size() < 4) return Status(ErrorCode::kInvalidArgument, "too few training samples");
  svm_set_print_string_function(Silence);
  std::vector<std::size_t> all(samples.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  Problem problem(samples, all);
  const svm_parameter param = Parameters(c, gamma, true);
  if (const char* error = svm_check_parameter(problem.get(), &param)) {
    return Status(ErrorCode::kInvalidArgument, std::string("libsvm: ") + error);
  }
  // libsvm's probability calibration shuffles with rand(): seed it for a reproducible model.
  std::srand(static_cast<unsigned>(seed));
  svm_model* model = svm_train(problem.get(), &param);
  return SvmClassifier::FromTrained(model, identity.model_id, identity.version, identity.labels,
                                    descriptor);
}

Evaluation Evaluate(const std::vector<int>& truth, const std::vector<int>& predicted, std::size_t classes) {
  Evaluation e;
  e.confusion.assign(classes, std::vector<int>(classes, 0));
  int correct = 0;
  for (std::size_t i = 0; i < truth.size(); ++i) {
    if (truth[i] < 0 || predicted[i] < 0 || static_cast<std::size_t>(truth[i]) >= classes ||
        static_cast<std::size_t>(predicted[i]) >= classes) {
      continue;
    }
    ++e.confusion[static_cast<std::size_t>(truth[i])][static_cast<std::size_t>(predicted[i])];
    correct += truth[i] == predicted[i] ? 1 : 0;
  }
  e.accuracy = truth.empty() ? 0 : static_cast<double>(correct) / static_cast<double>(truth.size());
  e.precision.assign(classes, 0);
  e.recall.assign(classes, 0);
  for (std::size_t k = 0; k < classes; ++k) {
    int col = 0, row = 0;
    for (std::size_t j = 0; j < classes; ++j) col += e.confusion[j][k], row += e.confusion[k][j];
    e.precision[k] = col ? static_cast<double>(e.confusion[k][k]) / col : 0;
    e.recall[k] = row ? static_cast<double>(e.confusion[k][k]) / row : 0;
  }
  return e;
}

std::string FormatEvaluation(const Evaluation& e, const std::vector<std::string>& labels) {
  std::ostringstream out;
  char line[256];
  std::snprintf(line, sizeof(line), "%-14s", "true\\pred");
  out << line;
  for (const std::string& l : labels) {
    std::snprintf(line, sizeof(line), " %8.8s", l.c_str());
    out << line;
  }
  out << "   precision  recall\n";
  for (std::size_t k = 0; k < labels.size(); ++k) {
    std::snprintf(line, sizeof(line), "%-14s", labels[k].c_str());
    out << line;
    for (std::size_t j = 0; j < labels.size(); ++j) {
      std::snprintf(line, sizeof(line), " %8d", e.confusion[k][j]);
      out << line;
    }
    std::snprintf(line, sizeof(line), "   %8.1f%% %6.1f%%\n", 100 * e.precision[k], 100 * e.recall[k]);
    out << line;
  }
  std::snprintf(line, sizeof(line), "accuracy %.2f%%\n", 100 * e.accuracy);
  out << line;
  return out.str();
}

}  // namespace pointcull::service
