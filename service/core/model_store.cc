#include "core/model_store.h"

#include <sys/stat.h>

#include "models/default_model.h"

namespace pointcull::service {
namespace {

ModelStore::FileVersion VersionOf(const std::string& path) {
  struct stat st {};
  if (path.empty() || ::stat(path.c_str(), &st) != 0) return {};
  return {true, static_cast<std::uint64_t>(st.st_dev), static_cast<std::uint64_t>(st.st_ino),
          static_cast<std::uint64_t>(st.st_size),
          static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1000000000 + st.st_mtim.tv_nsec};
}

}  // namespace

Result<std::unique_ptr<ModelStore>> ModelStore::Open(const std::string& path) {
  const FileVersion read = VersionOf(path);  // before the read: a change during it is a change
  auto model = path.empty() ? SvmClassifier::Parse(DefaultModelText()) : SvmClassifier::Load(path);
  if (!model.ok()) return model.status();
  return std::unique_ptr<ModelStore>(
      new ModelStore(path, std::shared_ptr<const SvmClassifier>(std::move(model).value()), read));
}

ModelStore::ModelStore(std::string path, std::shared_ptr<const SvmClassifier> model, FileVersion read)
    : path_(std::move(path)),
      source_(path_.empty() ? kBuiltInModelSource : path_),
      current_(std::move(model)),
      read_(read) {}

bool ModelStore::FileChangedSinceRead() const {
  const FileVersion now = VersionOf(path_);
  if (!now.exists) return false;
  std::lock_guard<std::mutex> lock(mu_);
  return !(now == read_);
}

std::shared_ptr<const SvmClassifier> ModelStore::Current() const {
  std::lock_guard<std::mutex> lock(mu_);
  return current_;
}

ModelReload ModelStore::Reload() {
  std::lock_guard<std::mutex> one_at_a_time(reload_mu_);
  ModelReload out;
  if (path_.empty()) {
    out.error = Status(ErrorCode::kInvalidArgument, "the server runs the built-in model: there is no file to reload (start it with --model)");
    out.current = Current();
    return out;
  }
  const FileVersion version = VersionOf(path_);  // before the read, as in Open()
  {
    std::lock_guard<std::mutex> lock(mu_);
    read_ = version;
  }
  // Read and checked outside mu_: sessions starting meanwhile get the old model without waiting.
  auto loaded = SvmClassifier::Load(path_);
  if (!loaded.ok()) {
    out.error = loaded.status();
    out.current = Current();
    return out;
  }
  std::shared_ptr<const SvmClassifier> next(std::move(loaded).value());
  {
    std::lock_guard<std::mutex> lock(mu_);
    out.previous = std::move(current_);
    current_ = next;
  }
  out.ok = true;
  out.current = std::move(next);
  return out;
}

}  // namespace pointcull::service
