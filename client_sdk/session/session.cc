#include "pointcull/session.h"

#include <grpcpp/grpcpp.h>

#include <condition_variable>
#include <deque>
#include <mutex>
#include <random>
#include <thread>

#include "pointcull/v1/classifier.grpc.pb.h"
#include "pointcull/trace_context.h"
#include "pointcull/version.h"
#include "pointcull_internal/flow_window.h"
#include "wire_conversions.h"

namespace pointcull {
namespace {

constexpr std::size_t kMaxPolledResults = 1024;

struct PendingFrame {
  std::uint64_t sequence = 0;
  std::shared_ptr<v1::StreamRequest> request;
  int resends = 0;
  std::chrono::steady_clock::time_point capture{};  // as given to Submit()
  std::uint32_t points = 0;
  std::size_t message_bytes = 0;  // the serialized StreamRequest
  std::chrono::steady_clock::time_point sent{};  // written to the current stream
};

// Why a frame cannot go to a server with `limits`, or OK.
Status CheckServerLimits(const SessionLimits& limits, std::uint32_t points, std::size_t message_bytes) {
  if (limits.max_points_per_frame > 0 && points > limits.max_points_per_frame) {
    return Status(ErrorCode::kTooManyPoints,
                  "frame of " + std::to_string(points) + " points: the server takes at most " +
                      std::to_string(limits.max_points_per_frame) + " (ServerLimits.max_points_per_frame); not sent");
  }
  if (limits.max_message_bytes > 0 && message_bytes > limits.max_message_bytes) {
    return Status(ErrorCode::kSizeLimit,
                  "frame message of " + std::to_string(message_bytes) + " bytes: the server reads at most " +
                      std::to_string(limits.max_message_bytes) + " (ServerLimits.max_message_bytes); not sent");
  }
  return Status();
}

// The outcome of one connection attempt.
struct Attempt {
  bool accepted = false;
  // Unset when the caller's Stop() ended the attempt: that is not an error to report.
  std::optional<SessionError> error;
};

SessionError MakeError(StreamCode code, std::string message, SessionErrorPhase phase) {
  SessionError e;
  e.code = code;
  e.message = std::move(message);
  e.phase = phase;
  e.will_retry = !StreamCodeIsPermanent(code);
  return e;
}

const char* ChannelStateName(grpc_connectivity_state state) {
  switch (state) {
    case GRPC_CHANNEL_IDLE: return "IDLE";
    case GRPC_CHANNEL_CONNECTING: return "CONNECTING";
    case GRPC_CHANNEL_READY: return "READY";
    case GRPC_CHANNEL_TRANSIENT_FAILURE: return "TRANSIENT_FAILURE";
    case GRPC_CHANNEL_SHUTDOWN: return "SHUTDOWN";
  }
  return "unknown";
}

}  // namespace

// Hidden: the public class is exported, and its members with it, but not its implementation.
struct __attribute__((visibility("hidden"))) Session::Impl {
  SessionOptions options;
  std::unique_ptr<Culler> culler;
  std::shared_ptr<grpc::Channel> channel;
  std::unique_ptr<v1::ClassifierService::Stub> stub;

  mutable std::mutex mu;
  std::condition_variable cv;
  std::deque<PendingFrame> queue;      // encoded, not yet written
  std::deque<PendingFrame> in_flight;  // written on the current stream, unanswered, in order
  bool stopping = false;
  bool stream_broken = false;
  grpc::ClientContext* current = nullptr;
  std::string session_id;
  std::string replica_id;
  std::string model_id;
  // The session's trace (SessionOptions::traceparent's, or its own); each stream is a new span of
  // it. server_traceparent: what the replica that accepted the latest stream answered.
  TraceContext trace;
  std::string server_traceparent;
  std::vector<ObjectLabel> labels;
  std::deque<FrameResultInfo> polled;
  std::function<void(const FrameResultInfo&)> on_result;
  std::function<void(const ThresholdChange&)> on_threshold;
  std::function<void(std::uint64_t)> on_lost;
  std::function<void(const SessionError&)> on_error;
  // Set once, with failure, when a permanent refusal ended the network thread.
  bool failed = false;
  std::optional<SessionError> last_error;
  SessionCounters counters;
  std::uint64_t next_sequence = 0;
  std::uint64_t last_acknowledged = 0;
  // The limits of the server that accepted the latest stream.
  std::optional<SessionLimits> limits;
  std::thread network;
  std::mt19937_64 rng{std::random_device{}()};
  // The in-flight window's flow control (flow_window.h), and the newest sequence written.
  detail::FlowWindow flow{1};  // sized in Start() from the options
  std::uint64_t last_sent = 0;

  void NetworkLoop();
  Attempt RunStream();
  void ReadLoop(grpc::ClientReaderWriter<v1::StreamRequest, v1::StreamResponse>* stream);
  // Counts `frames` lost, then (unlocked) reports `error` to OnError, if given, and each frame to
  // OnFrameLost, in that order: the reason comes before what it cost.
  void Lose(std::deque<PendingFrame>& frames, std::unique_lock<std::mutex>& lock,
            const std::optional<SessionError>& error = std::nullopt);
  Status FailedStatus() const;  // requires mu
  // Frames that may be unanswered at once: ours, capped by the server's; with flow control, what
  // the window allows now (never more). Requires mu.
  std::size_t WindowCap() const {
    if (!options.respect_server_limits || !limits || limits->max_in_flight_frames == 0) {
      return options.max_in_flight_frames;
    }
    return std::min<std::size_t>(options.max_in_flight_frames, limits->max_in_flight_frames);
  }
  std::size_t InFlightWindow() const {
    return options.adaptive_in_flight ? std::min(WindowCap(), flow.size()) : WindowCap();
  }
};

Result<std::unique_ptr<Session>> Session::Start(const SessionOptions& options) {
  if (options.target.empty()) return Status(ErrorCode::kInvalidArgument, "SessionOptions.target is empty");
  if (options.robot_id.empty()) return Status(ErrorCode::kInvalidArgument, "SessionOptions.robot_id is empty");
  if (options.max_queued_frames == 0 || options.max_in_flight_frames == 0) {
    return Status(ErrorCode::kInvalidArgument, "queue and in-flight limits must be at least 1");
  }
  std::optional<TraceContext> trace = TraceContext::New();
  if (!options.traceparent.empty()) {
    trace = TraceContext::Parse(options.traceparent);
    if (!trace) {
      return Status(ErrorCode::kInvalidArgument,
                    "SessionOptions.traceparent '" + options.traceparent + "' is not a W3C traceparent");
    }
  }
  auto culler = Culler::Create(options.culler);
  if (!culler.ok()) return culler.status();
  auto impl = std::make_unique<Impl>();
  impl->trace = *trace;
  impl->options = options;
  impl->flow = detail::FlowWindow(options.max_in_flight_frames);
  impl->culler = std::move(culler).value();
  impl->counters.threshold = impl->culler->threshold();

  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_KEEPALIVE_TIME_MS, static_cast<int>(options.keepalive_time.count()));
  args.SetInt(GRPC_ARG_KEEPALIVE_TIMEOUT_MS, static_cast<int>(options.keepalive_timeout.count()));
  args.SetInt(GRPC_ARG_KEEPALIVE_PERMIT_WITHOUT_CALLS, 1);
  args.SetInt(GRPC_ARG_HTTP2_MAX_PINGS_WITHOUT_DATA, 0);
  args.SetInt(GRPC_ARG_INITIAL_RECONNECT_BACKOFF_MS, static_cast<int>(options.reconnect_initial_backoff.count()));
  args.SetInt(GRPC_ARG_MAX_RECONNECT_BACKOFF_MS, static_cast<int>(options.reconnect_max_backoff.count()));
  args.SetMaxSendMessageSize(64 << 20);
  // Each session its own connection: a balancer then spreads sessions, and one session's link
  // trouble is not another's.
  args.SetInt("pointcull.session", static_cast<int>(reinterpret_cast<std::uintptr_t>(impl.get()) & 0x7fffffff));
  std::shared_ptr<grpc::ChannelCredentials> credentials;
  if (options.use_tls) {
    grpc::SslCredentialsOptions ssl;
    ssl.pem_root_certs = options.root_certs_pem;
    ssl.pem_private_key = options.client_key_pem;
    ssl.pem_cert_chain = options.client_cert_pem;
    credentials = grpc::SslCredentials(ssl);
  } else {
    credentials = grpc::InsecureChannelCredentials();
  }
  impl->channel = grpc::CreateCustomChannel(options.target, credentials, args);
  impl->stub = v1::ClassifierService::NewStub(impl->channel);
  Impl* raw = impl.get();
  impl->network = std::thread([raw] { raw->NetworkLoop(); });
  return std::unique_ptr<Session>(new Session(std::move(impl)));
}

Session::Session(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Session::~Session() { Stop(); }

SubmitOutcome Session::Submit(const PointCloud& frame, std::chrono::steady_clock::time_point capture,
                              SubmitInfo* info) {
  return Submit(frame, FrameStamp{}, capture, info);
}

SubmitOutcome Session::Submit(const PointCloud& frame, const FrameStamp& stamp,
                              std::chrono::steady_clock::time_point capture, SubmitInfo* info) {
  Impl& s = *impl_;
  const bool stamped = stamp.capture_time != std::chrono::system_clock::time_point{};
  const auto wall_capture = stamped ? stamp.capture_time : detail::WallTimeOf(capture);
  auto refuse = [&s, info] {
    if (info != nullptr) {
      *info = SubmitInfo{};
      info->error = s.FailedStatus();
    }
    return SubmitOutcome::kError;
  };
  if (stamp.frame_id.size() > kMaxFrameIdBytes) {
    if (info != nullptr) {
      *info = SubmitInfo{};
      info->error = Status(ErrorCode::kInvalidArgument, "frame_id is " + std::to_string(stamp.frame_id.size()) +
                                                            " bytes, at most " + std::to_string(kMaxFrameIdBytes));
    }
    return SubmitOutcome::kError;
  }
  {
    // A failed session never sends again: culling would only spend the sensor thread's time.
    std::lock_guard<std::mutex> lock(s.mu);
    if (s.failed) return refuse();
  }
  CullResult r = s.culler->Process(frame, capture);
  std::unique_lock<std::mutex> lock(s.mu);
  if (s.failed) return refuse();  // failed while the culler ran: nothing would take the frame
  const std::uint64_t sequence = ++s.next_sequence;
  if (info != nullptr) {
    *info = SubmitInfo{sequence, r.entropy, r.threshold, r.forced, r.raw_bytes,
                       r.outcome == CullOutcome::kEncoded ? r.payload.size() : 0, r.error};
  }
  ++s.counters.captured;
  s.counters.raw_bytes += r.raw_bytes;
  if (r.outcome == CullOutcome::kError) return SubmitOutcome::kError;
  if (r.outcome == CullOutcome::kCulled) {
    ++s.counters.culled;
    return SubmitOutcome::kCulled;
  }
  auto request = std::make_shared<v1::StreamRequest>();
  v1::Frame* f = request->mutable_frame();
  f->set_sequence(sequence);
  detail::SetWallTime(wall_capture, f->mutable_capture_time());
  f->set_frame_id(stamp.frame_id);
  f->set_codec(static_cast<v1::Codec>(s.options.culler.encode.codec));
  f->set_payload(r.payload.data(), r.payload.size());
  f->set_point_count(r.point_count);
  f->set_scene_entropy(r.entropy);
  f->set_culled_frames_since_last(r.culled_frames_since_last);
  f->set_culled_raw_bytes_since_last(r.culled_raw_bytes_since_last);
  f->set_raw_bytes(r.raw_bytes);
  f->set_forced(r.forced);
  if (r.filter.plane_found) {
    v1::Plane* plane = f->mutable_support_plane();
    plane->set_a(r.filter.plane[0]);
    plane->set_b(r.filter.plane[1]);
    plane->set_c(r.filter.plane[2]);
    plane->set_d(r.filter.plane[3]);
  }
  const std::size_t message_bytes = request->ByteSizeLong();
  if (s.options.respect_server_limits && s.limits) {
    if (Status over = CheckServerLimits(*s.limits, r.point_count, message_bytes); !over.ok()) {
      ++s.counters.over_limit;
      if (info != nullptr) {
        info->payload_bytes = 0;
        info->error = std::move(over);
      }
      return SubmitOutcome::kError;
    }
  }
  s.queue.push_back(PendingFrame{sequence, std::move(request), 0, capture, r.point_count, message_bytes, {}});
  while (s.queue.size() > s.options.max_queued_frames) {
    s.queue.pop_front();  // fresh data beats old data
    ++s.counters.congestion_dropped;
  }
  lock.unlock();
  s.cv.notify_all();
  return SubmitOutcome::kQueued;
}

void Session::Impl::NetworkLoop() {
  std::chrono::milliseconds backoff = options.reconnect_initial_backoff;
  bool first = true;
  for (;;) {
    {
      std::lock_guard<std::mutex> lock(mu);
      if (stopping) return;
      if (!first) ++counters.reconnects;
    }
    first = false;
    const Attempt attempt = RunStream();
    std::unique_lock<std::mutex> lock(mu);
    counters.connected = false;
    // An attempt that ends while Stop() runs is Stop()'s doing, whatever status it carries.
    std::optional<SessionError> error = stopping ? std::nullopt : attempt.error;
    if (error) {
      last_error = error;
      // Set under the same lock that empties the queue: no Submit() can queue behind it.
      if (!error->will_retry) failed = true;
    }
    // Frames the broken stream did not answer: resend (ahead of newer frames, in order) or lose.
    std::deque<PendingFrame> lost;
    while (!in_flight.empty()) {
      PendingFrame f = std::move(in_flight.back());
      in_flight.pop_back();
      if (!stopping && !failed && f.resends < options.max_resends) {
        ++f.resends;
        queue.push_front(std::move(f));
      } else {
        lost.push_front(std::move(f));
      }
    }
    if (failed) {
      for (PendingFrame& f : queue) lost.push_back(std::move(f));
      queue.clear();
    }
    Lose(lost, lock, error);
    if (stopping || failed) return;
    if (attempt.accepted) backoff = options.reconnect_initial_backoff;
    std::uniform_real_distribution<double> jitter(1.0 - options.reconnect_jitter, 1.0 + options.reconnect_jitter);
    const auto wait = std::chrono::milliseconds(static_cast<long long>(backoff.count() * jitter(rng)));
    cv.wait_for(lock, wait, [this] { return stopping; });
    backoff = std::min(options.reconnect_max_backoff, backoff * 2);
  }
}

void Session::Impl::Lose(std::deque<PendingFrame>& frames, std::unique_lock<std::mutex>& lock,
                         const std::optional<SessionError>& error) {
  if (frames.empty() && !error) return;
  counters.lost += frames.size();
  auto lost_callback = on_lost;
  auto error_callback = error ? on_error : nullptr;
  lock.unlock();
  if (error_callback) error_callback(*error);
  if (lost_callback) {
    for (const PendingFrame& f : frames) lost_callback(f.sequence);
  }
  lock.lock();
  cv.notify_all();
}

Status Session::Impl::FailedStatus() const {
  return Status(ErrorCode::kSessionFailed,
                last_error ? last_error->ToString() : std::string("the session has failed"));
}

Attempt Session::Impl::RunStream() {
  if (!channel->WaitForConnected(std::chrono::system_clock::now() + options.connect_timeout)) {
    return Attempt{false, MakeError(StreamCode::kUnavailable,
                                    "no connection to " + options.target + " within " +
                                        std::to_string(options.connect_timeout.count()) + " ms (channel " +
                                        ChannelStateName(channel->GetState(false)) + ")",
                                    SessionErrorPhase::kConnect)};
  }
  grpc::ClientContext context;
  if (!options.bearer_token.empty()) context.AddMetadata("authorization", "Bearer " + options.bearer_token);
  // Each stream is a span of the session's trace: the replica's log lines carry its trace id.
  context.AddMetadata("traceparent", trace.Child().ToHeader());
  {
    std::lock_guard<std::mutex> lock(mu);
    if (stopping) return Attempt{};
    current = &context;
    stream_broken = false;
  }
  auto stream = stub->Stream(&context);
  v1::StreamRequest start;
  v1::SessionStart* st = start.mutable_start();
  {
    std::lock_guard<std::mutex> lock(mu);
    st->set_robot_id(options.robot_id);
    st->set_session_id(session_id);
    st->set_last_acknowledged_sequence(last_acknowledged);
  }
  st->set_entropy_threshold(culler->threshold());
  st->mutable_culling()->set_mode(detail::ToWire(options.culler.policy.mode));
  st->mutable_culling()->set_voxel_size_m(options.culler.filter.voxel_size_m);
  st->mutable_culling()->set_min_range_m(options.culler.filter.min_range_m);
  st->mutable_culling()->set_max_range_m(options.culler.filter.max_range_m);
  st->mutable_culling()->set_force_after_frames(options.culler.policy.force_after_frames);
  st->mutable_culling()->set_force_after_seconds(options.culler.policy.force_after.count() / 1000.0);
  st->add_supported_codecs(static_cast<v1::Codec>(options.culler.encode.codec));
  st->set_sdk_version(POINTCULL_VERSION_STRING);
  v1::StreamResponse response;
  const bool wrote = stream->Write(start);
  const bool read = wrote && stream->Read(&response);
  const bool accepted = read && response.has_accepted();
  // A first message other than SessionAccepted breaks the protocol; the stream is still open, so
  // it is cancelled, and its status (CANCELLED, ours) would only hide what happened.
  std::optional<SessionError> violation;
  if (read && !accepted) {
    // UNKNOWN retries: one misbehaving replica does not speak for the others.
    violation = MakeError(StreamCode::kUnknown, "the server's first message was not SessionAccepted",
                          SessionErrorPhase::kStart);
    context.TryCancel();
  }
  if (accepted) {
    std::lock_guard<std::mutex> lock(mu);
    session_id = response.accepted().session_id();
    replica_id = response.accepted().replica_id();
    model_id = response.accepted().model().model_id();
    // The initial metadata came with the first response.
    const auto& metadata = context.GetServerInitialMetadata();
    const auto tp = metadata.find("traceparent");
    server_traceparent = tp == metadata.end() ? std::string() : std::string(tp->second.data(), tp->second.size());
    limits = detail::FromWire(response.accepted().limits());
    flow.SetMax(WindowCap());
    counters.connected = true;
  }
  std::thread reader;
  if (accepted) reader = std::thread([this, s = stream.get()] { ReadLoop(s); });
  // Writer: one frame at a time from the queue, up to the in-flight limit.
  bool stopped = false;
  while (accepted) {
    std::unique_lock<std::mutex> lock(mu);
    cv.wait(lock, [this] {
      return stopping || stream_broken || (!queue.empty() && in_flight.size() < InFlightWindow());
    });
    if (stopping) {
      stopped = true;
      break;
    }
    if (stream_broken) break;
    PendingFrame f = std::move(queue.front());
    queue.pop_front();
    if (options.respect_server_limits && limits && !CheckServerLimits(*limits, f.points, f.message_bytes).ok()) {
      // Queued before this server's limits were known: it would refuse the frame (or the stream).
      ++counters.over_limit;
      std::deque<PendingFrame> refused;
      refused.push_back(std::move(f));
      Lose(refused, lock);
      continue;
    }
    auto request = f.request;
    const std::size_t bytes = request->frame().payload().size();
    if (f.resends > 0) ++counters.resent;
    f.sent = std::chrono::steady_clock::now();
    last_sent = std::max(last_sent, f.sequence);
    in_flight.push_back(std::move(f));
    // Counted before the write: its answer can arrive (and a Flush return) before Write() does.
    ++counters.sent;
    counters.wire_bytes += bytes;
    lock.unlock();
    if (!stream->Write(*request)) {
      lock.lock();
      --counters.sent;  // never written: the stream had ended
      counters.wire_bytes -= bytes;
      break;
    }
  }
  // Only Stop() cancels an accepted stream. The stream ended by itself otherwise (the reader saw
  // its end, or a write failed, which only a finished stream does): a cancel racing the server's
  // status could replace that status, the one thing worth reporting, with CANCELLED.
  if (stopped) {
    // Nothing unanswered: end the stream as a robot that is done does, by half-closing it, so the
    // replica ends it OK (its logs and metrics tell a stop from a vanished robot, CANCELLED). The
    // replica answers that at once; a second at most, then the stream is cancelled.
    bool idle = false;
    {
      std::lock_guard<std::mutex> lock(mu);
      idle = in_flight.empty() && !stream_broken;
    }
    bool ended = false;
    if (idle && stream->WritesDone()) {
      std::unique_lock<std::mutex> lock(mu);
      ended = cv.wait_for(lock, std::chrono::seconds(1), [this] { return stream_broken; });
    }
    if (!ended) context.TryCancel();
  }
  if (reader.joinable()) reader.join();
  if (!wrote) {
    // Finish() wants the reads drained; a stream that took no write has ended, so this is quick.
    while (stream->Read(&response)) {
    }
  }
  const grpc::Status status = stream->Finish();
  std::lock_guard<std::mutex> lock(mu);
  current = nullptr;
  if (stopping) return Attempt{accepted, std::nullopt};
  if (violation) return Attempt{false, violation};
  return Attempt{accepted, MakeError(static_cast<StreamCode>(status.error_code()), status.error_message(),
                                     accepted ? SessionErrorPhase::kStream : SessionErrorPhase::kStart)};
}

void Session::Impl::ReadLoop(grpc::ClientReaderWriter<v1::StreamRequest, v1::StreamResponse>* stream) {
  v1::StreamResponse response;
  while (stream->Read(&response)) {
    const auto arrived = std::chrono::steady_clock::now();
    if (response.has_threshold_update()) {
      const auto& u = response.threshold_update();
      // A negative or non-finite threshold breaks the protocol: the culler refuses it and keeps
      // its own, and the update is neither counted nor reported as applied. Unapplied updates
      // (apply_threshold_updates false) are reported as the server sent them.
      if (options.apply_threshold_updates && !culler->SetThreshold(u.threshold()).ok()) continue;
      ThresholdChange change{u.threshold(), u.previous_threshold(),
                             detail::ThresholdChangeReasonFromWire(u.reason()), u.caused_by_sequence()};
      std::function<void(const ThresholdChange&)> callback;
      {
        std::lock_guard<std::mutex> lock(mu);
        counters.threshold = u.threshold();
        callback = on_threshold;
      }
      if (callback) callback(change);
    } else if (response.has_result()) {
      FrameResultInfo info = detail::FromWire(response.result());
      std::function<void(const FrameResultInfo&)> callback;
      {
        std::lock_guard<std::mutex> lock(mu);
        const bool overloaded = info.error.code() == ErrorCode::kOverloaded;
        for (const PendingFrame& f : in_flight) {
          if (f.sequence == info.sequence) {
            info.capture_time = f.capture;
            info.capture_to_result = arrived - f.capture;
            flow.OnAnswer(info.sequence, arrived - f.sent, overloaded, last_sent);
            break;
          }
        }
        // Shed by an overloaded replica: a congestion drop like one the link forced here, not a loss
        // (and not a result with labels either).
        if (overloaded) {
          ++counters.congestion_dropped, ++counters.shed;
        } else {
          ++counters.acknowledged;
        }
        last_acknowledged = std::max(last_acknowledged, info.sequence);
        if (info.error.ok()) labels = info.objects;
        polled.push_back(info);
        if (polled.size() > kMaxPolledResults) polled.pop_front();
        callback = on_result;
      }
      if (callback) callback(info);
      // Only now is the frame done: Flush() returning means its callback has run.
      {
        std::lock_guard<std::mutex> lock(mu);
        for (auto it = in_flight.begin(); it != in_flight.end(); ++it) {
          if (it->sequence == info.sequence) {
            in_flight.erase(it);
            break;
          }
        }
      }
      cv.notify_all();
    }
  }
  {
    std::lock_guard<std::mutex> lock(mu);
    stream_broken = true;
  }
  cv.notify_all();
}

void Session::OnResult(std::function<void(const FrameResultInfo&)> callback) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->on_result = std::move(callback);
}
void Session::OnThresholdUpdate(std::function<void(const ThresholdChange&)> callback) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->on_threshold = std::move(callback);
}
void Session::OnFrameLost(std::function<void(std::uint64_t)> callback) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->on_lost = std::move(callback);
}
void Session::OnError(std::function<void(const SessionError&)> callback) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->on_error = std::move(callback);
}

std::optional<FrameResultInfo> Session::PollResult() {
  std::lock_guard<std::mutex> lock(impl_->mu);
  if (impl_->polled.empty()) return std::nullopt;
  FrameResultInfo r = std::move(impl_->polled.front());
  impl_->polled.pop_front();
  return r;
}

std::vector<ObjectLabel> Session::LabelsInEffect() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->labels;
}

SessionCounters Session::counters() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  SessionCounters c = impl_->counters;
  c.threshold = impl_->culler->threshold();
  c.in_flight = impl_->in_flight.size();
  c.window = static_cast<std::uint32_t>(impl_->InFlightWindow());
  return c;
}

std::optional<SessionLimits> Session::server_limits() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->limits;
}

bool Session::failed() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->failed;
}

std::optional<SessionError> Session::last_error() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->last_error;
}

std::string Session::replica_id() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->replica_id;
}

std::string Session::model_id() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->model_id;
}

std::string Session::trace_id() const { return impl_->trace.TraceIdHex(); }  // set once, in Start

std::string Session::server_traceparent() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->server_traceparent;
}

std::string Session::session_id() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->session_id;
}

std::uint64_t Session::last_sequence() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->next_sequence;
}

bool Session::Flush(std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(impl_->mu);
  return impl_->cv.wait_for(lock, timeout, [this] {
    return impl_->queue.empty() && impl_->in_flight.empty();
  });
}

void Session::Stop() {
  Impl& s = *impl_;
  {
    std::lock_guard<std::mutex> lock(s.mu);
    if (s.stopping && !s.network.joinable()) return;
    s.stopping = true;
    // An accepted stream with nothing unanswered has its writer waiting on the condition below,
    // which half-closes it (RunStream); anything else (a connection, a start, a write under way)
    // is cancelled now.
    const bool graceful = s.counters.connected && s.in_flight.empty();
    if (s.current != nullptr && !graceful) s.current->TryCancel();
  }
  s.cv.notify_all();
  if (s.network.joinable()) s.network.join();
  std::unique_lock<std::mutex> lock(s.mu);
  std::deque<PendingFrame> unanswered = std::move(s.queue);
  s.queue.clear();
  for (PendingFrame& f : s.in_flight) unanswered.push_back(std::move(f));
  s.in_flight.clear();
  s.Lose(unanswered, lock);
}

}  // namespace pointcull
