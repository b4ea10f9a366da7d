// The v1 stream against a real GrpcServer on 127.0.0.1:0 through a real TCP channel.
#include <gtest/gtest.h>

#include <functional>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <set>

#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "pointcull/frame_stamp.h"
#include "decode/decoder_launcher.h"
#include "pointcull/codec.h"
#include "pointcull/payload_header.h"
#include "pointcull/pcd_io.h"
#include "support/test_data.h"
#include "support/test_server.h"
#include "sim/synthetic_scene.h"

namespace pointcull::testing {
namespace {

PointCloud SmallCloud(int index = 0) {
  sim::SyntheticSceneOptions options;
  options.points_per_m2 = 3000;
  return sim::MakeSyntheticTabletop(index, options);
}

std::vector<std::uint8_t> Encode(const PointCloud& cloud, Codec codec) {
  auto payload = EncodePayload(cloud, EncodeOptions{.codec = codec});
  EXPECT_TRUE(payload.ok()) << payload.status().ToString();
  return payload.ok() ? *payload : std::vector<std::uint8_t>{};
}

void Reseal(std::vector<std::uint8_t>& payload) {
  auto header = ParsePayloadHeader(payload, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  header->body_crc32 = Crc32({payload.data() + kPayloadHeaderBytes, header->body_bytes});
  WritePayloadHeader(*header, payload);
}

class StreamServiceTest : public ::testing::Test {
 protected:
  TestServer server_;
  std::unique_ptr<v1::ClassifierService::Stub> stub_ = server_.NewStub();
};

TEST_F(StreamServiceTest, SessionIsAcceptedWithLimitsPolicyAndAnInitialThresholdUpdate) {
  TestStream stream(*stub_);
  v1::StreamRequest start;
  start.mutable_start()->set_robot_id("robot-1");
  start.mutable_start()->set_entropy_threshold(0.5);
  ASSERT_TRUE(stream.Write(start));
  v1::StreamResponse response;
  ASSERT_TRUE(stream.Read(&response));
  ASSERT_TRUE(response.has_accepted());
  const v1::SessionAccepted accepted = response.accepted();  // a copy: `response` is read into again
  EXPECT_EQ(accepted.session_id().size(), 32U);
  EXPECT_EQ(accepted.replica_id(), "test-replica");
  EXPECT_GT(accepted.limits().max_message_bytes(), 0U);
  EXPECT_GT(accepted.threshold_policy().delta(), 0.0);
  ASSERT_TRUE(stream.Read(&response));
  ASSERT_TRUE(response.has_threshold_update());
  EXPECT_EQ(response.threshold_update().reason(), v1::THRESHOLD_CHANGE_REASON_SESSION_START);
  EXPECT_DOUBLE_EQ(response.threshold_update().previous_threshold(), 0.5);
  EXPECT_DOUBLE_EQ(response.threshold_update().threshold(), accepted.entropy_threshold());
  EXPECT_TRUE(stream.Finish().ok());
}

TEST_F(StreamServiceTest, RealFramesAreDecodedAndAnsweredInOrder) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-real"));
  std::uint64_t sequence = 0;
  for (const std::string& file : RealFrameFiles()) {
    POINTCULL_NEED_DATA(file);
    auto cloud = LoadPcd(DataPath(file));
    ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
    const PointCloud finite = RemoveNonFinite(*cloud);
    for (Codec codec : {Codec::kVoxel, Codec::kDraco, Codec::kRaw, Codec::kPclOctree}) {
      ++sequence;
      ASSERT_TRUE(stream.SendFrame(sequence, codec, Encode(finite, codec),
                                   static_cast<std::uint32_t>(finite.size())));
      v1::FrameResult result;
      ASSERT_TRUE(stream.ReadResult(&result));
      EXPECT_EQ(result.sequence(), sequence);
      EXPECT_FALSE(result.has_error()) << file << " " << CodecName(codec) << ": "
                                       << result.error().message();
      EXPECT_EQ(result.decoded_point_count(), finite.size()) << file;
      EXPECT_GT(result.timings().decode_us(), 0U);
      EXPECT_GE(result.timings().total_us(), result.timings().decode_us());
    }
  }
  EXPECT_TRUE(stream.Finish().ok());
}

// Organized frames as the sensor made them, NaN pixels and all, sent as RAW with the payload
// header's invalid-points flag (what a client that skips the SDK's filter sends): answered, and
// the server counts only the valid points it decoded.
TEST_F(StreamServiceTest, OrganizedRealFramesWithNaNPixelsAreAnswered) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-organized"));
  std::uint64_t sequence = 0;
  for (const std::string& file : RealFrameFiles()) {
    POINTCULL_NEED_DATA(file);
    auto cloud = LoadPcd(DataPath(file));
    ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
    const std::size_t finite = RemoveNonFinite(*cloud).size();
    if (!cloud->IsOrganized() || finite == cloud->size()) continue;  // no pixels to keep in place
    ++sequence;
    ASSERT_TRUE(stream.SendFrame(sequence, Codec::kRaw, Encode(*cloud, Codec::kRaw),
                                 static_cast<std::uint32_t>(cloud->size())));
    v1::FrameResult result;
    ASSERT_TRUE(stream.ReadResult(&result));
    EXPECT_EQ(result.sequence(), sequence);
    EXPECT_FALSE(result.has_error()) << file << ": " << result.error().message();
    EXPECT_EQ(result.decoded_point_count(), finite) << file;
    // A room sent whole is analysed within the unfiltered voxel budget, nearest first, and says so;
    // a tabletop's objects (the table removed) fit it whole.
    if (file.find("office1") != std::string::npos) {
      EXPECT_GT(result.analysed_depth_m(), 1.0F) << file;
    } else if (file.find("milk_cartoon") != std::string::npos) {
      EXPECT_EQ(result.analysed_depth_m(), 0.0F) << file;
      EXPECT_GT(result.objects_size(), 0) << file;
    }
  }
  EXPECT_GE(sequence, 3U) << "the real VGA frames (organized, with NaN pixels) were not all found";
  EXPECT_TRUE(stream.Finish().ok());
}

// The in-process server's decoder helpers: the decoder launcher's children (the test binary
// starts one), or this process's own if it is not running. Each thread lists the children it forked.
std::set<int> ChildProcesses() {
  std::vector<std::string> dirs;
  for (pid_t launcher : sandbox::LauncherPids()) dirs.push_back("/proc/" + std::to_string(launcher) + "/task");
  if (dirs.empty()) dirs.push_back("/proc/self/task");
  std::set<int> children;
  for (const std::string& tasks : dirs) {
    for (const auto& task : std::filesystem::directory_iterator(tasks)) {
      std::ifstream in(task.path() / "children");
      for (int pid = 0; in >> pid;) children.insert(pid);
    }
  }
  return children;
}

// Draco frames decode in helper processes bound to their stream: two streams, two helpers, each
// reused for its stream's frames; when a stream ends its helper ends too.
TEST_F(StreamServiceTest, EachStreamHasItsOwnDecoderHelperWhichEndsWithIt) {
  const std::set<int> before = ChildProcesses();
  TestStream first(*stub_), second(*stub_);
  ASSERT_TRUE(first.Start("robot-helper-1"));
  ASSERT_TRUE(second.Start("robot-helper-2"));
  const PointCloud cloud = SmallCloud(3);
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kDraco);
  std::set<int> during;
  for (std::uint64_t seq = 1; seq <= 5; ++seq) {
    for (TestStream* stream : {&first, &second}) {
      ASSERT_TRUE(stream->SendFrame(seq, Codec::kDraco, payload, static_cast<std::uint32_t>(cloud.size())));
      v1::FrameResult result;
      ASSERT_TRUE(stream->ReadResult(&result));
      EXPECT_FALSE(result.has_error()) << result.error().message();
    }
    std::set<int> now = ChildProcesses();
    for (int pid : before) now.erase(pid);
    if (seq > 1) {
      EXPECT_EQ(now, during) << "the same helpers frame after frame";
    }
    during = now;
  }
  EXPECT_EQ(during.size(), 2U) << "one helper per stream";
  EXPECT_TRUE(first.Finish().ok());
  EXPECT_TRUE(second.Finish().ok());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  std::set<int> left;
  do {
    left = ChildProcesses();
    for (int pid : before) left.erase(pid);
    if (left.empty()) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  } while (std::chrono::steady_clock::now() < deadline);
  EXPECT_TRUE(left.empty()) << left.size() << " helpers outlived their streams";
}

TEST_F(StreamServiceTest, PipelinedFramesAllGetResultsInSequenceOrder) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-pipelined"));
  constexpr int kFrames = 40;
  std::vector<std::uint32_t> sizes;
  for (int i = 1; i <= kFrames; ++i) {
    PointCloud cloud = SmallCloud(i);
    sizes.push_back(static_cast<std::uint32_t>(cloud.size()));
    ASSERT_TRUE(stream.SendFrame(static_cast<std::uint64_t>(i) * 3, Codec::kDraco,
                                 Encode(cloud, Codec::kDraco), sizes.back()));
  }
  for (int i = 1; i <= kFrames; ++i) {
    v1::FrameResult result;
    ASSERT_TRUE(stream.ReadResult(&result)) << i;
    EXPECT_EQ(result.sequence(), static_cast<std::uint64_t>(i) * 3);
    EXPECT_EQ(result.decoded_point_count(), sizes[static_cast<std::size_t>(i) - 1]) << result.error().message();
  }
  EXPECT_TRUE(stream.Finish().ok());
}

// --- protocol misuse ends the stream with a precise status -------------------------------------

struct MisuseCase {
  const char* name;
  std::vector<v1::StreamRequest> (*messages)();
  grpc::StatusCode expected;
  const char* message_part;
};
// Names the case in test listings instead of dumping its bytes.
void PrintTo(const MisuseCase& c, std::ostream* os) { *os << c.name; }


v1::StreamRequest Start(const std::string& robot) {
  v1::StreamRequest r;
  r.mutable_start()->set_robot_id(robot);
  return r;
}

v1::StreamRequest FrameMsg(std::uint64_t seq, int codec) {
  v1::StreamRequest r;
  r.mutable_frame()->set_sequence(seq);
  r.mutable_frame()->set_codec(static_cast<v1::Codec>(codec));
  return r;
}

class ProtocolMisuseTest : public StreamServiceTest,
                           public ::testing::WithParamInterface<MisuseCase> {};

TEST_P(ProtocolMisuseTest, EndsTheStreamWithThePreciseStatus) {
  TestStream stream(*stub_);
  for (const v1::StreamRequest& m : GetParam().messages()) {
    if (!stream.Write(m)) break;
  }
  grpc::Status status = stream.Finish();
  EXPECT_EQ(status.error_code(), GetParam().expected) << status.error_message();
  EXPECT_NE(status.error_message().find(GetParam().message_part), std::string::npos)
      << status.error_message();
}

INSTANTIATE_TEST_SUITE_P(
    Cases, ProtocolMisuseTest,
    ::testing::Values(
        MisuseCase{"FrameBeforeStart", [] { return std::vector{FrameMsg(1, v1::CODEC_RAW)}; },
                   grpc::StatusCode::FAILED_PRECONDITION, "before SessionStart"},
        MisuseCase{"SecondStart", [] { return std::vector{Start("a"), Start("a")}; },
                   grpc::StatusCode::FAILED_PRECONDITION, "twice"},
        MisuseCase{"EmptyMessage", [] { return std::vector{Start("a"), v1::StreamRequest{}}; },
                   grpc::StatusCode::INVALID_ARGUMENT, "neither start nor frame"},
        MisuseCase{"UnknownCodec", [] { return std::vector{Start("a"), FrameMsg(1, 99)}; },
                   grpc::StatusCode::INVALID_ARGUMENT, "unknown codec"},
        MisuseCase{"UnspecifiedCodec",
                   [] { return std::vector{Start("a"), FrameMsg(1, v1::CODEC_UNSPECIFIED)}; },
                   grpc::StatusCode::INVALID_ARGUMENT, "unknown codec"},
        MisuseCase{"SequenceGoesBack",
                   [] {
                     return std::vector{Start("a"), FrameMsg(5, v1::CODEC_RAW),
                                        FrameMsg(5, v1::CODEC_RAW)};
                   },
                   grpc::StatusCode::INVALID_ARGUMENT, "does not increase"},
        MisuseCase{"MissingRobotId", [] { return std::vector{Start("")}; },
                   grpc::StatusCode::INVALID_ARGUMENT, "robot_id"},
        MisuseCase{"MalformedSessionId",
                   [] {
                     auto s = Start("a");
                     s.mutable_start()->set_session_id("xyz");
                     return std::vector{s};
                   },
                   grpc::StatusCode::INVALID_ARGUMENT, "session_id"}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(ProtocolLimitsTest, OversizedMessageIsResourceExhausted) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_message_bytes = 64 * 1024;
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-big"));
  std::vector<std::uint8_t> big(200 * 1024, 7);
  stream.SendFrame(1, Codec::kRaw, big, 100);
  grpc::Status status = stream.Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << status.error_message();
}

// --- a bad frame is a per-frame error; the session goes on -------------------------------------

struct BadFrameCase {
  const char* name;
  // Turns a good RAW/Draco payload into a bad one; may change the declared codec or count.
  void (*spoil)(std::vector<std::uint8_t>& payload, Codec& codec, std::uint32_t& points);
  v1::FrameErrorCode expected;
};
// Names the case in test listings instead of dumping its bytes.
void PrintTo(const BadFrameCase& c, std::ostream* os) { *os << c.name; }


class BadFrameTest : public StreamServiceTest, public ::testing::WithParamInterface<BadFrameCase> {};

TEST_P(BadFrameTest, GetsAFrameErrorAndTheNextGoodFrameStillGetsItsResult) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-bad-frames"));
  const PointCloud cloud = SmallCloud();
  Codec codec = Codec::kRaw;
  std::uint32_t points = static_cast<std::uint32_t>(cloud.size());
  std::vector<std::uint8_t> payload = Encode(cloud, codec);
  GetParam().spoil(payload, codec, points);
  ASSERT_TRUE(stream.SendFrame(1, codec, payload, points));
  v1::FrameResult bad;
  ASSERT_TRUE(stream.ReadResult(&bad));
  EXPECT_EQ(bad.sequence(), 1U);
  ASSERT_TRUE(bad.has_error());
  EXPECT_EQ(bad.error().code(), GetParam().expected)
      << v1::FrameErrorCode_Name(bad.error().code()) << ": " << bad.error().message();
  EXPECT_FALSE(bad.error().message().empty());

  ASSERT_TRUE(stream.SendFrame(2, Codec::kDraco, Encode(cloud, Codec::kDraco),
                               static_cast<std::uint32_t>(cloud.size())));
  v1::FrameResult good;
  ASSERT_TRUE(stream.ReadResult(&good));
  EXPECT_EQ(good.sequence(), 2U);
  EXPECT_FALSE(good.has_error()) << good.error().message();
  EXPECT_EQ(good.decoded_point_count(), cloud.size());
  EXPECT_TRUE(stream.Finish().ok());
}

INSTANTIATE_TEST_SUITE_P(
    Cases, BadFrameTest,
    ::testing::Values(
        BadFrameCase{"FlippedByte", [](auto& p, auto&, auto&) { p[p.size() / 2] ^= 1; },
                     v1::FRAME_ERROR_CORRUPT},
        BadFrameCase{"Truncated", [](auto& p, auto&, auto&) { p.resize(p.size() / 2); },
                     v1::FRAME_ERROR_TRUNCATED},
        BadFrameCase{"TooShortForAHeader", [](auto& p, auto&, auto&) { p.resize(5); },
                     v1::FRAME_ERROR_TRUNCATED},
        BadFrameCase{"BadMagic", [](auto& p, auto&, auto&) { p[1] = 'X'; },
                     v1::FRAME_ERROR_CORRUPT},
        BadFrameCase{"CodecDisagreesWithHeader", [](auto&, Codec& c, auto&) { c = Codec::kDraco; },
                     v1::FRAME_ERROR_CODEC_MISMATCH},
        BadFrameCase{"PclOctreeHeaderOnARawBody",
                     [](auto& p, Codec& c, auto&) {
                       p[5] = static_cast<std::uint8_t>(Codec::kPclOctree);
                       c = Codec::kPclOctree;
                     },
                     v1::FRAME_ERROR_CORRUPT},
        BadFrameCase{"DeclaredCountDisagrees", [](auto&, auto&, std::uint32_t& n) { n += 1; },
                     v1::FRAME_ERROR_POINT_COUNT_MISMATCH},
        BadFrameCase{"NaNPoint",
                     [](auto& p, auto&, auto&) {
                       const float nan = std::numeric_limits<float>::quiet_NaN();
                       std::memcpy(p.data() + kPayloadHeaderBytes + 4, &nan, 4);
                       Reseal(p);
                     },
                     v1::FRAME_ERROR_NON_FINITE_POINT},
        BadFrameCase{"Empty",
                     [](auto& p, auto&, std::uint32_t& n) {
                       p = *EncodePayload(PointCloud{}, EncodeOptions{.codec = Codec::kRaw});
                       n = 0;
                     },
                     v1::FRAME_ERROR_EMPTY},
        BadFrameCase{"DecompressionBomb",
                     [](auto& p, Codec& c, std::uint32_t& n) {
                       // 400k points declared in a few hundred bytes.
                       PointCloud tiny;
                       tiny.points.resize(10);
                       p = *EncodePayload(tiny, EncodeOptions{.codec = Codec::kDraco});
                       c = Codec::kDraco;
                       n = 400000;
                       auto h = ParsePayloadHeader(p, DecodeLimits{});
                       h->point_count = n;
                       WritePayloadHeader(*h, p);
                     },
                     v1::FRAME_ERROR_SIZE_LIMIT}),
    [](const auto& info) { return std::string(info.param.name); });

TEST_F(StreamServiceTest, ASupportPlaneMustHaveAUnitNormalAndAGoodOneIsAccepted) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-support-plane"));
  const PointCloud cloud = SmallCloud();
  const auto points = static_cast<std::uint32_t>(cloud.size());
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kRaw);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::array<float, 4> bad_planes[] = {{0, 0, 2, -1}, {0, 0, 0, 0}, {nan, 0, 1, -1}};
  std::uint64_t sequence = 0;
  for (const auto& plane : bad_planes) {
    ASSERT_TRUE(stream.SendFrame(++sequence, Codec::kRaw, payload, points, plane));
    v1::FrameResult result;
    ASSERT_TRUE(stream.ReadResult(&result));
    ASSERT_TRUE(result.has_error()) << plane[0] << " " << plane[2];
    EXPECT_EQ(result.error().code(), v1::FRAME_ERROR_INVALID_ARGUMENT) << result.error().message();
    EXPECT_NE(result.error().message().find("support_plane"), std::string::npos);
  }
  ASSERT_TRUE(stream.SendFrame(++sequence, Codec::kRaw, payload, points, std::array<float, 4>{0, -0.6F, -0.8F, 1.0F}));
  v1::FrameResult good;
  ASSERT_TRUE(stream.ReadResult(&good));
  EXPECT_FALSE(good.has_error()) << good.error().message();
  EXPECT_EQ(good.decoded_point_count(), cloud.size());
  EXPECT_TRUE(stream.Finish().ok());
}

TEST(FrameLimitsTest, ACodecThisReplicaDoesNotDecodeIsAFrameError) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.codecs = {Codec::kVoxel, Codec::kDraco};
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-raw"));
  const PointCloud cloud = SmallCloud();
  ASSERT_TRUE(stream.SendFrame(1, Codec::kRaw, Encode(cloud, Codec::kRaw),
                               static_cast<std::uint32_t>(cloud.size())));
  v1::FrameResult result;
  ASSERT_TRUE(stream.ReadResult(&result));
  EXPECT_EQ(result.error().code(), v1::FRAME_ERROR_CODEC_MISMATCH) << result.error().message();
  EXPECT_NE(result.error().message().find("not enabled"), std::string::npos);
  EXPECT_TRUE(stream.Finish().ok());
}

TEST(FrameLimitsTest, TooManyPointsIsAFrameError) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_points_per_frame = 100;
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-many"));
  const PointCloud cloud = SmallCloud();
  ASSERT_GT(cloud.size(), 100U);
  ASSERT_TRUE(stream.SendFrame(1, Codec::kDraco, Encode(cloud, Codec::kDraco),
                               static_cast<std::uint32_t>(cloud.size())));
  v1::FrameResult result;
  ASSERT_TRUE(stream.ReadResult(&result));
  EXPECT_EQ(result.error().code(), v1::FRAME_ERROR_TOO_MANY_POINTS) << result.error().message();
  EXPECT_TRUE(stream.Finish().ok());
}

TEST_F(StreamServiceTest, AMisbehavingSessionDoesNotDisturbAnother) {
  TestStream good(*stub_);
  ASSERT_TRUE(good.Start("robot-good"));
  auto other_stub = server_.NewStub();
  {
    TestStream bad(*other_stub);
    ASSERT_TRUE(bad.Start("robot-bad"));
    bad.Write(v1::StreamRequest{});
    EXPECT_EQ(bad.Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  const PointCloud cloud = SmallCloud();
  ASSERT_TRUE(good.SendFrame(1, Codec::kDraco, Encode(cloud, Codec::kDraco),
                             static_cast<std::uint32_t>(cloud.size())));
  v1::FrameResult result;
  ASSERT_TRUE(good.ReadResult(&result));
  EXPECT_FALSE(result.has_error());
  EXPECT_TRUE(good.Finish().ok());
}

TEST_F(StreamServiceTest, ClientCancellingMidStreamLeavesTheServerServing) {
  {
    TestStream stream(*stub_);
    ASSERT_TRUE(stream.Start("robot-cancel"));
    const PointCloud cloud = SmallCloud();
    for (int i = 1; i <= 5; ++i) {
      stream.SendFrame(static_cast<std::uint64_t>(i), Codec::kDraco, Encode(cloud, Codec::kDraco),
                       static_cast<std::uint32_t>(cloud.size()));
    }
    // Destructor cancels with results still in flight.
  }
  TestStream after(*stub_);
  ASSERT_TRUE(after.Start("robot-after"));
  EXPECT_TRUE(after.Finish().ok());
}


// SIGTERM's drain: frames a session holds are answered, then the stream ends with UNAVAILABLE
// telling the robot to reconnect elsewhere; nothing is cut while the grace lasts.
TEST(DrainTest, HeldFramesAreAnsweredThenTheStreamEndsUnavailable) {
  service::ServerConfig config = TestServer::DefaultConfig();
  // Frames are still held when the drain starts: the first takes 1.5 s, and all three were read
  // in the 1 s before it (50 ms, then 400 ms, were too short under ThreadSanitizer with the suite
  // beside it: a frame still in the transport at the drain is, by design, not the replica's to
  // answer).
  config.debug_frame_delay_ms = 1500;
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-drained"));
  const PointCloud cloud = SmallCloud();
  const auto points = static_cast<std::uint32_t>(cloud.size());
  for (std::uint64_t k = 1; k <= 3; ++k) ASSERT_TRUE(stream.SendFrame(k, Codec::kRaw, Encode(cloud, Codec::kRaw), points));
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  std::thread stopper([&] { server.server().Shutdown(std::chrono::seconds(10)); });
  std::vector<std::uint64_t> answered;
  v1::StreamResponse response;
  while (stream.Read(&response)) {
    if (response.has_result()) {
      EXPECT_FALSE(response.result().has_error()) << response.result().error().message();
      answered.push_back(response.result().sequence());
    }
  }
  const grpc::Status status = stream.Finish();
  stopper.join();
  EXPECT_EQ(answered, (std::vector<std::uint64_t>{1, 2, 3}));
  EXPECT_EQ(status.error_code(), grpc::StatusCode::UNAVAILABLE) << status.error_message();
  EXPECT_NE(status.error_message().find("draining"), std::string::npos) << status.error_message();
}


// A stream ended for misuse while good frames are still being processed: every frame accepted
// before the misuse gets its result before the final status (issue 21: 4-11 of 20 arrived). Each
// misuse, many times, with two frames held by a slow worker when the misuse arrives.
TEST(MisuseTest, FramesAcceptedBeforeAMisuseAreAnsweredBeforeTheStatus) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.debug_frame_delay_ms = 15;
  TestServer server(config);
  auto stub = server.NewStub();
  const PointCloud cloud = SmallCloud();
  const auto points = static_cast<std::uint32_t>(cloud.size());
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kRaw);
  struct Misuse {
    const char* name;
    std::function<v1::StreamRequest()> request;
    grpc::StatusCode code;
  };
  const std::vector<Misuse> misuses = {
      {"repeated sequence",
       [&] {
         v1::StreamRequest r;
         r.mutable_frame()->set_sequence(2);
         r.mutable_frame()->set_codec(v1::CODEC_RAW);
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"codec 99",
       [&] {
         v1::StreamRequest r;
         r.mutable_frame()->set_sequence(3);
         r.mutable_frame()->set_codec(static_cast<v1::Codec>(99));
         return r;
       },
       grpc::StatusCode::INVALID_ARGUMENT},
      {"second SessionStart",
       [&] {
         v1::StreamRequest r;
         r.mutable_start()->set_robot_id("robot-misuse");
         return r;
       },
       grpc::StatusCode::FAILED_PRECONDITION},
      {"empty request", [&] { return v1::StreamRequest{}; }, grpc::StatusCode::INVALID_ARGUMENT},
  };
  int streams = 0, complete = 0;
  for (int round = 0; round < 13; ++round) {
    for (const Misuse& m : misuses) {
      if (streams == 50) break;
      ++streams;
      TestStream stream(*stub);
      ASSERT_TRUE(stream.Start("robot-misuse"));
      ASSERT_TRUE(stream.SendFrame(1, Codec::kRaw, payload, points));
      ASSERT_TRUE(stream.SendFrame(2, Codec::kRaw, payload, points));
      ASSERT_TRUE(stream.Write(m.request()));
      std::vector<std::uint64_t> answered;
      v1::StreamResponse response;
      while (stream.Read(&response)) {
        if (response.has_result()) {
          EXPECT_FALSE(response.result().has_error()) << m.name << ": " << response.result().error().message();
          answered.push_back(response.result().sequence());
        }
      }
      const grpc::Status status = stream.Finish();
      EXPECT_EQ(status.error_code(), m.code) << m.name << ": " << status.error_message();
      EXPECT_EQ(answered, (std::vector<std::uint64_t>{1, 2})) << m.name << " (stream " << streams << ")";
      if (answered.size() == 2) ++complete;
    }
  }
  EXPECT_EQ(complete, 50) << "streams whose accepted frames were all answered, of 50";
}

TEST(SessionLimitsTest, ARobotOverItsLimitOrAFullReplicaIsRefusedAndAnEndedSessionFreesItsPlace) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_sessions_per_robot = 1;
  config.max_sessions = 2;
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream a(*stub);
  ASSERT_TRUE(a.Start("robot-a"));
  {
    TestStream again(*stub);
    EXPECT_FALSE(again.Start("robot-a"));
    const grpc::Status s = again.Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    EXPECT_NE(s.error_message().find("robot-a already has 1"), std::string::npos) << s.error_message();
  }
  TestStream b(*stub);
  ASSERT_TRUE(b.Start("robot-b"));
  {
    TestStream c(*stub);
    EXPECT_FALSE(c.Start("robot-c"));
    const grpc::Status s = c.Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED) << s.error_message();
    EXPECT_NE(s.error_message().find("maximum of 2 sessions"), std::string::npos) << s.error_message();
  }
  // The refused streams did not take a place, and an ended session gives its place back.
  EXPECT_TRUE(a.Finish().ok());
  EXPECT_TRUE(AdmittedWithin(*stub, "robot-c", std::chrono::seconds(2)));
  EXPECT_TRUE(b.Finish().ok());
}


// A session over its frame rate gets per-frame errors, in order, for the frames over the limit;
// the session goes on and, once the rate is respected again, frames are processed.
TEST(FrameRateLimitTest, FramesOverTheSessionsRateAreAnsweredRateLimitedInOrder) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_frames_per_second = 5;
  // All twelve are read as they arrive, so the limit is decided on their arrival times; with the
  // default 8 held frames, reading waited for the first frames' processing, and under TSan that
  // took long enough for the bucket to refill up to frame 10.
  config.max_in_flight_frames = 16;
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-flooding"));
  const PointCloud cloud = SmallCloud();
  const auto points = static_cast<std::uint32_t>(cloud.size());
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kRaw);
  for (std::uint64_t k = 1; k <= 12; ++k) ASSERT_TRUE(stream.SendFrame(k, Codec::kRaw, payload, points));
  int ok = 0, limited = 0;
  for (std::uint64_t k = 1; k <= 12; ++k) {
    v1::FrameResult r;
    ASSERT_TRUE(stream.ReadResult(&r));
    EXPECT_EQ(r.sequence(), k) << "results stay in frame order";
    if (!r.has_error()) {
      ++ok;
      EXPECT_LE(k, 6U) << "a burst of 5 (plus what refilled meanwhile) is processed, then the limit holds";
    } else {
      EXPECT_EQ(r.error().code(), v1::FRAME_ERROR_RATE_LIMITED) << r.error().message();
      EXPECT_NE(r.error().message().find("frames/s"), std::string::npos);
      ++limited;
    }
  }
  EXPECT_GE(ok, 5);
  EXPECT_GE(limited, 6);
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  ASSERT_TRUE(stream.SendFrame(13, Codec::kRaw, payload, points));
  v1::FrameResult after;
  ASSERT_TRUE(stream.ReadResult(&after));
  EXPECT_FALSE(after.has_error()) << after.error().message();
  EXPECT_TRUE(stream.Finish().ok());
}

// A flat patch, one point at the centre of each `spacing` voxel: a wall as a robot filtering at
// that edge sends it.
PointCloud GridPatch(float spacing, int n) {
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      cloud.points.push_back(PointXYZRGB{(static_cast<float>(i) + 0.5F) * spacing,
                                         (static_cast<float>(j) + 0.5F) * spacing, 1.5F, 120, 90, 60, 255});
    }
  }
  return cloud;
}

v1::StreamRequest StartAt(const std::string& robot, double voxel_size_m) {
  v1::StreamRequest start;
  start.mutable_start()->set_robot_id(robot);
  start.mutable_start()->mutable_culling()->set_voxel_size_m(voxel_size_m);
  return start;
}

// SessionStart.culling.voxel_size_m is how the server analyses the session's frames: the same
// 2-cm frame is one object in a session at 2 cm, and none at the server's default 1 cm (its points
// lie two voxels apart: no neighbours, no cluster). Outside the range the start is refused.
TEST_F(StreamServiceTest, TheSessionsFramesAreAnalysedAtTheRobotsVoxelSize) {
  const PointCloud patch = GridPatch(0.02F, 12);
  const std::vector<std::uint8_t> payload = Encode(patch, Codec::kRaw);
  auto objects_at = [&](double voxel) -> int {
    TestStream stream(*stub_);
    v1::StreamResponse response;
    if (!stream.Write(StartAt("robot-voxel", voxel)) || !stream.Read(&response) || !response.has_accepted()) {
      ADD_FAILURE() << "not accepted at " << voxel << ": " << stream.Finish().error_message();
      return -1;
    }
    EXPECT_TRUE(stream.SendFrame(1, Codec::kRaw, payload, static_cast<std::uint32_t>(patch.size())));
    v1::FrameResult result;
    EXPECT_TRUE(stream.ReadResult(&result));
    EXPECT_FALSE(result.has_error()) << result.error().message();
    EXPECT_TRUE(stream.Finish().ok());
    return result.objects_size();
  };
  EXPECT_EQ(objects_at(0.02), 1) << "the robot's 2-cm voxels";
  EXPECT_EQ(objects_at(0.0), 0) << "unset: the server's 1 cm";
  EXPECT_EQ(objects_at(0.01), 0) << "the SDK's default";

  for (const double bad : {0.002, 0.2, -0.01}) {
    TestStream stream(*stub_);
    ASSERT_TRUE(stream.Write(StartAt("robot-voxel", bad)));
    v1::StreamResponse response;
    EXPECT_FALSE(stream.Read(&response)) << "refused before SessionAccepted";
    const grpc::Status status = stream.Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << bad;
    EXPECT_NE(status.error_message().find("voxel_size_m"), std::string::npos) << status.error_message();
    EXPECT_NE(status.error_message().find("0.005 to 0.05 m"), std::string::npos) << status.error_message();
  }
}

// On resume the robot says which results it has (last_acknowledged_sequence): the new stream takes
// no frame at or below it, so a frame answered on the old stream is never processed twice.
TEST_F(StreamServiceTest, AResumedStreamRefusesFramesAtOrBelowTheLastAcknowledgedSequence) {
  const PointCloud cloud = SmallCloud();
  const auto points = static_cast<std::uint32_t>(cloud.size());
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kVoxel);
  v1::SessionAccepted accepted;
  {
    TestStream first(*stub_);
    ASSERT_TRUE(first.Start("robot-resume", &accepted));
    for (std::uint64_t k = 1; k <= 3; ++k) {
      ASSERT_TRUE(first.SendFrame(k, Codec::kVoxel, payload, points));
      v1::FrameResult result;
      ASSERT_TRUE(first.ReadResult(&result));
      ASSERT_EQ(result.sequence(), k);
    }
    EXPECT_TRUE(first.Finish().ok());
  }
  auto resume = [&](std::uint64_t acknowledged) {
    v1::StreamRequest start;
    start.mutable_start()->set_robot_id("robot-resume");
    start.mutable_start()->set_session_id(accepted.session_id());
    start.mutable_start()->set_last_acknowledged_sequence(acknowledged);
    return start;
  };
  {
    // Frame 3 again: its result was delivered on the first stream.
    TestStream duplicate(*stub_);
    ASSERT_TRUE(duplicate.Write(resume(3)));
    v1::StreamResponse response;
    ASSERT_TRUE(duplicate.Read(&response));
    ASSERT_TRUE(response.has_accepted());
    EXPECT_TRUE(response.accepted().resumed());
    ASSERT_TRUE(duplicate.SendFrame(3, Codec::kVoxel, payload, points));
    v1::FrameResult result;
    EXPECT_FALSE(duplicate.ReadResult(&result)) << "answered frame " << result.sequence() << " again";
    const grpc::Status status = duplicate.Finish();
    EXPECT_EQ(status.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(status.error_message().find("last_acknowledged_sequence 3"), std::string::npos) << status.error_message();
  }
  {
    // Frame 4, the first the robot has no result for, is processed.
    TestStream next(*stub_);
    ASSERT_TRUE(next.Write(resume(3)));
    v1::StreamResponse response;
    ASSERT_TRUE(next.Read(&response));
    ASSERT_TRUE(response.has_accepted());
    ASSERT_TRUE(next.SendFrame(4, Codec::kVoxel, payload, points));
    v1::FrameResult result;
    ASSERT_TRUE(next.ReadResult(&result));
    EXPECT_EQ(result.sequence(), 4U);
    EXPECT_FALSE(result.has_error()) << result.error().message();
    EXPECT_TRUE(next.Finish().ok());
  }
}

// Each result carries its frame's capture time back, as sent; a frame without one gets none.
TEST_F(StreamServiceTest, EachResultEchoesItsFramesCaptureTime) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-capture"));
  const PointCloud cloud = SmallCloud();
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kVoxel);
  v1::StreamRequest request = FrameRequest(1, Codec::kVoxel, payload, static_cast<std::uint32_t>(cloud.size()));
  v1::Frame* f = request.mutable_frame();
  f->mutable_capture_time()->set_seconds(1700000000);
  f->mutable_capture_time()->set_nanos(123456789);
  ASSERT_TRUE(stream.Write(request));
  v1::FrameResult result;
  ASSERT_TRUE(stream.ReadResult(&result));
  ASSERT_TRUE(result.has_capture_time());
  EXPECT_EQ(result.capture_time().seconds(), 1700000000);
  EXPECT_EQ(result.capture_time().nanos(), 123456789);
  // Also when the frame fails: the answer is still that frame's.
  f->set_sequence(2);
  f->set_point_count(f->point_count() + 1);
  ASSERT_TRUE(stream.Write(request));
  ASSERT_TRUE(stream.ReadResult(&result));
  ASSERT_TRUE(result.has_error());
  EXPECT_EQ(result.capture_time().nanos(), 123456789);
  ASSERT_TRUE(stream.SendFrame(3, Codec::kVoxel, payload, static_cast<std::uint32_t>(cloud.size())));
  ASSERT_TRUE(stream.ReadResult(&result));
  EXPECT_FALSE(result.has_capture_time());
  EXPECT_TRUE(stream.Finish().ok());
}

TEST_F(StreamServiceTest, EachResultEchoesItsFramesFrameIdAndAnOverlongOneIsAFrameError) {
  TestStream stream(*stub_);
  ASSERT_TRUE(stream.Start("robot-frame-id"));
  const PointCloud cloud = SmallCloud();
  const std::vector<std::uint8_t> payload = Encode(cloud, Codec::kVoxel);
  v1::StreamRequest request = FrameRequest(1, Codec::kVoxel, payload, static_cast<std::uint32_t>(cloud.size()));
  v1::Frame* f = request.mutable_frame();
  f->set_frame_id("camera_depth_optical_frame");
  ASSERT_TRUE(stream.Write(request));
  v1::FrameResult result;
  ASSERT_TRUE(stream.ReadResult(&result));
  EXPECT_FALSE(result.has_error()) << result.error().message();
  EXPECT_EQ(result.frame_id(), "camera_depth_optical_frame");
  // 257 bytes: refused for this frame alone, and not echoed; the session goes on.
  f->set_sequence(2);
  f->set_frame_id(std::string(kMaxFrameIdBytes + 1, 'x'));
  ASSERT_TRUE(stream.Write(request));
  ASSERT_TRUE(stream.ReadResult(&result));
  ASSERT_TRUE(result.has_error());
  EXPECT_EQ(result.error().code(), v1::FRAME_ERROR_INVALID_ARGUMENT);
  EXPECT_NE(result.error().message().find("frame_id is 257 bytes"), std::string::npos) << result.error().message();
  EXPECT_TRUE(result.frame_id().empty());
  f->set_sequence(3);
  f->set_frame_id(std::string(kMaxFrameIdBytes, 'y'));
  ASSERT_TRUE(stream.Write(request));
  ASSERT_TRUE(stream.ReadResult(&result));
  EXPECT_FALSE(result.has_error()) << result.error().message();
  EXPECT_EQ(result.frame_id().size(), kMaxFrameIdBytes);
  EXPECT_TRUE(stream.Finish().ok());
}

}  // namespace
}  // namespace pointcull::testing
