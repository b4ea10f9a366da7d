#include "grpc/protocol_rules.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "pointcull/version.h"

namespace pointcull::service {
namespace {

constexpr std::size_t kMaxRobotIdLength = 128;
constexpr std::size_t kSessionIdLength = 32;

bool IsValidRobotId(const std::string& id) {
  if (id.empty() || id.size() > kMaxRobotIdLength) return false;
  return std::all_of(id.begin(), id.end(), [](unsigned char c) { return std::isgraph(c) != 0; });
}

bool IsValidSessionId(const std::string& id) {
  return id.size() == kSessionIdLength &&
         std::all_of(id.begin(), id.end(), [](unsigned char c) {
           return std::isdigit(c) != 0 || (c >= 'a' && c <= 'f');
         });
}

}  // namespace

v1::ModelInfo ModelInfoOf(const SvmClassifier& model) {
  v1::ModelInfo info;
  info.set_model_id(model.model_id());
  info.set_version(model.version());
  for (const std::string& l : model.labels()) info.add_labels(l);
  return info;
}

absl::StatusOr<AcceptedSession> AcceptSessionStart(const v1::SessionStart& start,
                                                   const ServerConfig& config,
                                                   const std::string& replica_id,
                                                   const v1::ModelInfo& model,
                                                   const RobotAuthenticator& ids) {
  if (!IsValidRobotId(start.robot_id())) {
    return absl::InvalidArgumentError(
        "SessionStart.robot_id must be 1-128 printable characters without spaces");
  }
  const bool resume = !start.session_id().empty();
  if (resume && !IsValidSessionId(start.session_id())) {
    return absl::InvalidArgumentError(
        "SessionStart.session_id must be empty (new session) or a 32-hex-digit id from "
        "SessionAccepted");
  }
  if (!std::isfinite(start.entropy_threshold()) || start.entropy_threshold() < 0) {
    return absl::InvalidArgumentError("SessionStart.entropy_threshold must be finite and >= 0");
  }
  // The robot's voxel edge sets the session's neighbour grid (SessionPipelineOptions): finer than
  // 5 mm is below what the clustering and descriptors were made for (and quadruples the points a
  // frame); coarser than 5 cm leaves an object a handful of points.
  const double voxel = start.culling().voxel_size_m();
  if (voxel != 0 && !(voxel >= kMinSessionVoxelSizeM && voxel <= kMaxSessionVoxelSizeM)) {
    char message[160];
    std::snprintf(message, sizeof message,
                  "SessionStart.culling.voxel_size_m is %g m: this server processes voxel edges of "
                  "%g to %g m (0 or unset: its default)",
                  voxel, kMinSessionVoxelSizeM, kMaxSessionVoxelSizeM);
    return absl::InvalidArgumentError(message);
  }
  auto decodes = [&config](int c) {
    return std::find(config.codecs.begin(), config.codecs.end(), static_cast<Codec>(c)) !=
           config.codecs.end();
  };
  if (start.supported_codecs_size() > 0 &&
      std::none_of(start.supported_codecs().begin(), start.supported_codecs().end(), decodes)) {
    std::string names;
    for (Codec c : config.codecs) names += std::string(names.empty() ? "" : ", ") + CodecName(c);
    return absl::InvalidArgumentError("no codec in common: this server decodes " + names);
  }

  // The same answer for an id of another robot and an id never issued: nothing to learn.
  if (resume && !ids.SessionBelongsTo(start.session_id(), start.robot_id())) {
    return absl::PermissionDeniedError("session " + start.session_id() + " was not issued to robot '" +
                                       start.robot_id() + "'");
  }

  AcceptedSession out;
  v1::SessionAccepted& a = out.accepted;
  a.set_session_id(resume ? start.session_id() : ids.IssueSessionId(start.robot_id()));
  a.set_resumed(resume);
  // The robot's threshold when it sends one (a resumed session continues from it: the state any
  // replica needs to take the session over; a new one starts where the robot is), held within the
  // policy; the deployment's initial value when it sends none (classifier.proto, SessionStart).
  const double policy_max = std::max(0.0, config.threshold_max);
  const bool robot_sent = start.entropy_threshold() > 0;
  const double threshold = robot_sent ? std::clamp(start.entropy_threshold(), 0.0, policy_max)
                                      : std::clamp(config.threshold_initial, 0.0, policy_max);
  a.set_entropy_threshold(threshold);
  out.robot_threshold = robot_sent ? start.entropy_threshold() : 0.0;
  out.threshold_changed = !robot_sent || threshold != start.entropy_threshold();
  out.voxel_size_m = static_cast<float>(voxel);
  out.acknowledged_sequence = resume ? start.last_acknowledged_sequence() : 0;

  v1::ServerLimits* limits = a.mutable_limits();
  limits->set_max_frames_per_second(config.max_frames_per_second);
  limits->set_max_message_bytes(config.max_message_bytes);
  limits->set_max_points_per_frame(config.max_points_per_frame);
  limits->set_max_in_flight_frames(config.max_in_flight_frames);
  for (Codec c : config.codecs) limits->add_codecs(static_cast<v1::Codec>(c));

  v1::ThresholdPolicy* policy = a.mutable_threshold_policy();
  policy->set_delta(config.threshold_delta);
  policy->set_initial(config.threshold_initial);
  policy->set_max(config.threshold_max);

  *a.mutable_model() = model;
  a.set_server_version(POINTCULL_VERSION_STRING);
  a.set_replica_id(replica_id);
  return out;
}

absl::Status CheckFrameMessage(const v1::Frame& frame, std::uint64_t last_sequence,
                               std::uint64_t acknowledged_sequence) {
  if (frame.codec() == v1::CODEC_UNSPECIFIED || !v1::Codec_IsValid(frame.codec())) {
    return absl::InvalidArgumentError("Frame " + std::to_string(frame.sequence()) +
                                      ": unknown codec " + std::to_string(frame.codec()));
  }
  if (frame.sequence() == 0) {
    return absl::InvalidArgumentError("Frame.sequence 0: a session's frames are numbered from 1, strictly increasing");
  }
  if (frame.sequence() <= acknowledged_sequence) {
    return absl::InvalidArgumentError("Frame.sequence " + std::to_string(frame.sequence()) +
                                      " is at or below the resumed session's last_acknowledged_sequence " +
                                      std::to_string(acknowledged_sequence) +
                                      ": that frame was answered already");
  }
  if (frame.sequence() <= last_sequence) {
    return absl::InvalidArgumentError("Frame.sequence " + std::to_string(frame.sequence()) +
                                      " does not increase (previous " +
                                      std::to_string(last_sequence) + ")");
  }
  return absl::OkStatus();
}

}  // namespace pointcull::service
