#ifndef POINTCULL_SERVICE_GRPC_SESSION_REGISTRY_H_
#define POINTCULL_SERVICE_GRPC_SESSION_REGISTRY_H_

// The open session streams of a replica, so that a drain reaches every one of them.
//
// Why a drain of our own: grpc::Server::Shutdown(deadline) lets open streams run until the deadline
// and then cancels them, so frames in flight at that moment are lost, and a robot's stream (which
// never ends by itself) always reaches the deadline. Draining instead asks each session to answer
// the frames it holds, read no more, and end with UNAVAILABLE ("reconnect elsewhere"): the SDK
// reconnects through the balancer to another replica and resumes with its threshold.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <set>
#include <string>

namespace pointcull::service {

/// What a stream exposes to the registry.
class Drainable {
 public:
  virtual ~Drainable() = default;
  /// Stop reading, answer what is held, then end with UNAVAILABLE. May be called twice (a stream
  /// added while a drain pass runs is told by both): calls after the first do nothing. Called with no
  /// lock of the registry's held (it may take its own lock); the stream is not removed from the
  /// registry (so not destroyed) until the call has returned.
  virtual void BeginDrain() = 0;
};

/// Thread-safety: every method from any thread. The registry never calls a stream while it holds
/// its lock, and streams call it without holding theirs (lock order: none between the two).
class SessionRegistry {
 public:
  /// Registers a new stream; when the replica is already draining it is told to drain at once.
  void Add(Drainable* stream);
  /// Before the stream is destroyed. Waits while a drain pass is telling streams to drain (a
  /// pass only takes each stream's own lock briefly), so the pass never meets a destroyed stream.
  void Remove(Drainable* stream);
  /// Tells every open stream to drain, and every later one.
  void Drain();
  /// Waits until no stream is open or `deadline` passes; true when none is open.
  bool WaitEmpty(std::chrono::steady_clock::time_point deadline);

  /// Admits a session of `robot_id` when the replica holds fewer than `max_sessions` and the robot
  /// fewer than `max_per_robot`; every admitted session is released once. The reason when not.
  bool Admit(const std::string& robot_id, std::uint32_t max_sessions, std::uint32_t max_per_robot,
             std::string& why);
  void Release(const std::string& robot_id);

 private:
  std::mutex mu_;
  std::condition_variable empty_;
  std::condition_variable pass_done_;
  bool drain_pass_ = false;  // Drain() is calling BeginDrain on its snapshot of streams_
  std::set<Drainable*> streams_;
  bool draining_ = false;
  std::uint32_t sessions_ = 0;
  std::map<std::string, std::uint32_t> per_robot_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_SESSION_REGISTRY_H_
