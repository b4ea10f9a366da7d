#include "service/grpc/session_registry.h"

namespace pointcull::service {

void SessionRegistry::Add(Drainable* stream) {
  std::lock_guard<std::mutex> lock(mu_);
  streams_.insert(stream);
  if (draining_) stream->BeginDrain();
}

void SessionRegistry::Remove(Drainable* stream) {
  std::lock_guard<std::mutex> lock(mu_);
  streams_.erase(stream);
  if (streams_.empty()) empty_.notify_all();
}

void SessionRegistry::Drain() {
  std::lock_guard<std::mutex> lock(mu_);
  if (draining_) return;
  draining_ = true;
  for (Drainable* s : streams_) s->BeginDrain();
}

bool SessionRegistry::draining() const {
  std::lock_guard<std::mutex> lock(mu_);
  return draining_;
}

bool SessionRegistry::WaitEmpty(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mu_);
  return empty_.wait_until(lock, deadline, [&] { return streams_.empty(); });
}

}  // namespace pointcull::service
