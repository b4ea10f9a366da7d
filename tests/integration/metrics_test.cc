// The server's Prometheus metrics count what a session really did, and /metrics serves them.
#include <gtest/gtest.h>
#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

#include <chrono>
#include <cmath>
#include <optional>
#include <sstream>
#include <thread>

#include "grpc/robot_auth.h"
#include "pointcull/version.h"
#include "metrics/metrics_endpoint.h"
#include "metrics/server_metrics.h"
#include "support/http_client.h"
#include "support/test_server.h"
#include "sim/synthetic_scene.h"

namespace pointcull::testing {
namespace {

std::string Scrape(prometheus::Registry& registry) {
  std::ostringstream out;
  prometheus::TextSerializer().Serialize(out, registry.Collect());
  return out.str();
}

// The value of the sample whose line starts with `series` (name plus labels), or -1.
double Sample(const std::string& text, const std::string& series) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

TEST(MetricsTest, CountersHistogramsAndGaugesFollowASession) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  TestServer server(TestServer::DefaultConfig(), &metrics);
  auto stub = server.NewStub();
  double payload_bytes = 0;
  {
    TestStream stream(*stub);
    ASSERT_TRUE(stream.Start("robot-metrics"));
    sim::SyntheticSceneOptions scene;
    scene.points_per_m2 = 4000;
    for (std::uint64_t k = 1; k <= 4; ++k) {
      const PointCloud cloud = sim::MakeSyntheticTabletop(static_cast<int>(k), scene);
      auto payload = *EncodePayload(cloud, EncodeOptions{});
      if (k == 4) payload[payload.size() / 2] ^= 0x10;  // one corrupt frame
      payload_bytes += static_cast<double>(payload.size());
      v1::StreamRequest request = FrameRequest(k, Codec::kVoxel, payload, static_cast<std::uint32_t>(cloud.size()));
      v1::Frame* f = request.mutable_frame();
      f->set_culled_frames_since_last(2);
      f->set_culled_raw_bytes_since_last(1000);
      f->set_raw_bytes(500);
      ASSERT_TRUE(stream.Write(request));
      v1::FrameResult result;
      ASSERT_TRUE(stream.ReadResult(&result));
    }
    EXPECT_TRUE(stream.Finish().ok());
  }
  // OnDone runs just after the client sees the end of the stream.
  std::string text;
  for (int i = 0; i < 100; ++i) {
    text = Scrape(*registry);
    if (Sample(text, "pointcull_sessions_ended_total{code=\"OK\"}") == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(Sample(text, "pointcull_sessions_started_total{resumed=\"false\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_sessions_ended_total{code=\"OK\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_sessions_active"), 0);
  EXPECT_EQ(Sample(text, "pointcull_frames_received_total{codec=\"voxel\"}"), 4);
  EXPECT_EQ(Sample(text, "pointcull_frames_decoded_total"), 3);
  EXPECT_EQ(Sample(text, "pointcull_frames_rejected_total{code=\"corrupt\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_frames_in_flight"), 0);
  EXPECT_EQ(Sample(text, "pointcull_payload_bytes_total"), payload_bytes);
  EXPECT_EQ(Sample(text, "pointcull_client_culled_frames_total"), 8);
  EXPECT_EQ(Sample(text, "pointcull_client_culled_raw_bytes_total"), 4000);
  EXPECT_EQ(Sample(text, "pointcull_client_sent_raw_bytes_total"), 2000);
  for (const char* stage : {"decode", "segment", "normals", "describe", "classify", "track"}) {
    EXPECT_EQ(Sample(text, std::string("pointcull_stage_seconds_count{stage=\"") + stage + "\"}"), 3) << stage;
  }
  EXPECT_EQ(Sample(text, "pointcull_queue_wait_seconds_count"), 4);
  EXPECT_EQ(Sample(text, "pointcull_session_threshold_nats_count"), 3);
  EXPECT_EQ(Sample(text, "pointcull_model_info{model_id=\"default-sim6\",version=\"3 (pointcull-train --sim 36 --scenes 12 --seed 1)\"}"), 1);
}

// Sessions end by gRPC code, refused streams included: a wave of UNAUTHENTICATED robots (a token
// rotated badly) or of misuse is visible.
TEST(MetricsTest, StreamsEndedAreCountedByTheirGrpcCodeRefusedOnesToo) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  service::ServerConfig config = TestServer::DefaultConfig();
  config.auth_tokens_inline = service::RobotAuthenticator::TokenFileLine("robot-good", "secret");
  config.session_key = "00112233445566778899aabbccddeeff";
  TestServer server(config, &metrics);
  auto stub = server.NewStub();
  for (int i = 0; i < 3; ++i) {
    TestStream wrong(*stub, "not-the-token");
    EXPECT_FALSE(wrong.Start("robot-good"));
    EXPECT_EQ(wrong.Finish().error_code(), grpc::StatusCode::UNAUTHENTICATED);
  }
  {
    TestStream misuse(*stub, "secret");
    ASSERT_TRUE(misuse.Start("robot-good"));
    ASSERT_TRUE(misuse.Write(v1::StreamRequest{}));  // neither start nor frame
    EXPECT_EQ(misuse.Finish().error_code(), grpc::StatusCode::INVALID_ARGUMENT);
  }
  std::string text;
  for (int i = 0; i < 100; ++i) {
    text = Scrape(*registry);
    if (Sample(text, "pointcull_sessions_ended_total{code=\"UNAUTHENTICATED\"}") == 3 &&
        Sample(text, "pointcull_sessions_ended_total{code=\"INVALID_ARGUMENT\"}") == 1) {
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(Sample(text, "pointcull_sessions_ended_total{code=\"UNAUTHENTICATED\"}"), 3);
  EXPECT_EQ(Sample(text, "pointcull_sessions_ended_total{code=\"INVALID_ARGUMENT\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_sessions_ended_total{code=\"OK\"}"), 0);
  // Only the accepted one was ever active.
  EXPECT_EQ(Sample(text, "pointcull_sessions_active"), 0);
  EXPECT_EQ(Sample(text, "pointcull_sessions_started_total{resumed=\"false\"}"), 1);
}

// A Draco frame that runs past its (here absurd, 1 ms) deadline ends its helper: operators see
// hostile or broken payloads at work as helpers ended by reason, beside the frames rejected.
TEST(MetricsTest, DecoderHelpersEndedByAPayloadAreCountedByReason) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  service::ServerConfig config = TestServer::DefaultConfig();
  config.draco_timeout_ms = 1;
  TestServer server(config, &metrics);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-helper-metrics"));
  sim::SyntheticSceneOptions scene;
  scene.points_per_m2 = 200000;  // a frame Draco needs well over 1 ms for
  const PointCloud cloud = sim::MakeSyntheticTabletop(1, scene);
  EncodeOptions options;
  options.codec = Codec::kDraco;
  ASSERT_TRUE(stream.SendFrame(1, Codec::kDraco, *EncodePayload(cloud, options), static_cast<std::uint32_t>(cloud.size())));
  v1::FrameResult result;
  ASSERT_TRUE(stream.ReadResult(&result));
  ASSERT_TRUE(result.has_error()) << cloud.size() << " points decoded within 1 ms";
  EXPECT_NE(result.error().message().find("did not finish within 1 ms"), std::string::npos) << result.error().message();
  EXPECT_TRUE(stream.Finish().ok());
  const std::string text = Scrape(*registry);
  EXPECT_GE(Sample(text, "pointcull_decoder_helpers_started_total"), 1);
  EXPECT_EQ(Sample(text, "pointcull_decoder_helpers_ended_total{reason=\"deadline\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_decoder_helpers_ended_total{reason=\"crashed\"}"), 0);
  EXPECT_EQ(Sample(text, "pointcull_decoder_helpers_ended_total{reason=\"protocol\"}"), 0);
  EXPECT_EQ(Sample(text, "pointcull_frames_rejected_total{code=\"corrupt\"}"), 1);
}

// The robot's report in each frame and start: capture time (latency to the result, or clock skew),
// scene entropy, forced frames, SDK version.
TEST(MetricsTest, CaptureLatencySkewEntropyForcedFramesAndSdkVersionsAreExported) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  TestServer server(TestServer::DefaultConfig(), &metrics);
  auto stub = server.NewStub();
  const double now_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  struct Sent {
    std::optional<double> capture_age_s;  // unset: no capture time
    double entropy;
    bool forced;
  };
  // 0.25 s ago: latency; 2 h ago and 10 min ahead: skew; none: not measured.
  const std::vector<Sent> frames = {{0.25, 7.5, false}, {7200.0, 8.25, true}, {-600.0, 0.0, false}, {std::nullopt, 6.1, false}};
  {
    TestStream stream(*stub);
    v1::StreamRequest start;
    start.mutable_start()->set_robot_id("robot-report");
    start.mutable_start()->set_sdk_version("0.1.7-rc2");
    ASSERT_TRUE(stream.Write(start));
    sim::SyntheticSceneOptions scene;
    scene.points_per_m2 = 4000;
    const PointCloud cloud = sim::MakeSyntheticTabletop(1, scene);
    const auto payload = *EncodePayload(cloud, EncodeOptions{});
    for (std::size_t k = 0; k < frames.size(); ++k) {
      v1::StreamRequest request =
          FrameRequest(k + 1, Codec::kVoxel, payload, static_cast<std::uint32_t>(cloud.size()));
      v1::Frame* f = request.mutable_frame();
      f->set_scene_entropy(frames[k].entropy);
      f->set_forced(frames[k].forced);
      if (frames[k].capture_age_s) {
        const double at = now_s - *frames[k].capture_age_s;
        f->mutable_capture_time()->set_seconds(static_cast<std::int64_t>(std::floor(at)));
        f->mutable_capture_time()->set_nanos(static_cast<std::int32_t>((at - std::floor(at)) * 1e9));
      }
      ASSERT_TRUE(stream.Write(request));
      v1::FrameResult result;
      ASSERT_TRUE(stream.ReadResult(&result));
      ASSERT_FALSE(result.has_error()) << result.error().message();
    }
    EXPECT_TRUE(stream.Finish().ok());
  }
  std::string text;
  for (int i = 0; i < 100; ++i) {  // every result written: OnDone has run
    text = Scrape(*registry);
    if (Sample(text, "pointcull_sessions_ended_total{code=\"OK\"}") == 1) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_EQ(Sample(text, "pointcull_capture_to_result_seconds_count"), 1);
  const double latency = Sample(text, "pointcull_capture_to_result_seconds_sum");
  EXPECT_GE(latency, 0.25);
  EXPECT_LT(latency, 30.0);
  EXPECT_EQ(Sample(text, "pointcull_capture_to_result_seconds_bucket{le=\"0.2\"}"), 0);
  EXPECT_EQ(Sample(text, "pointcull_capture_to_result_seconds_bucket{le=\"+Inf\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_capture_time_skewed_total"), 2);
  EXPECT_EQ(Sample(text, "pointcull_frame_scene_entropy_nats_count"), 3) << "0 is not observed";
  EXPECT_DOUBLE_EQ(Sample(text, "pointcull_frame_scene_entropy_nats_sum"), 7.5 + 8.25 + 6.1);
  EXPECT_EQ(Sample(text, "pointcull_frame_scene_entropy_nats_bucket{le=\"8\"}"), 2);
  EXPECT_EQ(Sample(text, "pointcull_frames_forced_total"), 1);
  EXPECT_EQ(Sample(text, "pointcull_sdk_sessions_total{sdk_version=\"0.1\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_sdk_sessions_total{sdk_version=\"unknown\"}"), 0);
}

TEST(MetricsTest, SdkVersionsAreCountedByMajorMinorAndTheLabelStaysBounded) {
  EXPECT_EQ(service::SdkVersionLabel("0.1.0"), "0.1");
  EXPECT_EQ(service::SdkVersionLabel("12.345.6-rc1"), "12.345");
  EXPECT_EQ(service::SdkVersionLabel("1.2"), "1.2");
  EXPECT_EQ(service::SdkVersionLabel("01.02+build7"), "1.2");
  EXPECT_EQ(service::SdkVersionLabel(""), "unknown");
  for (const char* odd : {"v1.2", "1", "1.", ".2", "1.2x", "1234.1", "1.2345", "1,2", "latest", "1.2\n"}) {
    EXPECT_EQ(service::SdkVersionLabel(odd), "other") << odd;
  }
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  for (int minor = 0; minor < 40; ++minor) metrics.SessionStarted(false, "2." + std::to_string(minor) + ".0");
  metrics.SessionStarted(false, "garbage");
  metrics.SessionStarted(false, "");
  const std::string text = Scrape(*registry);
  std::size_t labels = 0;
  double counted = 0;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("pointcull_sdk_sessions_total{", 0) != 0) continue;
    ++labels;
    counted += std::stod(line.substr(line.rfind(' ') + 1));
  }
  EXPECT_LE(labels, 16U + 2U) << "16 versions, unknown, other";
  EXPECT_EQ(counted, 42) << "every session is counted under some label";
  EXPECT_EQ(Sample(text, "pointcull_sdk_sessions_total{sdk_version=\"2.0\"}"), 1);
  EXPECT_EQ(Sample(text, "pointcull_sdk_sessions_total{sdk_version=\"unknown\"}"), 1);
  // This server's own version takes one of the 16 places from the start: 15 of the 40 have theirs.
  EXPECT_EQ(Sample(text, "pointcull_sdk_sessions_total{sdk_version=\"other\"}"), 40 - 15 + 1);
}

TEST(MetricsTest, TheEndpointServesTheRegistryOverHttp) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  metrics.SetModel("m", "v");
  const int port = FreeLoopbackPort();
  auto endpoint = service::MetricsEndpoint::Start("127.0.0.1:" + std::to_string(port), registry);
  ASSERT_TRUE(endpoint.ok()) << endpoint.status().ToString();
  const HttpResponse response = HttpGet(port, "/metrics");
  EXPECT_EQ(response.status, 200) << response.body.substr(0, 200);
  const std::string& body = response.body;
  EXPECT_NE(body.find(std::string("pointcull_build_info{version=\"") + POINTCULL_VERSION_STRING + "\"} 1"),
            std::string::npos);
  EXPECT_NE(body.find("pointcull_model_info{model_id=\"m\",version=\"v\"} 1"), std::string::npos);
  EXPECT_NE(body.find("# TYPE pointcull_stage_seconds histogram"), std::string::npos);
}

}  // namespace
}  // namespace pointcull::testing
