#ifndef POINTCULL_SERVICE_GRPC_PROTOCOL_RULES_H_
#define POINTCULL_SERVICE_GRPC_PROTOCOL_RULES_H_

// The v1 stream's rules for what a client may send, kept apart from the reactor so they can be
// read and tested on their own. Violations end the stream with the returned status.

#include <absl/status/status.h>
#include <absl/status/statusor.h>

#include <cstdint>
#include <string>

#include "pointcull/v1/classifier.pb.h"
#include "core/svm_classifier.h"
#include "grpc/robot_auth.h"
#include "server_config.h"

namespace pointcull::service {

/// The voxel edges (SessionStart.culling.voxel_size_m, metres) a session may ask the server to
/// process its frames at; 0 means the server's own (PipelineOptions::voxel_size_m).
inline constexpr double kMinSessionVoxelSizeM = 0.005;
inline constexpr double kMaxSessionVoxelSizeM = 0.05;

/// What a session is given when its start message is accepted.
/// A model as SessionAccepted reports it.
v1::ModelInfo ModelInfoOf(const SvmClassifier& model);

struct AcceptedSession {
  v1::SessionAccepted accepted;
  /// Set when the server's threshold differs from the one the robot said it runs with.
  bool threshold_changed = false;
  double robot_threshold = 0.0;
  /// The voxel edge the robot's frames arrive at, metres; 0: the robot did not say (the server's
  /// default applies).
  float voxel_size_m = 0.0F;
  /// Frames of this stream must lie above this sequence: the robot's last_acknowledged_sequence on
  /// a resume (its frames up to it were answered already), 0 for a new session.
  std::uint64_t acknowledged_sequence = 0;
};

/// Validates a SessionStart and builds the answer: a session id `ids` issues to the robot, or the
/// resumed one with the robot's echoed threshold clamped to the policy. Codes: INVALID_ARGUMENT
/// for a missing or malformed robot id, session id or threshold, a voxel size outside
/// [kMinSessionVoxelSizeM, kMaxSessionVoxelSizeM] (other than 0), or no codec in common;
/// PERMISSION_DENIED for resuming a session `ids` did not issue to this robot.
absl::StatusOr<AcceptedSession> AcceptSessionStart(const v1::SessionStart& start,
                                                   const ServerConfig& config,
                                                   const std::string& replica_id,
                                                   const v1::ModelInfo& model,
                                                   const RobotAuthenticator& ids);

/// Checks a frame message against the stream's state before it is queued: INVALID_ARGUMENT for an
/// unspecified or unknown codec, a sequence that does not increase over `last_sequence` (the
/// stream's previous frame), or one at or below `acknowledged_sequence` (AcceptedSession's: a
/// frame the robot already has the result of).
absl::Status CheckFrameMessage(const v1::Frame& frame, std::uint64_t last_sequence,
                               std::uint64_t acknowledged_sequence = 0);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_GRPC_PROTOCOL_RULES_H_
