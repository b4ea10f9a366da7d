#ifndef POINTCULL_SERVICE_CORE_MODEL_STORE_H_
#define POINTCULL_SERVICE_CORE_MODEL_STORE_H_

// The model new sessions are accepted with, and its replacement without downtime. A session holds
// the model it was accepted with (a shared_ptr) until its stream ends: Algorithm 2 compares a
// track's labels frame to frame, and a model swapped under it would read as label mismatches and
// lower its threshold for nothing. A reload reads and checks the whole file before the swap, so a
// bad or half-copied file leaves the old model serving.

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

#include "pointcull/status.h"
#include "core/svm_classifier.h"

namespace pointcull::service {

/// Where a model came from, as logs and metrics say it.
inline constexpr const char* kBuiltInModelSource = "(built-in)";

struct ModelReload {
  /// The file was read, checked and is now what new sessions get.
  bool ok = false;
  /// Why not, when !ok.
  Status error;
  /// The model new sessions get after the reload (the old one when it failed).
  std::shared_ptr<const SvmClassifier> current;
  /// The model it replaced (null when it failed).
  std::shared_ptr<const SvmClassifier> previous;
};

/// Thread-safety: Current() from any thread, at any time (a leaf lock, held for a pointer copy);
/// Reload() from any thread, one at a time (later calls wait for the one running).
class ModelStore {
 public:
  /// `path` empty: the built-in model; Reload() then has no file to read and fails, saying so.
  static Result<std::unique_ptr<ModelStore>> Open(const std::string& path);

  std::shared_ptr<const SvmClassifier> Current() const;
  /// Reads the file again; swaps the model in only when it parses and checks completely.
  ModelReload Reload();
  /// The file, or kBuiltInModelSource.
  const std::string& source() const { return source_; }
  /// Whether the file now is another version than the one Open() or the last Reload() read (read
  /// well or not: a bad file is not worth reading again until it changes). False for the built-in
  /// model and while the file is missing (mid-rename, or removed). For a watch of the file: the
  /// version is noted as each read starts, so a file replaced before the watch's first look is
  /// still a change.
  bool FileChangedSinceRead() const;

  /// What tells one version of a file from the next: a rename brings a new inode, a rewrite in
  /// place a new size or modification time.
  struct FileVersion {
    bool exists = false;
    std::uint64_t device = 0, inode = 0, size = 0;
    std::int64_t mtime_ns = 0;
    bool operator==(const FileVersion&) const = default;
  };

 private:
  ModelStore(std::string path, std::shared_ptr<const SvmClassifier> model, FileVersion read);

  const std::string path_;
  const std::string source_;
  std::mutex reload_mu_;  // one reload at a time; never held with mu_ across a call out
  mutable std::mutex mu_;
  std::shared_ptr<const SvmClassifier> current_;
  FileVersion read_;  // the version last read (under mu_)
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_MODEL_STORE_H_
