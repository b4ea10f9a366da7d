#ifndef POINTCULL_SERVICE_GRPC_STREAM_REACTOR_H_
#define POINTCULL_SERVICE_GRPC_STREAM_REACTOR_H_

#include <absl/status/status.h>
#include <absl/status/statusor.h>
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "pointcull/trace_context.h"
#include "pointcull/v1/classifier.grpc.pb.h"
#include "core/frame_pipeline.h"
#include "core/frame_processor.h"
#include "grpc/protocol_rules.h"
#include "grpc/service_context.h"

namespace pointcull::service {

/// One robot session's stream (gRPC callback API). One read and one write in flight at most;
/// frames are processed one at a time per session on the worker pool, in order; results are queued
/// and written in order. At most max_in_flight_frames frames are held: beyond that the reactor stops
/// reading, which pushes back on the robot through HTTP/2 flow control.
///
/// Lifetime: gRPC owns the reactor until OnDone; a frame still on the pool then keeps it alive, and
/// whichever of the two comes last deletes it.
/// Thread-safety: reactions and pool completions run on arbitrary threads; all state is guarded by
/// mu_, and no gRPC operation is started while mu_ is held. Nor is the session registry called
/// under mu_ (the registry calls BeginDrain, which takes mu_): what mu_ may be held across are
/// the worker pool's Submit and the metrics, whose locks are leaves that never call out.
/// Who is on the other end of a stream, as its log lines name it.
struct StreamPeer {
  /// The stream's "authorization" metadata values (its bearer token).
  std::vector<std::string> authorization;
  /// gRPC's peer address, e.g. "ipv4:10.0.0.7:41234".
  std::string peer;
  /// This stream's place in the robot's trace (its traceparent continued, or a new trace when it
  /// sent none): the trace id goes on every log line of the session.
  TraceContext trace;
};

class StreamReactor final : public grpc::ServerBidiReactor<v1::StreamRequest, v1::StreamResponse>,
                            public Drainable {
 public:
  StreamReactor(const ServiceContext& context, StreamPeer peer);
  ~StreamReactor() override;

  /// The replica is stopping: read nothing more, answer the frames held, then end the stream with
  /// UNAVAILABLE so the robot reconnects to another replica (session_registry.h).
  void BeginDrain() override;

  void OnReadDone(bool ok) override;
  void OnWriteDone(bool ok) override;
  void OnCancel() override;
  void OnDone() override;

 private:
  // The stream's token against the SessionStart's robot (session ownership is a protocol rule).
  absl::Status Authenticate(const v1::SessionStart& start) const;
  struct PendingFrame {
    std::unique_ptr<v1::StreamRequest> request;
    std::chrono::steady_clock::time_point arrived;
    // Not OK: refused on arrival (over the session's rate, or no room among the replica's waiting
    // frames); answered in its turn with this, unprocessed.
    Status refused;
    bool waiting_counted = false;  // in ServiceContext::waiting until a worker takes it
  };
  // A gRPC operation decided under the lock. Operations are started after the lock is released,
  // by one thread at a time and in the order decided, so a Finish can never overtake a read or a
  // write decided before it.
  struct Op {
    enum class Kind { kRead, kWrite, kFinish } kind = Kind::kRead;
    const v1::StreamResponse* write = nullptr;
    grpc::Status status;
  };
  using Actions = std::deque<Op>;

  void HandleRequestLocked();
  // The stream's first SessionStart: token, validation and admission, called without mu_.
  void StartSession(const v1::SessionStart& start);
  void AcceptLocked(const v1::SessionStart& start, const AcceptedSession& session,
                    std::shared_ptr<const SvmClassifier> model);
  // The fields every log line of this stream has (robot, session, peer, trace).
  std::vector<LogField> LogFieldsLocked() const;
  bool LogEnabled(LogLevel level) const { return context_.log != nullptr && context_.log->Enabled(level); }
  void FailLocked(const absl::Status& status);
  void SubmitNextLocked();
  // `capture_time`: the frame's, echoed in its result (null when it had none); alive for the call.
  // `frame` is the request's: its capture time and frame id are echoed on the result.
  void OnProcessed(FrameOutcome outcome, std::chrono::steady_clock::time_point arrived,
                   std::chrono::steady_clock::time_point started, const v1::Frame& frame);
  // Counts and (unless the stream is over) queues the answer to `frame`: its threshold update, if
  // any, then its FrameResult. `debug`, when given, receives the frame's debug log line.
  void AnswerLocked(const FrameOutcome& outcome, std::chrono::steady_clock::time_point arrived,
                    std::chrono::steady_clock::time_point started, const v1::Frame& frame,
                    std::vector<LogField>* debug);
  void EnqueueLocked(v1::StreamResponse response);
  void AdvanceLocked(Actions& actions);
  // Moves `actions` to the op queue; returns true when the caller must run RunOps().
  bool ClaimOpsLocked(Actions& actions);
  void RunOps();
  bool HeldFramesBelowLimitLocked() const;
  // Abandons frames not yet processed (the stream is ending), keeping the in-flight gauge right.
  void ClearPendingLocked();
  // After a reaction, outside the lock: delete `self` when it was found deletable, else start the
  // operations it claimed. Static on purpose: when neither is due, `self` may already be gone
  // (once a frame's task clears processing_, OnDone on a gRPC thread may delete the reactor), so
  // not even a member call may touch it (UBSan's vptr check caught one under fuzz_stream).
  static void Conclude(StreamReactor* self, bool delete_now, bool run_ops);
  // gRPC is done with the stream and no pool task (a frame, a drain kick) still holds `this`.
  bool DeletableLocked() const { return done_ && !processing_ && !drain_kick_pending_; }

  const ServiceContext& context_;
  // Draco and PCL helpers decode this stream's frames and no other stream's (codec.h).
  const std::uint64_t decoder_isolation_key_;
  std::mutex mu_;
  std::unique_ptr<v1::StreamRequest> request_;  // target of the read in flight
  bool reading_ = false;
  bool reads_done_ = false;
  bool started_ = false;
  bool starting_ = false;  // StartSession is deciding the start; nothing else is read meanwhile
  std::uint64_t last_sequence_ = 0;
  // A resumed session's last_acknowledged_sequence: its frames up to it were answered already.
  std::uint64_t acknowledged_sequence_ = 0;
  double threshold_ = 0.0;
  // The session's tracker and Algorithm 2 state; touched only by the frame on the pool (frames of
  // a session are processed one at a time).
  std::unique_ptr<SessionVision> vision_;
  std::deque<PendingFrame> pending_;
  bool processing_ = false;
  std::deque<v1::StreamResponse> writes_;  // front is in flight when write_in_flight_
  bool write_in_flight_ = false;
  std::optional<grpc::Status> finish_status_;  // set: stream is ending with this status
  // Set by a misuse (FailLocked): nothing more is read, the frames already accepted are still
  // processed and answered, and then the stream finishes with this status.
  std::optional<grpc::Status> ending_status_;
  bool finish_called_ = false;
  std::deque<Op> ops_;
  bool running_ops_ = false;
  bool done_ = false;
  bool session_counted_ = false;
  bool draining_ = false;
  bool drain_kick_pending_ = false;  // a pool task will advance the drain; keeps `this` alive
  StreamPeer peer_;
  // Set when the session is accepted: who it is, for the log, and the model it keeps.
  std::string robot_id_, session_id_;
  std::shared_ptr<const SvmClassifier> model_;
  std::uint64_t frames_answered_ = 0;
  std::optional<std::string> admitted_robot_;  // counted in the registry's session limits
  // Token bucket of the frame-rate limit: `tokens_` frames may come now, refilled at the limit.
  double tokens_ = -1;  // < 0: not started
  std::chrono::steady_clock::time_point tokens_at_{};
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_STREAM_REACTOR_H_
