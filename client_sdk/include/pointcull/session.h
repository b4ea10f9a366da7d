#ifndef POINTCULL_SESSION_H_
#define POINTCULL_SESSION_H_

/// \file
/// What a robot program holds: the culler, the encoder and one bidirectional stream to the
/// service, behind a few calls. Submit() never waits for the network; results and threshold updates
/// arrive on callbacks (or by polling); a broken stream is reconnected with backoff and the session
/// resumed with its id and current threshold, on the same replica or another. Every stream end is
/// reported to OnError; a refusal that retrying cannot mend (a wrong token, say) fails the session.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pointcull/culler.h"
#include "pointcull/export.h"
#include "pointcull/frame_stamp.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull {

struct SessionOptions {
  /// The service, host:port (a replica or the load balancer in front of them).
  std::string target;
  std::string robot_id;
  CullerOptions culler;
  /// Whether the server's threshold updates drive the culler (the paper's loop). false keeps the
  /// culler's own threshold (updates are still reported to OnThresholdUpdate): a fixed-threshold
  /// rule, for comparisons.
  bool apply_threshold_updates = true;
  /// Encoded frames waiting for the network. When full, the oldest is dropped (fresh data beats
  /// old data) and counted as a congestion drop.
  std::size_t max_queued_frames = 8;
  /// Frames sent and not yet answered; beyond it frames wait in the queue. The server's own
  /// ServerLimits.max_in_flight_frames caps it further (see respect_server_limits).
  std::size_t max_in_flight_frames = 8;
  /// Flow control: the window of unanswered frames opens by one frame per round trip up to
  /// max_in_flight_frames, and halves (once per round trip) when the server answers a frame
  /// FRAME_ERROR_OVERLOADED or a round trip grows past twice its recent least plus 50 ms. A robot
  /// then keeps in flight what the link and the replica take; the frames beyond wait in the queue,
  /// where the newest replace the oldest (max_queued_frames). false: always max_in_flight_frames.
  bool adaptive_in_flight = true;
  /// Keep to the limits the server announces in SessionAccepted (server_limits()): a frame with
  /// more points than it takes, or a message larger than it reads, is not sent — Submit() returns
  /// kError (kTooManyPoints, kSizeLimit) once the limits are known, and a frame queued before they
  /// were (or under another replica's) is reported to OnFrameLost when its turn comes; both count
  /// in SessionCounters::over_limit — and at most the server's max_in_flight_frames are unanswered
  /// at once. false sends every frame and lets the server answer (a FrameError, or for an
  /// oversized message the end of the stream with RESOURCE_EXHAUSTED): for testing a server.
  bool respect_server_limits = true;
  /// Reconnection: exponential backoff from initial to max, each wait randomised by +-jitter.
  std::chrono::milliseconds reconnect_initial_backoff{100};
  std::chrono::milliseconds reconnect_max_backoff{5000};
  double reconnect_jitter = 0.2;
  /// HTTP/2 keepalive pings: a dead link is noticed within about time + timeout.
  std::chrono::milliseconds keepalive_time{2000};
  std::chrono::milliseconds keepalive_timeout{2000};
  /// How long a (re)connection may take before it counts as failed.
  std::chrono::milliseconds connect_timeout{5000};
  /// Frames sent but unanswered when a stream breaks are sent again this many times, then reported
  /// lost.
  int max_resends = 1;
  /// TLS: empty root_certs_pem means plaintext. A client certificate enables mutual TLS.
  bool use_tls = false;
  std::string root_certs_pem;
  std::string client_cert_pem;
  std::string client_key_pem;
  /// Sent as "authorization: Bearer <token>" on every stream when not empty.
  std::string bearer_token;
  /// A W3C traceparent to continue (e.g. the robot's own tracer's span): the session's streams
  /// carry its trace id, each as a new span, and the server puts that id on every log line of the
  /// session. Empty: the session starts a trace of its own (Session::trace_id()). Start() refuses a
  /// value that is not a traceparent (kInvalidArgument).
  std::string traceparent;
};

/// One recognised object, as the server reported it.
struct ObjectLabel {
  std::uint32_t track_id = 0;
  std::string label;
  float confidence = 0;
  std::array<float, 3> centroid{};
  std::array<float, 3> bbox_min{};
  std::array<float, 3> bbox_max{};
  std::uint32_t point_count = 0;
};

/// The server's answer to one frame. Thread-safety: a value type.
struct FrameResultInfo {
  std::uint64_t sequence = 0;
  std::vector<ObjectLabel> objects;
  /// Not ok() when the server could not process the frame: the wire's FrameErrorCode as the
  /// ErrorCode of the same name (FRAME_ERROR_RATE_LIMITED is kRateLimited, ...; a code this SDK
  /// does not know is kInternal) and the server's message. The session goes on either way.
  Status error;
  double threshold = 0;  ///< the session's threshold after this frame
  std::uint32_t server_us = 0;
  std::uint32_t decoded_points = 0;  ///< points the server decoded
  /// 0 when the server analysed the whole frame; else the depth (z, m) it analysed it to, the deeper
  /// part left out by its voxel budgets (a frame sent unfiltered: 5000 voxels, the nearest).
  float analysed_depth_m = 0;
  /// The capture time given to Submit() for this frame, and the time from it to the result's
  /// arrival, on the robot's steady clock (no clock skew: both ends are this process's). Both are
  /// zero for a result the session was not waiting for. The wire carries the capture time on the
  /// robot's wall clock (Frame.capture_time) and the server echoes it.
  std::chrono::steady_clock::time_point capture_time{};
  std::chrono::steady_clock::duration capture_to_result{};
  /// The frame's stamp as the server echoed it: capture_time is the FrameStamp given to Submit()
  /// (or, without one, the wall-clock reading of the steady capture time), frame_id its frame id.
  /// The objects' boxes and centroids are in that frame, at that time.
  FrameStamp stamp;
  /// The model that labelled the objects: the one the session was accepted with (a replica that
  /// reloads its model gives the new one to new sessions only).
  std::string model_id;
};

/// Why the server moved the threshold (the wire's ThresholdChangeReason).
enum class ThresholdChangeReason {
  kUnspecified = 0,  ///< a server that did not say (or a reason newer than this SDK)
  kLabelMismatch,    ///< a frame's clusters disagreed with their tracks more than they agreed
  kLabelMatch,       ///< ...agreed more than they disagreed
  kSessionStart,     ///< set on session start or resume, e.g. clamped to the server's policy
};

/// Stable, lower-case name, e.g. "label_mismatch".
POINTCULL_EXPORT const char* ThresholdChangeReasonName(ThresholdChangeReason reason);

/// One threshold update from the server. Thread-safety: a value type.
struct ThresholdChange {
  double threshold = 0;
  double previous = 0;
  ThresholdChangeReason reason = ThresholdChangeReason::kUnspecified;
  std::uint64_t caused_by_sequence = 0;
};

/// How a stream ended: gRPC's status codes with grpc::StatusCode's numeric values (the public
/// headers keep gRPC out, so this is a copy), so gRPC's documentation and an operator's runbook
/// apply as they are.
enum class StreamCode {
  kOk = 0,
  kCancelled = 1,
  kUnknown = 2,
  kInvalidArgument = 3,
  kDeadlineExceeded = 4,
  kNotFound = 5,
  kAlreadyExists = 6,
  kPermissionDenied = 7,
  kResourceExhausted = 8,
  kFailedPrecondition = 9,
  kAborted = 10,
  kOutOfRange = 11,
  kUnimplemented = 12,
  kInternal = 13,
  kUnavailable = 14,
  kDataLoss = 15,
  kUnauthenticated = 16,
};

/// gRPC's name of a code, e.g. "UNAUTHENTICATED" (as gRPC's own logs print it).
POINTCULL_EXPORT const char* StreamCodeName(StreamCode code);

/// How far a connection attempt got before it ended.
enum class SessionErrorPhase {
  kConnect,  ///< the channel did not connect within SessionOptions::connect_timeout
  kStart,    ///< the stream ended before SessionAccepted: the service refused the session
  kStream,   ///< an accepted stream ended
};

/// Stable, lower-case name: "connect", "start" or "stream".
POINTCULL_EXPORT const char* SessionErrorPhaseName(SessionErrorPhase phase);

/// One connection attempt or stream that ended without the caller's Stop(); see Session::OnError.
/// Thread-safety: a value type.
struct POINTCULL_EXPORT SessionError {
  /// The stream's final status code. kUnavailable for a connect timeout.
  StreamCode code = StreamCode::kOk;
  /// The server's message; the SDK's own for a connect timeout or a protocol violation.
  std::string message;
  SessionErrorPhase phase = SessionErrorPhase::kStream;
  /// true: the session backs off and reconnects (resuming the session). false: the refusal cannot
  /// heal by retrying, and the session has failed (Session::failed()).
  bool will_retry = true;
  /// e.g. "UNAUTHENTICATED at start: the bearer token is not one this server knows (failed)".
  std::string ToString() const;
};

/// The codes after which a session stops reconnecting: UNAUTHENTICATED, PERMISSION_DENIED,
/// INVALID_ARGUMENT, FAILED_PRECONDITION and UNIMPLEMENTED. Each says the request itself is wrong
/// (the token, the robot or session id, the options, the protocol, the target), and a retry sends
/// the same request again: only a person changing the configuration can mend it. Every other code
/// (UNAVAILABLE from a draining replica or a dead link, RESOURCE_EXHAUSTED from a full replica,
/// CANCELLED, DEADLINE_EXCEEDED, INTERNAL, ...) can pass once a replica recovers or another takes
/// over. Thread-safety: any thread.
POINTCULL_EXPORT bool StreamCodeIsPermanent(StreamCode code);

/// What the server that accepted the session takes (the wire's ServerLimits); 0 = no limit.
/// Thread-safety: a value type.
struct SessionLimits {
  std::uint32_t max_message_bytes = 0;     ///< largest frame message it reads
  std::uint32_t max_points_per_frame = 0;  ///< most points a frame may carry
  std::uint32_t max_in_flight_frames = 0;  ///< frames it holds before it stops reading
  /// Frames per second it processes (bursts as large); the SDK does not pace to it: frames over
  /// it are answered with kRateLimited.
  double max_frames_per_second = 0;
};

struct SessionCounters {
  std::uint64_t captured = 0;
  std::uint64_t culled = 0;              ///< by the entropy test
  /// Encoded but not answered with labels because of congestion: dropped from the full queue (the
  /// link was too slow), or shed by an overloaded server (FRAME_ERROR_OVERLOADED; also in `shed`).
  /// Never counted as lost.
  std::uint64_t congestion_dropped = 0;
  std::uint64_t shed = 0;  ///< answered FRAME_ERROR_OVERLOADED: the server had no room for them
  std::uint64_t sent = 0;                ///< frames written to a stream (resends included)
  std::uint64_t resent = 0;
  std::uint64_t acknowledged = 0;  ///< results received (shed frames are congestion drops instead)
  std::uint64_t lost = 0;          ///< sent, unanswered and not resent again (or never sent)
  /// Frames not sent because they exceed the server's limits (SessionOptions::respect_server_limits):
  /// refused by Submit(), or queued before the limits were known and reported lost (so also in
  /// `lost`).
  std::uint64_t over_limit = 0;
  std::uint64_t in_flight = 0;  ///< written on the current stream and not yet answered, now
  std::uint32_t window = 0;     ///< frames that may be unanswered now (flow control's window)
  std::uint64_t raw_bytes = 0;     ///< raw size of every captured frame
  std::uint64_t wire_bytes = 0;    ///< payload bytes written (resends included)
  std::uint64_t reconnects = 0;
  double threshold = 0;
  bool connected = false;
};

/// What Submit() did with a frame.
enum class SubmitOutcome { kQueued, kCulled, kError };

/// The culler's view of one submitted frame. Thread-safety: a value type.
struct SubmitInfo {
  std::uint64_t sequence = 0;
  double entropy = 0;    ///< scene entropy, nats
  double threshold = 0;  ///< the threshold the decision used
  bool forced = false;   ///< sent by the safety net
  std::uint64_t raw_bytes = 0;
  std::uint64_t payload_bytes = 0;  ///< 0 unless queued
  /// Why, when the outcome is kError: the culler's or encoder's error, or kSessionFailed once the
  /// session has failed (its message then is the SessionError's ToString()). ok() otherwise.
  Status error;
};

/// Thread-safety: Submit() from one thread at a time (the sensor thread). Everything else may be
/// called from any thread. Callbacks run on the session's network thread with no lock held: keep
/// them short, and do not call Stop() or destroy the session from inside one.
class POINTCULL_EXPORT Session {
 public:
  /// Validates the options and starts connecting in the background (Start does not wait for the
  /// service to answer: frames queue until it does). Thread-safety: any thread.
  static Result<std::unique_ptr<Session>> Start(const SessionOptions& options);
  /// Stops (see Stop()). Thread-safety: not from a callback.
  ~Session();
  Session(const Session&) = delete;
  Session& operator=(const Session&) = delete;

  /// Culls and encodes `frame` and queues it for sending; never blocks on the network.
  /// `capture_time` is when the sensor took the frame (steady clock): it goes out on the wall clock
  /// (converted here, once) and comes back as FrameResultInfo::capture_to_result.
  /// Once failed(), returns kError at once without culling, numbering or counting the frame.
  /// A frame over the server's known limits returns kError (see respect_server_limits).
  /// Thread-safety: one caller at a time.
  /// `info`, when given, receives the frame's entropy, threshold and sizes (or the error).
  SubmitOutcome Submit(const PointCloud& frame,
                       std::chrono::steady_clock::time_point capture_time = std::chrono::steady_clock::now(),
                       SubmitInfo* info = nullptr);
  /// The same, with the sensor's own stamp (e.g. a ROS header's, pointcloud2_adapter.h's StampOf):
  /// its capture time goes out as Frame.capture_time instead of this process's clock reading (the
  /// server's capture-to-result latency then counts from the sensor), its frame id as
  /// Frame.frame_id, and both come back on the FrameResultInfo. `capture_time` is still the
  /// steady-clock time FrameResultInfo::capture_to_result counts from. A frame id longer than
  /// kMaxFrameIdBytes returns kError (kInvalidArgument) without culling the frame.
  SubmitOutcome Submit(const PointCloud& frame, const FrameStamp& stamp,
                       std::chrono::steady_clock::time_point capture_time = std::chrono::steady_clock::now(),
                       SubmitInfo* info = nullptr);

  /// Callbacks; set them before the first Submit(). Thread-safety: any thread.
  void OnResult(std::function<void(const FrameResultInfo&)> callback);
  void OnThresholdUpdate(std::function<void(const ThresholdChange&)> callback);
  /// A frame that was sent and will never be answered (after its resends), that was waiting when
  /// the session failed, or that was queued and then found over the server's limits (never sent).
  void OnFrameLost(std::function<void(std::uint64_t sequence)> callback);
  /// Every connection attempt and stream that ends without the caller's Stop(): a connect timeout,
  /// a refusal at start (the stream ended before SessionAccepted), an accepted stream that ended
  /// (a draining replica, a dead link, a server error). Each failed attempt is reported, with no
  /// rate limit of its own: the reconnect backoff already spaces them out. When `will_retry` is
  /// false (StreamCodeIsPermanent()) it is the last call: the session has failed, and the frames
  /// it held are then reported to OnFrameLost. Runs on the network thread, with no lock held.
  /// Thread-safety: any thread.
  void OnError(std::function<void(const SessionError&)> callback);

  /// Results not yet polled, oldest first (bounded: the oldest are forgotten beyond 1024).
  /// Thread-safety: any thread.
  std::optional<FrameResultInfo> PollResult();
  /// The objects of the latest result: the labels in effect, also while frames are culled.
  /// Thread-safety: any thread.
  std::vector<ObjectLabel> LabelsInEffect() const;
  /// Thread-safety: any thread.
  SessionCounters counters() const;
  /// true once the service refused the session in a way retrying cannot mend (see OnError): the
  /// session no longer connects and Submit() returns kError. Thread-safety: any thread.
  bool failed() const;
  /// The latest error reported to OnError (the one that failed the session, when failed()); empty
  /// before any. Thread-safety: any thread.
  std::optional<SessionError> last_error() const;
  /// Empty until the service accepted the session. Thread-safety: any thread.
  std::string session_id() const;
  /// The model the replica that accepted the latest stream classifies this session with (empty
  /// before any did). Thread-safety: any thread.
  std::string model_id() const;
  /// The session's W3C trace id (32 hex digits), fixed from Start() on: search the server's logs
  /// for it. Thread-safety: any thread.
  std::string trace_id() const;
  /// The traceparent the replica answered on the latest accepted stream (its own span in the
  /// session's trace); empty before any, or from a server that sends none. Thread-safety: any thread.
  std::string server_traceparent() const;
  /// The limits of the server that accepted the latest stream (empty before any did).
  /// Thread-safety: any thread.
  std::optional<SessionLimits> server_limits() const;
  /// The replica that accepted the current stream (it changes when a reconnect lands elsewhere).
  /// Thread-safety: any thread.
  std::string replica_id() const;
  /// The sequence number Submit() gave the last frame (0 before the first).
  std::uint64_t last_sequence() const;

  /// Waits until every queued and sent frame is answered (its OnResult callback has returned) or
  /// reported lost, or `timeout` passes. Returns true when nothing is outstanding.
  /// Thread-safety: any thread.
  bool Flush(std::chrono::milliseconds timeout);
  /// Closes the stream and joins the network thread. Frames not yet answered are reported lost.
  /// With none unanswered (after a Flush()) the stream is half-closed and ends OK on the server,
  /// within a second; otherwise it is cancelled (the server counts it CANCELLED). Idempotent.
  /// Thread-safety: any thread except a callback.
  void Stop();

 private:
  struct Impl;
  explicit Session(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull

#endif  // POINTCULL_SESSION_H_
