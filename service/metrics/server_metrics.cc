#include "metrics/server_metrics.h"

#include <prometheus/counter.h>
#include <prometheus/gauge.h>
#include <prometheus/histogram.h>
#include <prometheus/registry.h>

#include <cctype>
#include <cmath>
#include <mutex>
#include <set>

#include "decode/decode_sandbox.h"
#include "pointcull/version.h"

namespace pointcull::service {
namespace {

// 0.1 ms .. 200 ms, roughly doubling: the span of one frame's stages.
prometheus::Histogram::BucketBoundaries StageBuckets() {
  return {0.0001, 0.0002, 0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2};
}

// 1 ms .. 10 s: a frame's whole way from the sensor (robot filter and encode, queue, link, server
// queue and stages) to its answer, congestion included.
prometheus::Histogram::BucketBoundaries CaptureBuckets() {
  return {0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.5, 1, 2, 5, 10};
}

// Scene entropy in nats: a frame of n equally filled voxels has ln n (1,000 voxels: 6.9; the
// simulated and real frames here: 7-8.5).
prometheus::Histogram::BucketBoundaries EntropyBuckets() {
  return {1, 2, 3, 4, 5, 6, 6.5, 7, 7.5, 8, 8.5, 9, 10, 12};
}

constexpr std::size_t kMaxSdkVersionLabels = 16;

// Up to 3 digits at s[at], as a number; advances `at`. -1 when there are none or more than 3.
int SmallNumber(std::string_view s, std::size_t& at) {
  int value = 0;
  std::size_t digits = 0;
  while (at < s.size() && std::isdigit(static_cast<unsigned char>(s[at])) != 0) {
    if (++digits > 3) return -1;
    value = value * 10 + (s[at++] - '0');
  }
  return digits == 0 ? -1 : value;
}

}  // namespace

std::string SdkVersionLabel(std::string_view v) {
  if (v.empty()) return "unknown";
  std::size_t at = 0;
  const int major = SmallNumber(v, at);
  if (major < 0 || at >= v.size() || v[at] != '.') return "other";
  ++at;
  const int minor = SmallNumber(v, at);
  if (minor < 0) return "other";
  // What follows the minor version, if anything, starts a patch or pre-release part.
  if (at < v.size() && v[at] != '.' && v[at] != '-' && v[at] != '+') return "other";
  return std::to_string(major) + "." + std::to_string(minor);
}

struct ServerMetrics::Impl {
  explicit Impl(std::shared_ptr<prometheus::Registry> r)
      : registry(std::move(r)),
        sessions_active(prometheus::BuildGauge().Name("pointcull_sessions_active")
                            .Help("Streams with an accepted session on this replica").Register(*registry).Add({})),
        sessions_started(prometheus::BuildCounter().Name("pointcull_sessions_started_total")
                             .Help("Sessions accepted, by whether they resumed an earlier one").Register(*registry)),
        sessions_ended(prometheus::BuildCounter().Name("pointcull_sessions_ended_total")
                           .Help("Session streams ended, accepted or refused, by gRPC status code")
                           .Register(*registry)),
        frames_received(prometheus::BuildCounter().Name("pointcull_frames_received_total")
                            .Help("Frame messages received, by codec").Register(*registry)),
        frames_decoded(prometheus::BuildCounter().Name("pointcull_frames_decoded_total")
                           .Help("Frames decoded and analysed").Register(*registry).Add({})),
        frames_rejected(prometheus::BuildCounter().Name("pointcull_frames_rejected_total")
                            .Help("Frames answered with a FrameError, by error code").Register(*registry)),
        payload_bytes(prometheus::BuildCounter().Name("pointcull_payload_bytes_total")
                          .Help("Frame payload bytes received (the wire cost)").Register(*registry).Add({})),
        culled_frames(prometheus::BuildCounter().Name("pointcull_client_culled_frames_total")
                          .Help("Frames robots culled, as they report it").Register(*registry).Add({})),
        culled_raw_bytes(prometheus::BuildCounter().Name("pointcull_client_culled_raw_bytes_total")
                             .Help("Raw sensor bytes robots did not send (culled frames)").Register(*registry).Add({})),
        sent_raw_bytes(prometheus::BuildCounter().Name("pointcull_client_sent_raw_bytes_total")
                           .Help("Raw sensor bytes of the frames robots sent, before filtering").Register(*registry).Add({})),
        stage_seconds(prometheus::BuildHistogram().Name("pointcull_stage_seconds")
                          .Help("Server time per frame and stage").Register(*registry)),
        queue_wait(prometheus::BuildHistogram().Name("pointcull_queue_wait_seconds")
                       .Help("Time a frame waited in its session's queue").Register(*registry)
                       .Add({}, StageBuckets())),
        in_flight(prometheus::BuildGauge().Name("pointcull_frames_in_flight")
                      .Help("Frames received and not yet answered").Register(*registry).Add({})),
        objects(prometheus::BuildCounter().Name("pointcull_objects_classified_total")
                    .Help("Clusters classified, by label").Register(*registry)),
        votes(prometheus::BuildCounter().Name("pointcull_label_votes_total")
                  .Help("Algorithm 2 votes: clusters whose label matched or mismatched their match")
                  .Register(*registry)),
        threshold_changes(prometheus::BuildCounter().Name("pointcull_threshold_changes_total")
                              .Help("Frames that moved a session's threshold, by direction").Register(*registry)),
        thresholds(prometheus::BuildHistogram().Name("pointcull_session_threshold_nats")
                       .Help("Session entropy threshold after each frame, nats").Register(*registry)
                       .Add({}, prometheus::Histogram::BucketBoundaries{0, 0.005, 0.01, 0.02, 0.03, 0.05, 0.08, 0.1, 0.2, 0.5})),
        helpers_started(prometheus::BuildCounter().Name("pointcull_decoder_helpers_started_total")
                            .Help("Draco/PCL octree decoder helper processes started").Register(*registry).Add({})),
        helpers_ended(prometheus::BuildCounter().Name("pointcull_decoder_helpers_ended_total")
                          .Help("Decoder helpers ended by a payload: crashed, deadline or protocol")
                          .Register(*registry)),
        model_info(prometheus::BuildGauge().Name("pointcull_model_info")
                       .Help("The model new sessions get; the value is always 1").Register(*registry)),
        model_reloads(prometheus::BuildCounter().Name("pointcull_model_reloads_total")
                          .Help("Model reloads (SIGHUP or a changed file), by result").Register(*registry)),
        saturated(prometheus::BuildGauge().Name("pointcull_replica_saturated")
                      .Help("1 while the replica sheds frames (OVERLOADED) and reports NOT_SERVING to new sessions")
                      .Register(*registry).Add({})),
        sdk_sessions(prometheus::BuildCounter().Name("pointcull_sdk_sessions_total")
                         .Help("Sessions accepted, by the robot SDK's major.minor version (bounded: "
                               "unknown, other)").Register(*registry)),
        capture_to_result(prometheus::BuildHistogram().Name("pointcull_capture_to_result_seconds")
                              .Help("From a frame's capture (robot clock) to its result ready to send "
                                    "(server clock), processed frames").Register(*registry)
                              .Add({}, CaptureBuckets())),
        capture_skewed(prometheus::BuildCounter().Name("pointcull_capture_time_skewed_total")
                           .Help("Results whose capture-to-result time was negative or over 1 h: robot "
                                 "and server clocks disagree").Register(*registry).Add({})),
        scene_entropy(prometheus::BuildHistogram().Name("pointcull_frame_scene_entropy_nats")
                          .Help("Scene entropy of the frames robots sent, as they computed it").Register(*registry)
                          .Add({}, EntropyBuckets())),
        forced_frames(prometheus::BuildCounter().Name("pointcull_frames_forced_total")
                          .Help("Frames robots' safety nets forced out despite the entropy test")
                          .Register(*registry).Add({})) {
    for (const char* stage : {"decode", "segment", "normals", "describe", "classify", "track"}) {
      stages.push_back(&stage_seconds.Add({{"stage", stage}}, StageBuckets()));
    }
    // Every value of the small fixed label sets exists from the start, at 0: a dashboard's ratio
    // of two series (mismatch votes over all votes) then has data before the first mismatch, and
    // rate() sees the first increment.
    for (const char* vote : {"match", "mismatch"}) votes.Add({{"vote", vote}});
    for (const char* direction : {"up", "down"}) threshold_changes.Add({{"direction", direction}});
    for (const char* resumed : {"true", "false"}) sessions_started.Add({{"resumed", resumed}});
    for (const char* code : {"OK", "CANCELLED", "INVALID_ARGUMENT", "FAILED_PRECONDITION", "UNAUTHENTICATED",
                             "PERMISSION_DENIED", "RESOURCE_EXHAUSTED", "UNAVAILABLE", "INTERNAL"}) {
      sessions_ended.Add({{"code", code}});
    }
    for (const char* result : {"ok", "failed"}) model_reloads.Add({{"result", result}});
    // What an operator alerts on exists before it first happens.
    for (const char* code : {"overloaded", "rate_limited", "corrupt"}) frames_rejected.Add({{"code", code}});
    // This server's own SDK version and the catch-alls exist from the start too.
    for (const std::string& version : {SdkVersionLabel(POINTCULL_VERSION_STRING), std::string("unknown"),
                                       std::string("other")}) {
      SdkSessions(version);
    }
  }

  // The counter of `label`, or of "other" once kMaxSdkVersionLabels distinct versions were seen.
  prometheus::Counter& SdkSessions(const std::string& label) {
    std::lock_guard<std::mutex> lock(sdk_mu);
    if (label != "unknown" && label != "other" && sdk_labels.count(label) == 0) {
      if (sdk_labels.size() >= kMaxSdkVersionLabels) return sdk_sessions.Add({{"sdk_version", "other"}});
      sdk_labels.insert(label);
    }
    return sdk_sessions.Add({{"sdk_version", label}});
  }

  // The sandbox counts for the whole process; the counters take what changed since the last frame
  // (nearly always nothing: one comparison).
  void FollowDecoderHelpers() {
    const sandbox::DecoderHelperCounts now = sandbox::DecoderHelperCountsNow();
    std::lock_guard<std::mutex> lock(helpers_mu);
    const sandbox::DecoderHelperCounts& seen = helpers_seen;
    if (now == seen) return;
    helpers_started.Increment(static_cast<double>(now.started - seen.started));
    helpers_crashed.Increment(static_cast<double>(now.crashed - seen.crashed));
    helpers_late.Increment(static_cast<double>(now.missed_deadline - seen.missed_deadline));
    helpers_out_of_protocol.Increment(static_cast<double>(now.out_of_protocol - seen.out_of_protocol));
    helpers_seen = now;
  }

  std::shared_ptr<prometheus::Registry> registry;
  prometheus::Gauge& sessions_active;
  prometheus::Family<prometheus::Counter>& sessions_started;
  prometheus::Family<prometheus::Counter>& sessions_ended;
  prometheus::Family<prometheus::Counter>& frames_received;
  prometheus::Counter& frames_decoded;
  prometheus::Family<prometheus::Counter>& frames_rejected;
  prometheus::Counter& payload_bytes;
  prometheus::Counter& culled_frames;
  prometheus::Counter& culled_raw_bytes;
  prometheus::Counter& sent_raw_bytes;
  prometheus::Family<prometheus::Histogram>& stage_seconds;
  std::vector<prometheus::Histogram*> stages;
  prometheus::Histogram& queue_wait;
  prometheus::Gauge& in_flight;
  prometheus::Family<prometheus::Counter>& objects;
  prometheus::Family<prometheus::Counter>& votes;
  prometheus::Family<prometheus::Counter>& threshold_changes;
  prometheus::Histogram& thresholds;
  prometheus::Counter& helpers_started;
  prometheus::Family<prometheus::Counter>& helpers_ended;
  prometheus::Counter& helpers_crashed = helpers_ended.Add({{"reason", "crashed"}});
  prometheus::Counter& helpers_late = helpers_ended.Add({{"reason", "deadline"}});
  prometheus::Counter& helpers_out_of_protocol = helpers_ended.Add({{"reason", "protocol"}});
  std::mutex helpers_mu;
  sandbox::DecoderHelperCounts helpers_seen = sandbox::DecoderHelperCountsNow();  // counted from here on
  prometheus::Family<prometheus::Gauge>& model_info;
  prometheus::Family<prometheus::Counter>& model_reloads;
  prometheus::Gauge& saturated;
  std::mutex model_mu;
  prometheus::Gauge* current_model = nullptr;  // the series of the model new sessions get
  prometheus::Family<prometheus::Counter>& sdk_sessions;
  std::mutex sdk_mu;
  std::set<std::string> sdk_labels;  // distinct major.minor labels made so far
  prometheus::Histogram& capture_to_result;
  prometheus::Counter& capture_skewed;
  prometheus::Histogram& scene_entropy;
  prometheus::Counter& forced_frames;
};

ServerMetrics::ServerMetrics(std::shared_ptr<prometheus::Registry> registry)
    : impl_(std::make_unique<Impl>(std::move(registry))) {}
ServerMetrics::~ServerMetrics() = default;

std::shared_ptr<prometheus::Registry> ServerMetrics::registry() const { return impl_->registry; }

void ServerMetrics::SessionStarted(bool resumed, std::string_view sdk_version) {
  impl_->sessions_active.Increment();
  impl_->sessions_started.Add({{"resumed", resumed ? "true" : "false"}}).Increment();
  impl_->SdkSessions(SdkVersionLabel(sdk_version)).Increment();
}

void ServerMetrics::SessionEnded(const std::string& code, bool accepted) {
  if (accepted) impl_->sessions_active.Decrement();
  impl_->sessions_ended.Add({{"code", code}}).Increment();
}

void ServerMetrics::SetSaturated(bool saturated) { impl_->saturated.Set(saturated ? 1 : 0); }

void ServerMetrics::ModelReloaded(bool ok) { impl_->model_reloads.Add({{"result", ok ? "ok" : "failed"}}).Increment(); }

void ServerMetrics::FrameReceived(const ReceivedFrame& f) {
  impl_->frames_received.Add({{"codec", CodecName(f.codec)}}).Increment();
  impl_->payload_bytes.Increment(static_cast<double>(f.payload_bytes));
  impl_->culled_frames.Increment(f.culled_frames);
  impl_->culled_raw_bytes.Increment(static_cast<double>(f.culled_raw_bytes));
  impl_->sent_raw_bytes.Increment(static_cast<double>(f.raw_bytes));
  // 0 is what a robot that computes no entropy sends (proto3 cannot tell it from unset).
  if (std::isfinite(f.scene_entropy) && f.scene_entropy > 0) impl_->scene_entropy.Observe(f.scene_entropy);
  if (f.forced) impl_->forced_frames.Increment();
}

void ServerMetrics::ResultWritten(double seconds) {
  if (seconds >= 0 && seconds <= kMaxCaptureToResultSeconds) {
    impl_->capture_to_result.Observe(seconds);
  } else {
    impl_->capture_skewed.Increment();  // NaN too: a capture time no clock can have
  }
}

void ServerMetrics::FrameProcessed(const FrameOutcome& outcome, std::uint32_t queue_wait_us,
                                   double threshold, const std::vector<std::string>& labels) {
  impl_->queue_wait.Observe(queue_wait_us * 1e-6);
  impl_->FollowDecoderHelpers();
  if (!outcome.error.ok()) {
    impl_->frames_rejected.Add({{"code", ErrorCodeName(outcome.error.code())}}).Increment();
    return;
  }
  impl_->frames_decoded.Increment();
  const std::uint32_t us[6] = {outcome.times.decode_us,   outcome.times.segment_us,
                               outcome.times.normals_us,  outcome.times.describe_us,
                               outcome.times.classify_us, outcome.times.track_us};
  for (std::size_t k = 0; k < 6; ++k) impl_->stages[k]->Observe(us[k] * 1e-6);
  for (const auto& o : outcome.objects) {
    const bool known = o.label_id >= 0 && static_cast<std::size_t>(o.label_id) < labels.size();
    impl_->objects.Add({{"label", known ? labels[static_cast<std::size_t>(o.label_id)] : "none"}}).Increment();
  }
  if (outcome.step.mismatches > 0) impl_->votes.Add({{"vote", "mismatch"}}).Increment(outcome.step.mismatches);
  if (outcome.step.matches > 0) impl_->votes.Add({{"vote", "match"}}).Increment(outcome.step.matches);
  if (outcome.step.changed()) {
    impl_->threshold_changes.Add({{"direction", outcome.step.after > outcome.step.before ? "up" : "down"}})
        .Increment();
  }
  impl_->thresholds.Observe(threshold);
}

void ServerMetrics::InFlight(int delta) { impl_->in_flight.Increment(delta); }

void ServerMetrics::SetModel(const std::string& model_id, const std::string& version) {
  // One series: the model new sessions get. The one it replaces goes (sessions still on it show
  // in their results' model_id, not here).
  std::lock_guard<std::mutex> lock(impl_->model_mu);
  prometheus::Gauge& next = impl_->model_info.Add({{"model_id", model_id}, {"version", version}});
  if (impl_->current_model != nullptr && impl_->current_model != &next) impl_->model_info.Remove(impl_->current_model);
  next.Set(1);
  impl_->current_model = &next;
}

}  // namespace pointcull::service
