#include "core/svm_classifier.h"

#include <omp.h>
#include <svm.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace pointcull::service {
namespace {

constexpr const char* kMagic = "pointcull-model";
constexpr int kFormatVersion = 1;

// libsvm reads and writes models only through file names: go through a private temporary file.
class TempFile {
 public:
  TempFile() {
    char name[] = "/tmp/pointcull-svm-XXXXXX";
    const int fd = mkstemp(name);
    if (fd >= 0) {
      close(fd);
      path_ = name;
    }
  }
  ~TempFile() {
    if (!path_.empty()) std::remove(path_.c_str());
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

void Silence(const char*) {}

// libsvm's reader trusts its input: a file cut short repeats its last support vector into memory
// sized for fewer (a reload of a half-copied file must be refused, not half-read). So the text is
// checked first: the header libsvm needs, then exactly total_sv complete lines of nr_class - 1
// coefficients and ascending index:value pairs within the descriptor, then nothing.
Status CheckLibsvmText(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  long total_sv = -1, nr_class = -1, nr_sv_sum = -1;
  bool rbf = false, c_svc = false;
  for (;;) {
    if (!std::getline(in, line)) return Status(ErrorCode::kInvalidArgument, "libsvm part ends before its SV list");
    if (line == "SV") break;
    std::istringstream fields(line);
    std::string key;
    fields >> key;
    if (key == "svm_type") {
      std::string v;
      fields >> v;
      c_svc = v == "c_svc";
    } else if (key == "kernel_type") {
      std::string v;
      fields >> v;
      rbf = v == "rbf";
    } else if (key == "nr_class") {
      fields >> nr_class;
    } else if (key == "total_sv") {
      fields >> total_sv;
    } else if (key == "nr_sv") {
      nr_sv_sum = 0;
      for (long n = 0; fields >> n;) nr_sv_sum += n;
    }
  }
  if (!c_svc || !rbf) return Status(ErrorCode::kInvalidArgument, "model is not a c_svc with an rbf kernel");
  if (nr_class < 2 || nr_class > 1000) return Status(ErrorCode::kInvalidArgument, "model has a bad nr_class");
  if (total_sv < 1 || total_sv > 10000000 || nr_sv_sum != total_sv) {
    return Status(ErrorCode::kInvalidArgument, "model's total_sv does not match its nr_sv");
  }
  long lines = 0;
  while (std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) {
      if (lines < total_sv) break;
      continue;
    }
    if (lines == total_sv) return Status(ErrorCode::kInvalidArgument, "model has text after its support vectors");
    if (in.eof()) break;  // the last line has no newline: cut short
    std::istringstream fields(line);
    std::string token;
    long coefficients = 0, last_index = 0;
    while (fields >> token) {
      const std::size_t colon = token.find(':');
      char* end = nullptr;
      if (colon == std::string::npos) {
        const double c = std::strtod(token.c_str(), &end);
        if (last_index > 0 || *end != '\0' || !std::isfinite(c)) {
          return Status(ErrorCode::kInvalidArgument, "model support vector " + std::to_string(lines + 1) + " is malformed");
        }
        ++coefficients;
        continue;
      }
      const long index = std::strtol(token.c_str(), &end, 10);
      const double value = end == token.c_str() + colon ? std::strtod(token.c_str() + colon + 1, &end) : 0.0;
      if (*end != '\0' || index <= last_index || index > kLogVectorDim || !std::isfinite(value)) {
        return Status(ErrorCode::kInvalidArgument, "model support vector " + std::to_string(lines + 1) +
                                                       " has a bad feature '" + token + "'");
      }
      last_index = index;
    }
    if (coefficients != nr_class - 1) {
      return Status(ErrorCode::kInvalidArgument, "model support vector " + std::to_string(lines + 1) + " is malformed");
    }
    ++lines;
  }
  if (lines != total_sv) {
    return Status(ErrorCode::kInvalidArgument, "model is cut short: " + std::to_string(lines) + " of " +
                                                   std::to_string(total_sv) + " support vectors");
  }
  return Status();
}

}  // namespace

void SvmClassifier::SingleThreadedKernels() { omp_set_num_threads(1); }

SvmClassifier::~SvmClassifier() {
  if (model_ != nullptr) svm_free_and_destroy_model(&model_);
}

Result<std::unique_ptr<SvmClassifier>> SvmClassifier::Parse(const std::string& text) {
  std::istringstream in(text);
  std::string magic, key;
  int format = 0;
  in >> magic >> format;
  if (magic != kMagic) return Status(ErrorCode::kInvalidArgument, "not a PointCull model file");
  if (format != kFormatVersion) {
    return Status(ErrorCode::kInvalidArgument, "model format " + std::to_string(format) +
                                                   " is not readable by this server (format " +
                                                   std::to_string(kFormatVersion) + ")");
  }
  std::unique_ptr<SvmClassifier> c(new SvmClassifier);
  std::string descriptor;
  for (;;) {
    if (!(in >> key)) return Status(ErrorCode::kInvalidArgument, "model file ends before its libsvm part");
    if (key == "model_id") {
      in >> c->model_id_;
    } else if (key == "version") {
      std::getline(in >> std::ws, c->version_);
    } else if (key == "descriptor") {
      in >> descriptor;
    } else if (key == "epsilon") {
      in >> c->descriptor_.epsilon;
    } else if (key == "labels") {
      std::size_t n = 0;
      in >> n;
      if (n < 2 || n > 1000) return Status(ErrorCode::kInvalidArgument, "model has a bad label count");
      c->labels_.resize(n);
      for (std::string& l : c->labels_) in >> l;
    } else if (key == "unknown_below") {
      in >> c->unknown_below_;
      if (in && !(c->unknown_below_ >= 0 && c->unknown_below_ < 1)) {
        return Status(ErrorCode::kInvalidArgument, "model unknown_below out of [0, 1)");
      }
    } else if (key == "libsvm") {
      break;
    } else {
      return Status(ErrorCode::kInvalidArgument, "unknown model field '" + key + "'");
    }
    if (!in) return Status(ErrorCode::kInvalidArgument, "malformed model field '" + key + "'");
  }
  if (descriptor != DescriptorSettings::kName) {
    return Status(ErrorCode::kInvalidArgument,
                  "model was trained on descriptor '" + descriptor + "'; this server computes '" +
                      DescriptorSettings::kName + "'");
  }
  if (!(c->descriptor_.epsilon > 0 && c->descriptor_.epsilon < 1)) {
    return Status(ErrorCode::kInvalidArgument, "model epsilon out of range");
  }
  if (c->model_id_.empty()) return Status(ErrorCode::kInvalidArgument, "model has no model_id");
  if (c->labels_.empty()) return Status(ErrorCode::kInvalidArgument, "model has no labels");
  std::string svm_text((std::istreambuf_iterator<char>(in >> std::ws)), std::istreambuf_iterator<char>());
  if (Status s = CheckLibsvmText(svm_text); !s.ok()) return s;
  TempFile tmp;
  if (tmp.path().empty()) return Status(ErrorCode::kIo, "cannot create a temporary file");
  std::ofstream(tmp.path()) << svm_text;
  c->model_ = svm_load_model(tmp.path().c_str());
  if (c->model_ == nullptr) return Status(ErrorCode::kInvalidArgument, "libsvm could not read the model");
  if (svm_check_probability_model(c->model_) == 0) {
    return Status(ErrorCode::kInvalidArgument, "model has no probability estimates (train with -b 1)");
  }
  if (svm_get_nr_class(c->model_) > static_cast<int>(c->labels_.size())) {
    return Status(ErrorCode::kInvalidArgument, "model has more classes than label names");
  }
  return c;
}

Result<std::unique_ptr<SvmClassifier>> SvmClassifier::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) return Status(ErrorCode::kIo, "cannot read model file " + path);
  std::stringstream text;
  text << in.rdbuf();
  auto parsed = Parse(text.str());
  if (!parsed.ok()) return Status(parsed.status().code(), path + ": " + parsed.status().message());
  return parsed;
}

Result<std::unique_ptr<SvmClassifier>> SvmClassifier::FromTrained(svm_model* model, std::string model_id,
                                                                  std::string version,
                                                                  std::vector<std::string> labels,
                                                                  DescriptorSettings descriptor) {
  // A freshly trained model points into its training data: detach it by a save/load round trip.
  SvmClassifier tmp;
  tmp.model_ = model;
  tmp.model_id_ = std::move(model_id);
  tmp.version_ = std::move(version);
  tmp.labels_ = std::move(labels);
  tmp.descriptor_ = descriptor;
  const std::string text = tmp.Serialize();
  return Parse(text);
}

std::string SvmClassifier::Serialize() const {
  std::ostringstream out;
  out.precision(17);
  out << kMagic << ' ' << kFormatVersion << '\n'
      << "model_id " << model_id_ << '\n'
      << "version " << version_ << '\n'
      << "descriptor " << DescriptorSettings::kName << '\n'
      << "epsilon " << descriptor_.epsilon << '\n'
      << "labels " << labels_.size();
  for (const std::string& l : labels_) out << ' ' << l;
  if (unknown_below_ > 0) out << "\nunknown_below " << unknown_below_;
  out << "\nlibsvm\n";
  TempFile tmp;
  svm_set_print_string_function(Silence);
  if (!tmp.path().empty() && svm_save_model(tmp.path().c_str(), model_) == 0) {
    std::ifstream in(tmp.path());
    out << in.rdbuf();
  }
  return out.str();
}

Prediction SvmClassifier::Predict(const LogVector& descriptor) const {
  std::array<svm_node, kLogVectorDim + 1> nodes{};
  for (int i = 0; i < kLogVectorDim; ++i) {
    nodes[static_cast<std::size_t>(i)] = svm_node{i + 1, descriptor[static_cast<std::size_t>(i)]};
  }
  nodes[kLogVectorDim] = svm_node{-1, 0.0};
  const int classes = svm_get_nr_class(model_);
  std::vector<int> ids(static_cast<std::size_t>(classes));
  svm_get_labels(model_, ids.data());
  std::vector<double> prob(static_cast<std::size_t>(classes));
  const double label = svm_predict_probability(model_, nodes.data(), prob.data());
  Prediction p;
  p.label_id = static_cast<int>(label);
  for (int k = 0; k < classes; ++k) {
    if (ids[static_cast<std::size_t>(k)] == p.label_id) p.confidence = static_cast<float>(prob[static_cast<std::size_t>(k)]);
  }
  const bool unknown_class = p.label_id >= 0 && static_cast<std::size_t>(p.label_id) < labels_.size() &&
                             labels_[static_cast<std::size_t>(p.label_id)] == kUnknownLabel;
  if (unknown_class || p.confidence < unknown_below_) p.label_id = -1;
  return p;
}

}  // namespace pointcull::service
