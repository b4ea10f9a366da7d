#include "grpc/protocol_rules.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>

#include "wire_conversions.h"
#include "grpc/status_mapping.h"

namespace pointcull::service {
namespace {

v1::ModelInfo Model(const std::string& id) {
  v1::ModelInfo m;
  m.set_model_id(id);
  m.add_labels("box");
  return m;
}

// Session ids with the built-in key, as a replica without robot tokens issues them.
const RobotAuthenticator& Ids() {
  static const RobotAuthenticator ids = *RobotAuthenticator::Create("", "");
  return ids;
}

v1::SessionStart ValidStart() {
  v1::SessionStart s;
  s.set_robot_id("robot-7");
  s.set_entropy_threshold(0.05);
  return s;
}

TEST(WallTimeTest, ASteadyInstantMapsOntoTheSystemClockAtTheSameDistanceFromNow) {
  const auto steady_now = std::chrono::steady_clock::now();
  const auto system_now = std::chrono::system_clock::now();
  const auto wall = pointcull::detail::WallTimeOf(steady_now - std::chrono::milliseconds(300));
  const auto ago = std::chrono::duration_cast<std::chrono::microseconds>(system_now - wall);
  EXPECT_GE(ago, std::chrono::microseconds(300000 - 2000));
  EXPECT_LE(ago, std::chrono::microseconds(300000 + 2000));
}

TEST(ProtocolRulesTest, NewSessionGetsAFreshIdAndStartsAtTheRobotsThreshold) {
  ServerConfig config;
  auto a = AcceptSessionStart(ValidStart(), config, "replica-a", Model("model-x"), Ids());
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_EQ(a->accepted.session_id().size(), 32U);
  EXPECT_FALSE(a->accepted.resumed());
  EXPECT_DOUBLE_EQ(a->accepted.entropy_threshold(), 0.05);  // the robot's, within the policy
  EXPECT_FALSE(a->threshold_changed);
  EXPECT_EQ(a->accepted.replica_id(), "replica-a");
  EXPECT_EQ(a->accepted.model().model_id(), "model-x");
  EXPECT_EQ(a->accepted.model().labels(0), "box");
  EXPECT_DOUBLE_EQ(a->accepted.threshold_policy().delta(), config.threshold_delta);
  EXPECT_EQ(a->accepted.limits().max_points_per_frame(), config.max_points_per_frame);
}

TEST(ProtocolRulesTest, ANewSessionsThresholdIsClampedToThePolicyAndTheInitialOneWhenNoneIsSent) {
  ServerConfig config;
  v1::SessionStart high = ValidStart();
  high.set_entropy_threshold(0.5);
  auto a = AcceptSessionStart(high, config, "replica-a", Model("model-x"), Ids());
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_DOUBLE_EQ(a->accepted.entropy_threshold(), config.threshold_max);
  EXPECT_TRUE(a->threshold_changed);
  EXPECT_DOUBLE_EQ(a->robot_threshold, 0.5);

  v1::SessionStart none = ValidStart();
  none.clear_entropy_threshold();  // what a client that leaves the field out sends: 0
  auto b = AcceptSessionStart(none, config, "replica-a", Model("model-x"), Ids());
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_DOUBLE_EQ(b->accepted.entropy_threshold(), config.threshold_initial);
  EXPECT_TRUE(b->threshold_changed);
}

TEST(ProtocolRulesTest, ResumeKeepsTheIdAndTheEchoedThresholdClampedToMax) {
  ServerConfig config;
  v1::SessionStart s = ValidStart();
  s.set_session_id(Ids().IssueSessionId(s.robot_id()));
  s.set_entropy_threshold(0.07);
  auto a = AcceptSessionStart(s, config, "r", Model("m"), Ids());
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(a->accepted.resumed());
  EXPECT_EQ(a->accepted.session_id(), s.session_id());
  EXPECT_DOUBLE_EQ(a->accepted.entropy_threshold(), 0.07);
  EXPECT_FALSE(a->threshold_changed);

  s.set_entropy_threshold(5.0);
  auto clamped = AcceptSessionStart(s, config, "r", Model("m"), Ids());
  ASSERT_TRUE(clamped.ok());
  EXPECT_DOUBLE_EQ(clamped->accepted.entropy_threshold(), config.threshold_max);

  // Another robot's session, or a well-formed id never issued, is not resumed.
  v1::SessionStart other = s;
  other.set_robot_id("robot-8");
  auto stolen = AcceptSessionStart(other, config, "r", Model("m"), Ids());
  ASSERT_FALSE(stolen.ok());
  EXPECT_EQ(stolen.status().code(), absl::StatusCode::kPermissionDenied);
  s.set_session_id("0123456789abcdef0123456789abcdef");
  EXPECT_EQ(AcceptSessionStart(s, config, "r", Model("m"), Ids()).status().code(),
            absl::StatusCode::kPermissionDenied);
}

TEST(ProtocolRulesTest, MalformedStartsAreInvalidArgument) {
  ServerConfig config;
  auto expect_invalid = [&](v1::SessionStart s, const char* why) {
    auto a = AcceptSessionStart(s, config, "r", Model("m"), Ids());
    ASSERT_FALSE(a.ok()) << why;
    EXPECT_EQ(a.status().code(), absl::StatusCode::kInvalidArgument) << why;
  };
  v1::SessionStart s = ValidStart();
  s.clear_robot_id();
  expect_invalid(s, "no robot id");
  s = ValidStart();
  s.set_robot_id("has space");
  expect_invalid(s, "space in robot id");
  s = ValidStart();
  s.set_session_id("not-hex");
  expect_invalid(s, "bad session id");
  s = ValidStart();
  s.set_entropy_threshold(std::nan(""));
  expect_invalid(s, "NaN threshold");
  s = ValidStart();
  s.set_entropy_threshold(-1);
  expect_invalid(s, "negative threshold");
  s = ValidStart();
  s.add_supported_codecs(v1::CODEC_PCL_OCTREE);
  ServerConfig no_octree;
  no_octree.codecs = {Codec::kVoxel, Codec::kDraco};
  auto refused = AcceptSessionStart(s, no_octree, "r", Model("m"), Ids());
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("voxel, draco"), std::string::npos);
  EXPECT_TRUE(AcceptSessionStart(s, config, "r", Model("m"), Ids()).ok()) << "the default server decodes it";
}

TEST(ProtocolRulesTest, FrameRules) {
  v1::Frame f;
  f.set_sequence(5);
  f.set_codec(v1::CODEC_DRACO);
  EXPECT_TRUE(CheckFrameMessage(f, 4).ok());
  EXPECT_EQ(CheckFrameMessage(f, 5).code(), absl::StatusCode::kInvalidArgument);
  f.set_codec(v1::CODEC_UNSPECIFIED);
  EXPECT_EQ(CheckFrameMessage(f, 0).code(), absl::StatusCode::kInvalidArgument);
  f.set_codec(static_cast<v1::Codec>(42));
  EXPECT_EQ(CheckFrameMessage(f, 0).code(), absl::StatusCode::kInvalidArgument);
  // A new session's first frame numbered 0: refused, saying where numbering starts (it said "the
  // resumed session's last_acknowledged_sequence 0", which a new session does not have).
  f.set_codec(v1::CODEC_RAW);
  f.set_sequence(0);
  const absl::Status zero = CheckFrameMessage(f, 0);
  EXPECT_EQ(zero.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(zero.message().find("numbered from 1"), std::string::npos) << zero.message();
}

// The robot's voxel edge is the session's, within the documented range; 0 leaves the server's.
TEST(ProtocolRulesTest, TheRobotsVoxelSizeIsAcceptedWithinItsRange) {
  ServerConfig config;
  v1::SessionStart s = ValidStart();
  auto unset = AcceptSessionStart(s, config, "r", Model("m"), Ids());
  ASSERT_TRUE(unset.ok()) << unset.status();
  EXPECT_EQ(unset->voxel_size_m, 0.0F) << "unset: the server's default";
  for (const double v : {kMinSessionVoxelSizeM, 0.01, 0.02, kMaxSessionVoxelSizeM}) {
    s.mutable_culling()->set_voxel_size_m(v);
    auto a = AcceptSessionStart(s, config, "r", Model("m"), Ids());
    ASSERT_TRUE(a.ok()) << v << ": " << a.status();
    EXPECT_FLOAT_EQ(a->voxel_size_m, static_cast<float>(v));
  }
  // The SDK's default filter edge is 0.01F, which is a little less than 0.01 as a double.
  s.mutable_culling()->set_voxel_size_m(0.01F);
  EXPECT_TRUE(AcceptSessionStart(s, config, "r", Model("m"), Ids()).ok());
  for (const double v : {0.004, 0.051, 0.5, -0.01, std::nan(""), std::numeric_limits<double>::infinity()}) {
    s.mutable_culling()->set_voxel_size_m(v);
    auto a = AcceptSessionStart(s, config, "r", Model("m"), Ids());
    ASSERT_FALSE(a.ok()) << v;
    EXPECT_EQ(a.status().code(), absl::StatusCode::kInvalidArgument) << v;
    EXPECT_NE(a.status().message().find("SessionStart.culling.voxel_size_m"), std::string::npos) << a.status();
    EXPECT_NE(a.status().message().find("0.005 to 0.05 m"), std::string::npos) << a.status();
  }
}

// A resumed stream takes only frames above what the robot already has the results of.
TEST(ProtocolRulesTest, AResumeTakesOnlyFramesAboveTheLastAcknowledgedSequence) {
  ServerConfig config;
  v1::SessionStart s = ValidStart();
  s.set_last_acknowledged_sequence(7);
  auto fresh = AcceptSessionStart(s, config, "r", Model("m"), Ids());
  ASSERT_TRUE(fresh.ok());
  EXPECT_EQ(fresh->acknowledged_sequence, 0U) << "a new session has nothing acknowledged";
  s.set_session_id(Ids().IssueSessionId(s.robot_id()));
  auto resumed = AcceptSessionStart(s, config, "r", Model("m"), Ids());
  ASSERT_TRUE(resumed.ok());
  EXPECT_EQ(resumed->acknowledged_sequence, 7U);

  v1::Frame f;
  f.set_codec(v1::CODEC_VOXEL);
  f.set_sequence(8);
  EXPECT_TRUE(CheckFrameMessage(f, 0, 7).ok()) << "the first frame after the acknowledged ones";
  for (const std::uint64_t duplicate : {7U, 3U}) {
    f.set_sequence(duplicate);
    const absl::Status st = CheckFrameMessage(f, 0, 7);
    EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << duplicate;
    EXPECT_NE(st.message().find("last_acknowledged_sequence 7"), std::string::npos) << st;
  }
  f.set_sequence(9);
  EXPECT_EQ(CheckFrameMessage(f, 9, 7).code(), absl::StatusCode::kInvalidArgument) << "and still increasing";
}

TEST(ProtocolRulesTest, SessionIdsAreHexAndDistinct) {
  std::set<std::string> ids;
  for (int i = 0; i < 1000; ++i) {
    std::string id = Ids().IssueSessionId("robot-7");
    ASSERT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
    ids.insert(id);
  }
  EXPECT_EQ(ids.size(), 1000U);
}

// Each wire FrameErrorCode has an SDK ErrorCode of its own, and the server's mapping sends that
// code back as the same wire value: a robot sees exactly the error the server meant.
TEST(FrameErrorMappingTest, EveryWireCodeHasItsOwnSdkCodeAndMapsBack) {
  const google::protobuf::EnumDescriptor* codes = v1::FrameErrorCode_descriptor();
  std::set<ErrorCode> seen;
  for (int i = 0; i < codes->value_count(); ++i) {
    const auto wire = static_cast<v1::FrameErrorCode>(codes->value(i)->number());
    if (wire == v1::FRAME_ERROR_UNSPECIFIED) continue;
    const ErrorCode sdk = detail::FrameErrorFromWire(wire);
    EXPECT_NE(sdk, ErrorCode::kOk) << codes->value(i)->name();
    EXPECT_TRUE(seen.insert(sdk).second) << codes->value(i)->name() << " shares " << ErrorCodeName(sdk);
    EXPECT_EQ(ToFrameErrorCode(sdk), wire) << codes->value(i)->name() << " -> " << ErrorCodeName(sdk);
  }
  // No server sends these; an SDK that meets one still reports a failed frame.
  EXPECT_EQ(detail::FrameErrorFromWire(v1::FRAME_ERROR_UNSPECIFIED), ErrorCode::kInternal);
  EXPECT_EQ(detail::FrameErrorFromWire(static_cast<v1::FrameErrorCode>(999)), ErrorCode::kInternal);
}

TEST(FrameErrorMappingTest, EveryThresholdChangeReasonHasItsOwnSdkReason) {
  const google::protobuf::EnumDescriptor* reasons = v1::ThresholdChangeReason_descriptor();
  std::set<std::string> names;
  for (int i = 0; i < reasons->value_count(); ++i) {
    const auto wire = static_cast<v1::ThresholdChangeReason>(reasons->value(i)->number());
    const ThresholdChangeReason sdk = detail::ThresholdChangeReasonFromWire(wire);
    EXPECT_EQ(static_cast<int>(sdk), static_cast<int>(wire)) << reasons->value(i)->name();
    EXPECT_TRUE(names.insert(ThresholdChangeReasonName(sdk)).second) << reasons->value(i)->name();
  }
  EXPECT_STREQ(ThresholdChangeReasonName(ThresholdChangeReason::kSessionStart), "session_start");
}

}  // namespace
}  // namespace pointcull::service
