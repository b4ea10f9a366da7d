#ifndef POINTCULL_SERVICE_CORE_SVM_CLASSIFIER_H_
#define POINTCULL_SERVICE_CORE_SVM_CLASSIFIER_H_

// A libsvm C-SVC over log-Euclidean covariance descriptors. With the sqrt(2)-weighted upper
// triangle of log C as the feature vector (spd_log.h), libsvm's own RBF kernel
// exp(-gamma ||u - v||^2) is exactly exp(-gamma ||log C1 - log C2||_F^2), the paper's Eq. 5.
//
// Model file: a text header with the descriptor settings, labels and identity, then libsvm's own
// model text:
//   pointcull-model 1
//   model_id <id>
//   version <text>
//   descriptor <DescriptorSettings::kName>
//   epsilon <double>
//   labels <n> <name 0> ... <name n-1>
//   unknown_below <probability>      (optional: see Predict)
//   libsvm
//   <svm_save_model output>

#include <memory>
#include <string>
#include <vector>

#include "pointcull/status.h"
#include "core/covariance_descriptor.h"
#include "core/spd_log.h"

struct svm_model;

namespace pointcull::service {

/// The label of what the model does not know: a fragment of an object, two objects taken as one,
/// an object of no class it was trained on. Objects so labelled carry label_id -1.
inline constexpr const char* kUnknownLabel = "unknown";

struct Prediction {
  int label_id = -1;        ///< -1: unknown
  float confidence = 0.0F;  ///< libsvm's probability estimate of the most probable class
};

/// Thread-safety: Predict() is const and safe to call concurrently.
/// Debian's libsvm evaluates kernels in an OpenMP parallel loop; a server that already runs one
/// frame per core calls SingleThreadedKernels() on each worker thread so that predictions do not
/// start thread teams of their own on cores the other workers are using.
class SvmClassifier {
 public:
  /// Makes libsvm's OpenMP loops run on the calling thread only.
  static void SingleThreadedKernels();

  /// Parses a model file's text; kInvalidArgument names what this server cannot reproduce
  /// (another descriptor, format version, or a model without probability estimates).
  static Result<std::unique_ptr<SvmClassifier>> Parse(const std::string& text);
  static Result<std::unique_ptr<SvmClassifier>> Load(const std::string& path);
  ~SvmClassifier();

  /// The most probable class, or unknown (label_id -1) when that class is the model's own
  /// "unknown" class (trained on fragments and merges) or its probability is below
  /// unknown_below().
  Prediction Predict(const LogVector& descriptor) const;
  std::string Serialize() const;

  const std::string& model_id() const { return model_id_; }
  const std::string& version() const { return version_; }
  const std::vector<std::string>& labels() const { return labels_; }
  const DescriptorSettings& descriptor() const { return descriptor_; }
  double unknown_below() const { return unknown_below_; }
  /// For the trainer, which chooses it by cross-validation; 0 = never unknown by probability.
  void set_unknown_below(double p) { unknown_below_ = p; }

  /// Builds a classifier around a trained libsvm model (takes ownership).
  static Result<std::unique_ptr<SvmClassifier>> FromTrained(svm_model* model, std::string model_id,
                                                            std::string version,
                                                            std::vector<std::string> labels,
                                                            DescriptorSettings descriptor);

 private:
  SvmClassifier() = default;
  svm_model* model_ = nullptr;
  std::string model_id_, version_;
  std::vector<std::string> labels_;
  DescriptorSettings descriptor_;
  double unknown_below_ = 0;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_SVM_CLASSIFIER_H_
