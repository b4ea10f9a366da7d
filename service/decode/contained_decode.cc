#include "decode/contained_decode.h"

#include <list>
#include <memory>
#include <mutex>
#include <utility>

namespace pointcull::sandbox {
namespace {

// A helper is replaced after this many decodes even when it behaved: whatever state a long life
// accumulates (fragmentation, a decoder's caches) stays bounded, at one fork per this many frames.
constexpr std::uint32_t kDecodesPerHelper = 1000;

struct IdleHelper {
  std::uint64_t key;
  UnsafeDecoder decoder;
  std::uint32_t memory_mb;
  std::unique_ptr<DecoderProcess> process;
};

class HelperPool {
 public:
  std::unique_ptr<DecoderProcess> Take(std::uint64_t key, UnsafeDecoder decoder, std::uint32_t memory_mb) {
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = idle_.rbegin(); it != idle_.rend(); ++it) {
      if (it->key == key && it->decoder == decoder && it->memory_mb == memory_mb) {
        std::unique_ptr<DecoderProcess> process = std::move(it->process);
        idle_.erase(std::next(it).base());
        return process;
      }
    }
    return nullptr;
  }

  void Return(IdleHelper helper, std::size_t capacity) {
    std::list<IdleHelper> retired;  // killed outside the lock
    std::lock_guard<std::mutex> lock(mu_);
    idle_.push_back(std::move(helper));
    while (idle_.size() > capacity) retired.splice(retired.end(), idle_, idle_.begin());
  }

  void Retire(std::uint64_t key) {
    std::list<IdleHelper> retired;
    std::lock_guard<std::mutex> lock(mu_);
    for (auto it = idle_.begin(); it != idle_.end();) {
      auto next = std::next(it);
      if (it->key == key) retired.splice(retired.end(), idle_, it);
      it = next;
    }
  }

  std::vector<pid_t> Pids(std::uint64_t key) {
    std::lock_guard<std::mutex> lock(mu_);
    std::vector<pid_t> pids;
    for (const IdleHelper& h : idle_) {
      if (h.key == key) pids.push_back(h.process->pid());
    }
    return pids;
  }

 private:
  std::mutex mu_;
  std::list<IdleHelper> idle_;  // most recently used last
};

HelperPool& Pool() {
  static auto* pool = new HelperPool();  // helpers may outlive static destruction; the OS reaps them
  return *pool;
}

}  // namespace

Status DecodeContained(const std::string& name, UnsafeDecoder decoder, std::span<const std::uint8_t> body,
                       std::uint32_t point_count, const ContainmentLimits& limits, std::uint64_t isolation_key,
                       PointCloud& out) {
  std::unique_ptr<DecoderProcess> process = Pool().Take(isolation_key, decoder, limits.memory_mb);
  const bool reused = process != nullptr;
  Status status;
  for (int attempt = 0; attempt < 2; ++attempt) {
    if (!process) {
      Result<std::unique_ptr<DecoderProcess>> spawned = DecoderProcess::Spawn(limits.memory_mb);
      if (!spawned.ok()) return spawned.status();
      process = std::move(spawned).value();
    }
    status = process->Decode(name, decoder, body, point_count, point_count, limits.timeout_ms, out);
    // An idle helper that died while it waited (with its launcher) never saw this frame.
    if (!(reused && attempt == 0 && process->gone_before_request())) break;
    process.reset();
  }
  if (process->alive() && process->decodes() < kDecodesPerHelper && limits.idle_helpers > 0) {
    Pool().Return(IdleHelper{isolation_key, decoder, limits.memory_mb, std::move(process)}, limits.idle_helpers);
  }
  return status;
}

void RetireHelpers(std::uint64_t isolation_key) { Pool().Retire(isolation_key); }

std::vector<pid_t> IdleHelperPids(std::uint64_t isolation_key) { return Pool().Pids(isolation_key); }

}  // namespace pointcull::sandbox
