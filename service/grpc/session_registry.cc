#include "grpc/session_registry.h"

#include <vector>

namespace pointcull::service {

void SessionRegistry::Add(Drainable* stream) {
  bool drain_now = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    streams_.insert(stream);
    drain_now = draining_;
  }
  // Outside the lock: the stream takes its own (a stream holding its lock may be waiting in
  // Admit for ours). The caller is the stream itself, so it is alive.
  if (drain_now) stream->BeginDrain();
}

void SessionRegistry::Remove(Drainable* stream) {
  std::unique_lock<std::mutex> lock(mu_);
  pass_done_.wait(lock, [this] { return !drain_pass_; });
  streams_.erase(stream);
  if (streams_.empty()) empty_.notify_all();
}

void SessionRegistry::Drain() {
  std::vector<Drainable*> open;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (draining_) return;
    draining_ = true;  // streams added from now on drain in Add
    open.assign(streams_.begin(), streams_.end());
    drain_pass_ = true;  // and none of `open` is removed (destroyed) until the pass ends
  }
  for (Drainable* s : open) s->BeginDrain();
  {
    std::lock_guard<std::mutex> lock(mu_);
    drain_pass_ = false;
  }
  pass_done_.notify_all();
}

bool SessionRegistry::WaitEmpty(std::chrono::steady_clock::time_point deadline) {
  std::unique_lock<std::mutex> lock(mu_);
  return empty_.wait_until(lock, deadline, [&] { return streams_.empty(); });
}

bool SessionRegistry::Admit(const std::string& robot_id, std::uint32_t max_sessions, std::uint32_t max_per_robot,
                            std::string& why) {
  std::lock_guard<std::mutex> lock(mu_);
  if (sessions_ >= max_sessions) {
    why = "this replica holds its maximum of " + std::to_string(max_sessions) + " sessions; try another";
    return false;
  }
  std::uint32_t& mine = per_robot_[robot_id];
  if (mine >= max_per_robot) {
    why = "robot " + robot_id + " already has " + std::to_string(mine) + " open session(s) here (limit " +
          std::to_string(max_per_robot) + ")";
    if (mine == 0) per_robot_.erase(robot_id);
    return false;
  }
  ++mine;
  ++sessions_;
  return true;
}

void SessionRegistry::Release(const std::string& robot_id) {
  std::lock_guard<std::mutex> lock(mu_);
  const auto it = per_robot_.find(robot_id);
  if (it == per_robot_.end()) return;
  if (--it->second == 0) per_robot_.erase(it);
  --sessions_;
}

}  // namespace pointcull::service
