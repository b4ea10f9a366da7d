#include "grpc/stream_reactor.h"

#include <algorithm>
#include <atomic>
#include <exception>
#include <string>
#include <thread>

#include "pointcull/frame_stamp.h"
#include "pointcull_internal/micros.h"
#include "pointcull_internal/tsan_handoff.h"
#include "grpc/protocol_rules.h"
#include "grpc/status_mapping.h"
#include "pointcull/codec.h"

namespace pointcull::service {
namespace {

using detail::MicrosBetween;

void SetVec3(v1::Vec3* v, const std::array<float, 3>& a) {
  v->set_x(a[0]);
  v->set_y(a[1]);
  v->set_z(a[2]);
}

// From `t` (a robot's clock) to now (this server's), seconds. In doubles: a hostile timestamp
// (seconds near the int64 limits) cannot overflow, it only comes out absurd and counts as skew.
double SecondsSince(const google::protobuf::Timestamp& t) {
  const double now =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  return now - (static_cast<double>(t.seconds()) + static_cast<double>(t.nanos()) * 1e-9);
}

// Unique per stream in this process; 0 is left to the SDK's callers that share one key.
std::uint64_t NextDecoderIsolationKey() {
  static std::atomic<std::uint64_t> next{1};
  return next.fetch_add(1, std::memory_order_relaxed);
}

}  // namespace

StreamReactor::StreamReactor(const ServiceContext& context, StreamPeer peer)
    : context_(context),
      decoder_isolation_key_(NextDecoderIsolationKey()),
      request_(std::make_unique<v1::StreamRequest>()),
      peer_(std::move(peer)) {
  reading_ = true;
  v1::StreamRequest* target = request_.get();
  // gRPC calls the reactions on its other threads, after this constructor: an order it keeps
  // inside its (uninstrumented) library, stated here for TSan. Each reaction takes over first.
  detail::TsanHandoff(this);
  {
    const detail::TsanIgnoreAccesses grpc_inline_code;
    StartRead(target);
  }
  if (context_.sessions != nullptr) context_.sessions->Add(this);
}

// No frame of the stream is on the pool any more (DeletableLocked), so its helpers are idle.
StreamReactor::~StreamReactor() { sandbox::RetireDecoderHelpers(decoder_isolation_key_); }

absl::Status StreamReactor::Authenticate(const v1::SessionStart& start) const {
  std::optional<std::string> robot;
  if (absl::Status s = context_.auth->Authenticate(peer_.authorization, robot); !s.ok()) return s;
  return context_.auth->CheckRobot(robot, start.robot_id());
}

void StreamReactor::BeginDrain() {
  // Called under the registry's lock: the stream's operations start from a pool task instead
  // (a Finish may run OnDone, which takes that lock). The pending kick keeps `this` alive like a
  // frame on the pool does.
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (draining_ || done_) return;
    draining_ = true;
    drain_kick_pending_ = true;
  }
  context_.pool->Submit([this] {
    Actions actions;
    bool run = false;
    bool delete_now = false;
    {
      std::lock_guard<std::mutex> lock(mu_);
      drain_kick_pending_ = false;
      if (done_) {
        delete_now = DeletableLocked();
      } else {
        AdvanceLocked(actions);
        run = ClaimOpsLocked(actions);
      }
    }
    Conclude(this, delete_now, run);
  });
}

void StreamReactor::OnReadDone(bool ok) {
  detail::TsanTakeover(this);
  Actions actions;
  bool run = false;
  std::unique_ptr<v1::StreamRequest> start;  // a SessionStart: handled outside the lock
  {
    std::lock_guard<std::mutex> lock(mu_);
    reading_ = false;
    if (!ok) {
      reads_done_ = true;  // client half-closed, or the stream broke
    } else if (!finish_status_ && !ending_status_) {
      if (request_->kind_case() == v1::StreamRequest::kStart && !started_) {
        start = std::move(request_);
        request_ = std::make_unique<v1::StreamRequest>();
        starting_ = true;
      } else {
        HandleRequestLocked();
      }
    }
    if (!start) {
      AdvanceLocked(actions);
      run = ClaimOpsLocked(actions);
    }
  }
  if (start) {
    StartSession(start->start());
    return;
  }
  if (run) RunOps();
}

void StreamReactor::StartSession(const v1::SessionStart& start) {
  // Without mu_: admission takes the registry's lock, and a drain holds that one while it visits
  // streams (each BeginDrain takes a stream's mu_). No read is in flight meanwhile (starting_), so
  // the only reactions that can run are a cancel and a drain kick; both are seen below.
  // The token first: a stream that is not who it claims learns nothing about its request.
  absl::StatusOr<AcceptedSession> session;
  // The model the session keeps until it ends, whatever reloads happen meanwhile.
  std::shared_ptr<const SvmClassifier> model = context_.models->Current();
  if (absl::Status token = Authenticate(start); !token.ok()) {
    session = token;
  } else {
    try {
      session = AcceptSessionStart(start, context_.config, context_.replica_id, ModelInfoOf(*model), *context_.auth);
    } catch (const std::exception& e) {
      session = absl::InternalError(std::string("session start failed: ") + e.what());
    }
  }
  bool admitted = false;
  if (session.ok() && context_.sessions != nullptr) {
    std::string why;
    admitted = context_.sessions->Admit(start.robot_id(), context_.config.max_sessions,
                                        context_.config.max_sessions_per_robot, why);
    if (!admitted) session = absl::ResourceExhaustedError(why);
  }
  Actions actions;
  bool run = false;
  std::vector<LogField> accepted_fields;  // logged after the lock: the log's lock is its own
  {
    std::lock_guard<std::mutex> lock(mu_);
    starting_ = false;
    if (admitted) admitted_robot_ = start.robot_id();  // released in OnDone, whatever happens next
    // Who the stream said it was, for its log lines, accepted or not (an operator looking for the
    // robot with the bad token needs it); cut short, since a refused start was not validated.
    robot_id_ = start.robot_id().substr(0, 128);
    if (!session.ok()) {
      FailLocked(session.status());
    } else if (!finish_status_) {  // not cancelled or drained meanwhile
      AcceptLocked(start, *session, model);
      if (LogEnabled(LogLevel::kInfo)) {
        accepted_fields = LogFieldsLocked();
        accepted_fields.emplace_back("resumed", session->accepted.resumed());
        accepted_fields.emplace_back("model_id", model->model_id());
        accepted_fields.emplace_back("sdk_version", start.sdk_version());
        accepted_fields.emplace_back("threshold", threshold_);
      }
    }
    AdvanceLocked(actions);
    run = ClaimOpsLocked(actions);
  }
  if (!accepted_fields.empty()) context_.log->Write(LogLevel::kInfo, "session_accepted", accepted_fields);
  if (run) RunOps();
}

std::vector<LogField> StreamReactor::LogFieldsLocked() const {
  std::vector<LogField> f;
  f.reserve(10);
  f.emplace_back("replica", context_.replica_id);
  if (!robot_id_.empty()) f.emplace_back("robot_id", robot_id_);
  if (!session_id_.empty()) f.emplace_back("session_id", session_id_);
  f.emplace_back("peer", peer_.peer);
  f.emplace_back("trace_id", peer_.trace.TraceIdHex());
  f.emplace_back("span_id", peer_.trace.SpanIdHex());
  return f;
}

void StreamReactor::AcceptLocked(const v1::SessionStart& start, const AcceptedSession& session,
                                 std::shared_ptr<const SvmClassifier> model) {
  started_ = true;
  session_id_ = session.accepted.session_id();
  model_ = model;
  threshold_ = session.accepted.entropy_threshold();
  acknowledged_sequence_ = session.acknowledged_sequence;
  // The session's frames are analysed at the robot's voxel edge (the server's when it sent none).
  vision_ = std::make_unique<SessionVision>(SessionPipelineOptions(context_.pipeline, session.voxel_size_m),
                                            context_.policy, threshold_, std::move(model));
  if (context_.metrics != nullptr) {
    context_.metrics->SessionStarted(session.accepted.resumed(), start.sdk_version());
    session_counted_ = true;
  }
  v1::StreamResponse accepted;
  *accepted.mutable_accepted() = session.accepted;
  EnqueueLocked(std::move(accepted));
  if (session.threshold_changed) {
    v1::StreamResponse update;
    v1::ThresholdUpdate* u = update.mutable_threshold_update();
    u->set_threshold(threshold_);
    u->set_previous_threshold(session.robot_threshold);
    u->set_reason(v1::THRESHOLD_CHANGE_REASON_SESSION_START);
    EnqueueLocked(std::move(update));
  }
}

void StreamReactor::HandleRequestLocked() {
  std::unique_ptr<v1::StreamRequest> request = std::move(request_);
  request_ = std::make_unique<v1::StreamRequest>();
  switch (request->kind_case()) {
    case v1::StreamRequest::kStart:
      // The first start went to StartSession (OnReadDone); this is a second one.
      FailLocked(absl::FailedPreconditionError("SessionStart sent twice on one stream"));
      return;
    case v1::StreamRequest::kFrame: {
      if (!started_) {
        FailLocked(absl::FailedPreconditionError(
                       "Frame before SessionStart: the first message must be a SessionStart"));
        return;
      }
      if (absl::Status s = CheckFrameMessage(request->frame(), last_sequence_, acknowledged_sequence_);
          !s.ok()) {
        FailLocked(s);
        return;
      }
      last_sequence_ = request->frame().sequence();
      if (context_.metrics != nullptr) {
        const v1::Frame& f = request->frame();
        ReceivedFrame received;
        received.codec = static_cast<Codec>(f.codec());
        received.payload_bytes = f.payload().size();
        received.culled_frames = f.culled_frames_since_last();
        received.culled_raw_bytes = f.culled_raw_bytes_since_last();
        received.raw_bytes = f.raw_bytes();
        received.scene_entropy = f.scene_entropy();
        received.forced = f.forced();
        context_.metrics->FrameReceived(received);
        context_.metrics->InFlight(1);
      }
      const auto now = std::chrono::steady_clock::now();
      bool limited = false;
      if (const double rate = context_.config.max_frames_per_second; rate > 0) {
        const double burst = std::max(1.0, rate);
        tokens_ = tokens_ < 0 ? burst
                              : std::min(burst, tokens_ + rate * std::chrono::duration<double>(now - tokens_at_).count());
        tokens_at_ = now;
        limited = tokens_ < 1;
        if (!limited) tokens_ -= 1;
      }
      PendingFrame pending;
      pending.request = std::move(request);
      pending.arrived = now;
      if (limited) {
        pending.refused = Status(ErrorCode::kRateLimited, context_.rate_limited_message);
      } else if (!context_.waiting->TryEnter()) {
        pending.refused = Status(ErrorCode::kOverloaded,
                                 std::to_string(context_.waiting->max_waiting()) +
                                     " frames are waiting for this replica's workers (its bound): not processed");
        context_.waiting->CountShed();
      } else {
        pending.waiting_counted = true;
      }
      pending_.push_back(std::move(pending));
      SubmitNextLocked();
      return;
    }
    case v1::StreamRequest::KIND_NOT_SET:
      FailLocked(absl::InvalidArgumentError("StreamRequest with neither start nor frame"));
      return;
  }
}

void StreamReactor::FailLocked(const absl::Status& status) {
  if (finish_status_ || ending_status_) return;
  // The frames accepted before the misuse are the robot's good frames: they are answered before
  // the status (AdvanceLocked), or a robot loses results the replica computed.
  ending_status_ = ToGrpcStatus(status);
}

void StreamReactor::ClearPendingLocked() {
  if (context_.metrics != nullptr && !pending_.empty()) {
    context_.metrics->InFlight(-static_cast<int>(pending_.size()));
  }
  for (const PendingFrame& f : pending_) {
    if (f.waiting_counted) context_.waiting->Leave();
  }
  pending_.clear();
}

bool StreamReactor::HeldFramesBelowLimitLocked() const {
  // Answers the robot has not taken count too: a robot that sends but stops reading would
  // otherwise have the replica read (and answer into memory) everything it sends. A frame makes
  // at most two responses (its result and a threshold update).
  return pending_.size() + (processing_ ? 1U : 0U) < context_.config.max_in_flight_frames &&
         writes_.size() < 2 * static_cast<std::size_t>(context_.config.max_in_flight_frames);
}

void StreamReactor::SubmitNextLocked() {
  // Frames refused on arrival (over the rate, or no room to wait) are answered here, in their turn
  // and at once: through the pool they would wait behind the very work that made them refused.
  while (!processing_ && !pending_.empty() && !finish_status_ && !pending_.front().refused.ok()) {
    PendingFrame refused = std::move(pending_.front());
    pending_.pop_front();
    FrameOutcome outcome;
    outcome.sequence = refused.request->frame().sequence();
    outcome.error = refused.refused;
    const auto now = std::chrono::steady_clock::now();
    AnswerLocked(outcome, refused.arrived, now, refused.request->frame(), nullptr);
  }
  if (processing_ || pending_.empty() || finish_status_) return;
  processing_ = true;
  // std::function needs a copyable task: the frame travels in a shared_ptr.
  auto frame = std::make_shared<PendingFrame>(std::move(pending_.front()));
  pending_.pop_front();
  const FrameProcessor* processor = context_.processor;
  SessionVision* vision = vision_.get();
  const std::uint32_t delay_ms = context_.config.debug_frame_delay_ms;
  // The pool task owns the request; `this` stays alive until OnProcessed clears processing_.
  context_.pool->Submit([this, processor, vision, frame, delay_ms] {
    const auto taken = std::chrono::steady_clock::now();  // by a worker: the frame's wait ends
    if (frame->waiting_counted) context_.waiting->Leave();
    const v1::Frame& f = frame->request->frame();
    // The whole wait counts, behind this session's own frames too: the label of a frame that
    // waited past the budget comes too late to use, and processing it would make the frames
    // behind it later still. Answered at once, unprocessed (the robot's SDK then sends less).
    if (context_.waiting->OverBudget(taken - frame->arrived)) {
      context_.waiting->CountShed();
      FrameOutcome outcome;
      outcome.sequence = f.sequence();
      outcome.error = Status(ErrorCode::kOverloaded,
                             "waited " + std::to_string(MicrosBetween(frame->arrived, taken) / 1000) +
                                 " ms to be processed, over this replica's " + context_.over_budget_message);
      OnProcessed(std::move(outcome), frame->arrived, taken, f);
      return;
    }
    // The testing aid emulates a slow server: processing time, not waiting time.
    if (delay_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
    const auto started = std::chrono::steady_clock::now();
    FrameInput input;
    input.sequence = f.sequence();
    input.codec = static_cast<Codec>(f.codec());
    input.payload = f.payload();
    input.declared_points = f.point_count();
    input.isolation_key = decoder_isolation_key_;
    if (f.has_support_plane()) {
      const v1::Plane& p = f.support_plane();
      input.support_plane = std::array<float, 4>{p.a(), p.b(), p.c(), p.d()};
    }
    FrameOutcome outcome;
    if (f.frame_id().size() > kMaxFrameIdBytes) {
      outcome.sequence = f.sequence();
      outcome.error = Status(ErrorCode::kInvalidArgument, "frame_id is " + std::to_string(f.frame_id().size()) +
                                                              " bytes, at most " + std::to_string(kMaxFrameIdBytes));
      OnProcessed(std::move(outcome), frame->arrived, started, f);
      return;
    }
    try {
      outcome = processor->Process(input, vision);
    } catch (const std::exception& e) {
      outcome.sequence = f.sequence();
      outcome.error = Status(ErrorCode::kInternal, std::string("processing failed: ") + e.what());
    }
    OnProcessed(std::move(outcome), frame->arrived, started, f);
  });
}

void StreamReactor::AnswerLocked(const FrameOutcome& outcome, std::chrono::steady_clock::time_point arrived,
                                 std::chrono::steady_clock::time_point started, const v1::Frame& frame,
                                 std::vector<LogField>* debug) {
  ++frames_answered_;
  if (context_.metrics != nullptr) {
    context_.metrics->InFlight(-1);
    context_.metrics->FrameProcessed(outcome, MicrosBetween(arrived, started),
                                     outcome.error.ok() ? outcome.step.after : threshold_,
                                     model_->labels());
  }
  if (debug != nullptr && LogEnabled(LogLevel::kDebug)) {
    *debug = LogFieldsLocked();
    debug->emplace_back("sequence", static_cast<unsigned long long>(outcome.sequence));
    debug->emplace_back("codec", CodecName(static_cast<Codec>(frame.codec())));
    debug->emplace_back("points", outcome.decoded_points);
    debug->emplace_back("objects", static_cast<unsigned long>(outcome.objects.size()));
    debug->emplace_back("server_us", MicrosBetween(arrived, std::chrono::steady_clock::now()));
    if (!outcome.error.ok()) {
      debug->emplace_back("error", ErrorCodeName(outcome.error.code()));
      debug->emplace_back("reason", outcome.error.message());
    }
  }
  if (done_) return;  // gRPC is done with the stream: nobody to answer
  if (!finish_status_) {
    // The threshold update goes before the result it comes from: a robot that waits for a
    // frame's result (the SDK's Flush) then decides its next frame on the new threshold.
    if (outcome.error.ok() && outcome.step.changed()) {
      v1::StreamResponse update;
      v1::ThresholdUpdate* u = update.mutable_threshold_update();
      u->set_threshold(outcome.step.after);
      u->set_previous_threshold(outcome.step.before);
      u->set_reason(outcome.step.after < outcome.step.before ? v1::THRESHOLD_CHANGE_REASON_LABEL_MISMATCH
                                                              : v1::THRESHOLD_CHANGE_REASON_LABEL_MATCH);
      u->set_caused_by_sequence(outcome.sequence);
      u->set_mismatches(outcome.step.mismatches);
      u->set_matches(outcome.step.matches);
      EnqueueLocked(std::move(update));
    }
    v1::StreamResponse response;
    v1::FrameResult* r = response.mutable_result();
    r->set_sequence(outcome.sequence);
    r->set_decoded_point_count(outcome.decoded_points);
    r->set_analysed_depth_m(outcome.analysed_depth_m);
    r->set_model_id(model_->model_id());
    if (outcome.error.ok()) threshold_ = outcome.step.after;
    r->set_entropy_threshold(threshold_);
    if (frame.has_capture_time()) *r->mutable_capture_time() = frame.capture_time();
    // A frame id over the limit was this frame's error; it is not echoed.
    if (frame.frame_id().size() <= kMaxFrameIdBytes) r->set_frame_id(frame.frame_id());
    if (!outcome.error.ok()) {
      r->mutable_error()->set_code(ToFrameErrorCode(outcome.error.code()));
      r->mutable_error()->set_message(outcome.error.message());
    }
    for (const DetectedObjectOut& o : outcome.objects) {
      v1::DetectedObject* d = r->add_objects();
      d->set_track_id(o.track_id);
      d->set_label(o.label);
      d->set_label_id(o.label_id);
      d->set_confidence(o.confidence);
      SetVec3(d->mutable_centroid(), o.centroid);
      SetVec3(d->mutable_bounding_box()->mutable_min(), o.bbox_min);
      SetVec3(d->mutable_bounding_box()->mutable_max(), o.bbox_max);
      d->set_point_count(o.point_count);
    }
    v1::StageTimings* t = r->mutable_timings();
    t->set_queue_wait_us(MicrosBetween(arrived, started));
    t->set_decode_us(outcome.times.decode_us);
    t->set_segment_us(outcome.times.segment_us);
    t->set_normals_us(outcome.times.normals_us);
    t->set_describe_us(outcome.times.describe_us);
    t->set_classify_us(outcome.times.classify_us);
    t->set_track_us(outcome.times.track_us);
    t->set_total_us(MicrosBetween(arrived, std::chrono::steady_clock::now()));
    EnqueueLocked(std::move(response));
  }
}

void StreamReactor::OnProcessed(FrameOutcome outcome, std::chrono::steady_clock::time_point arrived,
                                std::chrono::steady_clock::time_point started, const v1::Frame& frame) {
  Actions actions;
  bool run = false;
  bool delete_now = false;
  std::vector<LogField> frame_fields;  // debug level: one line per frame, written after the lock
  {
    std::lock_guard<std::mutex> lock(mu_);
    processing_ = false;
    AnswerLocked(outcome, arrived, started, frame, &frame_fields);
    if (done_) {
      delete_now = DeletableLocked();
    } else {
      SubmitNextLocked();
      AdvanceLocked(actions);
      run = ClaimOpsLocked(actions);
    }
  }
  // `this` may be gone once the lock is released (Conclude): the line was made under it.
  if (!frame_fields.empty()) context_.log->Write(LogLevel::kDebug, "frame", frame_fields);
  Conclude(this, delete_now, run);
}

void StreamReactor::Conclude(StreamReactor* self, bool delete_now, bool run_ops) {
  if (delete_now) {
    delete self;
    return;
  }
  if (run_ops) self->RunOps();
}

void StreamReactor::EnqueueLocked(v1::StreamResponse response) {
  // A processed frame's answer is ready to send: the robot's wait from its sensor on, up to the
  // moment the replica hands the answer to gRPC. (Measured at OnWriteDone it also took gRPC's
  // callback delay, which under load can come after the robot already read the result.)
  if (context_.metrics != nullptr && response.has_result() && !response.result().has_error() &&
      response.result().has_capture_time()) {
    context_.metrics->ResultWritten(SecondsSince(response.result().capture_time()));
  }
  writes_.push_back(std::move(response));
}

// Decides the next gRPC operations from the state: the next write, the next read, or Finish.
void StreamReactor::AdvanceLocked(Actions& actions) {
  if (finish_called_) return;
  if (!write_in_flight_ && !writes_.empty()) {
    write_in_flight_ = true;
    actions.push_back(Op{Op::Kind::kWrite, &writes_.front(), {}});
  }
  if (ending_status_ && !finish_status_) {
    if (processing_ || !pending_.empty()) return;  // answered first; nothing new is read
    finish_status_ = ending_status_;
  }
  if (finish_status_) {
    // Results already computed are flushed before the status; nothing new is read.
    if (!write_in_flight_ && writes_.empty()) {
      finish_called_ = true;
      actions.push_back(Op{Op::Kind::kFinish, nullptr, *finish_status_});
    }
    return;
  }
  if (draining_) {
    // Frames received are answered; then the stream ends so the robot moves on. A read still in
    // flight completes (with ok=false once the stream is finished); a frame in it goes unanswered
    // here and the SDK sends it again to the next replica.
    if (pending_.empty() && !processing_) {
      finish_status_ = grpc::Status(grpc::StatusCode::UNAVAILABLE,
                                    "replica " + context_.replica_id + " is draining: reconnect to another replica");
      if (!write_in_flight_ && writes_.empty()) {
        finish_called_ = true;
        actions.push_back(Op{Op::Kind::kFinish, nullptr, *finish_status_});
      }
    }
    return;
  }
  if (starting_) return;  // StartSession decides what follows the start
  if (!reading_ && !reads_done_ && HeldFramesBelowLimitLocked()) {
    reading_ = true;
    actions.push_back(Op{Op::Kind::kRead, nullptr, {}});
  }
  if (reads_done_ && pending_.empty() && !processing_ && !write_in_flight_ && writes_.empty()) {
    finish_called_ = true;
    actions.push_back(Op{Op::Kind::kFinish, nullptr, grpc::Status::OK});
  }
}

bool StreamReactor::ClaimOpsLocked(Actions& actions) {
  for (Op& op : actions) ops_.push_back(std::move(op));
  actions.clear();
  if (running_ops_ || ops_.empty()) return false;
  running_ops_ = true;
  return true;
}

void StreamReactor::RunOps() {
  for (;;) {
    Op op;
    v1::StreamRequest* read_target = nullptr;
    {
      std::lock_guard<std::mutex> lock(mu_);
      if (ops_.empty()) {
        running_ops_ = false;
        return;
      }
      op = std::move(ops_.front());
      ops_.pop_front();
      read_target = request_.get();  // OnReadDone replaces request_ under mu_
    }
    // gRPC's inline code, on gRPC's call and context, which its threads then use and free (a
    // call's memory is recycled after OnDone) in an order TSan cannot see: not recorded.
    const detail::TsanIgnoreAccesses grpc_inline_code;
    switch (op.kind) {
      case Op::Kind::kRead: StartRead(read_target); break;
      case Op::Kind::kWrite: StartWrite(op.write); break;
      case Op::Kind::kFinish:
        // Finish is the last operation ever decided, and OnDone may delete `this` as soon as it
        // is called: touch nothing after it.
        Finish(op.status);
        return;
    }
  }
}

void StreamReactor::OnWriteDone(bool ok) {
  detail::TsanTakeover(this);
  Actions actions;
  bool run = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    write_in_flight_ = false;
    writes_.pop_front();
    if (!ok) {
      // The stream is broken: nothing more can be delivered.
      writes_.clear();
      if (!finish_status_) finish_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "write failed");
      ClearPendingLocked();
    }
    AdvanceLocked(actions);
    run = ClaimOpsLocked(actions);
  }
  if (run) RunOps();
}

void StreamReactor::OnCancel() {
  detail::TsanTakeover(this);
  Actions actions;
  bool run = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (!finish_status_) finish_status_ = grpc::Status(grpc::StatusCode::CANCELLED, "cancelled");
    ClearPendingLocked();
    // Only the write in flight (if any) stays; it completes with ok=false.
    while (writes_.size() > (write_in_flight_ ? 1U : 0U)) writes_.pop_back();
    AdvanceLocked(actions);
    run = ClaimOpsLocked(actions);
  }
  if (run) RunOps();
}

void StreamReactor::OnDone() {
  detail::TsanTakeover(this);
  std::optional<std::string> admitted;
  std::string code_name;
  bool session_counted = false;
  // One log line per stream: an accepted session's end, or a stream refused before it was one.
  const char* event = nullptr;
  LogLevel level = LogLevel::kInfo;
  std::vector<LogField> fields;
  {
    std::lock_guard<std::mutex> lock(mu_);
    admitted = admitted_robot_;  // StartSession wrote it under mu_, on another thread
    const grpc::StatusCode code = finish_status_ ? finish_status_->error_code() : grpc::StatusCode::OK;
    code_name = absl::StatusCodeToString(static_cast<absl::StatusCode>(code));
    session_counted = session_counted_;
    const bool normal = code == grpc::StatusCode::OK || code == grpc::StatusCode::CANCELLED;
    level = normal ? LogLevel::kInfo : LogLevel::kWarning;
    if (LogEnabled(level)) {
      event = started_ ? "session_ended" : "session_refused";
      fields = LogFieldsLocked();
      fields.emplace_back("code", code_name);
      fields.emplace_back("reason", finish_status_ ? finish_status_->error_message() : std::string());
      if (started_) fields.emplace_back("frames", static_cast<unsigned long long>(frames_answered_));
    }
  }
  // Outside mu_: the metrics' families and the log take their own locks.
  if (context_.metrics != nullptr) {
    // Every stream, refused ones too: a wave of UNAUTHENTICATED or RESOURCE_EXHAUSTED shows.
    context_.metrics->SessionEnded(code_name, session_counted);
  }
  if (event != nullptr) context_.log->Write(level, event, fields);
  // Outside mu_ (no lock is held into the registry's). The Remove is the last time this touches
  // the server's state: ~GrpcServer relies on it (it takes the registry's lock once more).
  if (context_.sessions != nullptr) {
    if (admitted) context_.sessions->Release(*admitted);
    context_.sessions->Remove(this);
  }
  bool delete_now = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    done_ = true;  // only now: a pool task that sees it may delete `this`, which must be removed
    delete_now = DeletableLocked();
  }
  if (delete_now) delete this;
}

}  // namespace pointcull::service
