// Network faults against a real server, each beside a bystander robot whose session must not
// notice: a robot that stops reading its answers, a robot whose TCP connection is reset in the
// middle of a frame, and a half-open connection (the robot vanished without a FIN) that only the
// server's keepalive can find. (A server restart under load: SessionTest.AServerRestartIs...
// and ScaleTest, which kills and drains replicas under 30 sessions.)
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"
#include "support/tcp_proxy.h"
#include "support/test_server.h"
#include "sim/synthetic_scene.h"

namespace pointcull::testing {
namespace {

using Clock = std::chrono::steady_clock;

std::vector<std::uint8_t> Frame(int index, Codec codec, double density = 3000) {
  sim::SyntheticSceneOptions options;
  options.points_per_m2 = density;
  auto payload = EncodePayload(sim::MakeSyntheticTabletop(index, options), EncodeOptions{.codec = codec});
  EXPECT_TRUE(payload.ok());
  return payload.ok() ? *payload : std::vector<std::uint8_t>{};
}

service::ServerConfig FaultConfig() {
  service::ServerConfig c = TestServer::DefaultConfig();
  c.max_sessions_per_robot = 1;  // a session that is not released blocks its robot's next one
  c.keepalive_time_seconds = 1;
  c.keepalive_timeout_seconds = 1;
  return c;
}

// A well-behaved robot on its own connection: `frames` frames at 20 per second, each answered
// before the next; records the slowest answer.
class Bystander {
 public:
  Bystander(const std::string& address, int frames) : frames_(frames) {
    grpc::ChannelArguments args;
    args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
    stub_ = v1::ClassifierService::NewStub(grpc::CreateCustomChannel(address, grpc::InsecureChannelCredentials(), args));
    thread_ = std::thread([this] { Run(); });
  }
  ~Bystander() { Join(); }
  void Join() {
    if (thread_.joinable()) thread_.join();
  }
  int answered() const { return answered_; }
  int errors() const { return errors_; }
  double slowest_ms() const { return slowest_ms_; }

 private:
  void Run() {
    TestStream stream(*stub_);
    if (!stream.Start("bystander")) return;
    const auto payload = Frame(1, Codec::kVoxel);
    for (int k = 1; k <= frames_; ++k) {
      const auto sent = Clock::now();
      if (!stream.SendFrame(static_cast<std::uint64_t>(k), Codec::kVoxel, payload,
                            static_cast<std::uint32_t>(ParsePayloadHeader(payload, DecodeLimits{})->point_count))) {
        break;
      }
      v1::FrameResult r;
      if (!stream.ReadResult(&r)) break;
      ++answered_;
      if (r.has_error()) ++errors_;
      slowest_ms_ = std::max(slowest_ms_, std::chrono::duration<double, std::milli>(Clock::now() - sent).count());
      std::this_thread::sleep_until(sent + std::chrono::milliseconds(50));
    }
    stream.Finish();
  }
  int frames_;
  std::unique_ptr<v1::ClassifierService::Stub> stub_;
  std::thread thread_;
  std::atomic<int> answered_{0}, errors_{0};
  double slowest_ms_ = 0;
};

void ExpectUntouched(Bystander& b, int frames) {
  b.Join();
  EXPECT_EQ(b.answered(), frames) << "every bystander frame answered";
  EXPECT_EQ(b.errors(), 0);
  EXPECT_LT(b.slowest_ms(), 1000.0) << "no bystander frame waited on the fault";
}

// A robot whose connection runs through `proxy` (no keepalive pings of its own), session started.
struct ProxiedRobot {
  ProxiedRobot(const TcpProxy& proxy, const std::string& robot_id)
      : stub(v1::ClassifierService::NewStub(grpc::CreateChannel(proxy.address(), grpc::InsecureChannelCredentials()))),
        stream(stub->Stream(&context)) {
    v1::StreamRequest start;
    start.mutable_start()->set_robot_id(robot_id);
    v1::StreamResponse accepted;
    started = stream->Write(start) && stream->Read(&accepted) && accepted.has_accepted();
  }
  std::unique_ptr<v1::ClassifierService::Stub> stub;
  grpc::ClientContext context;
  std::unique_ptr<grpc::ClientReaderWriter<v1::StreamRequest, v1::StreamResponse>> stream;
  bool started = false;
};

TEST(FaultTest, ARobotThatStopsReadingIsThrottledAndHurtsNoOne) {
  TestServer server(FaultConfig());
  auto stub = server.NewStub();
  Bystander bystander(server.address(), 40);

  // The staller sends frames as fast as it can and never reads an answer. Its receive window
  // stays at HTTP/2's 64 kB (no BDP growth), so its unread answers fill it within a second.
  grpc::ChannelArguments args;
  args.SetInt(GRPC_ARG_HTTP2_BDP_PROBE, 0);
  args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
  auto staller_stub =
      v1::ClassifierService::NewStub(grpc::CreateCustomChannel(server.address(), grpc::InsecureChannelCredentials(), args));
  grpc::ClientContext context;
  auto stream = staller_stub->Stream(&context);
  v1::StreamRequest start;
  start.mutable_start()->set_robot_id("staller");
  ASSERT_TRUE(stream->Write(start));
  const auto payload = Frame(2, Codec::kRaw, 20000);
  std::atomic<int> written{0};
  std::thread writer([&] {
    v1::StreamRequest request =
        FrameRequest(1, Codec::kRaw, payload, ParsePayloadHeader(payload, DecodeLimits{})->point_count);
    v1::Frame* f = request.mutable_frame();
    for (std::uint64_t seq = 1; seq <= 100000; ++seq) {
      f->set_sequence(seq);
      if (!stream->Write(request)) return;
      ++written;
    }
  });
  ExpectUntouched(bystander, 40);
  // Backpressure reached the staller: the server stopped reading once its answers backed up, so
  // the staller's writes all but stopped (what still trickles is gRPC's transport buffering,
  // bounded by its flow-control windows) instead of the server reading and answering into memory
  // all it sends (without the bound: ~3,000 frames a second here).
  const int after_bystander = written.load();
  std::this_thread::sleep_for(std::chrono::seconds(1));
  const int trickle = written.load() - after_bystander;
  EXPECT_GT(after_bystander, 0);
  EXPECT_LT(trickle, 100) << after_bystander << " frames written, then " << trickle << " in a second";
  context.TryCancel();
  writer.join();
  EXPECT_TRUE(AdmittedWithin(*stub, "staller", std::chrono::seconds(5)));
}

TEST(FaultTest, AConnectionResetInTheMiddleOfAFrameEndsOnlyThatSession) {
  TestServer server(FaultConfig());
  auto stub = server.NewStub();
  TcpProxy proxy(server.server().port());
  Bystander bystander(server.address(), 40);

  ProxiedRobot robot(proxy, "cut-robot");
  ASSERT_TRUE(robot.started);
  // A 6 MB frame, of which the server gets 1 MB before the reset.
  const auto payload = Frame(3, Codec::kRaw, 400000);
  ASSERT_GT(payload.size(), 4U << 20);
  proxy.CutAfterUpstreamBytes(1 << 20);
  v1::StreamRequest request;
  request.mutable_frame()->set_sequence(1);
  request.mutable_frame()->set_codec(v1::CODEC_RAW);
  request.mutable_frame()->set_payload(std::string(payload.begin(), payload.end()));
  robot.stream->Write(request);
  EXPECT_FALSE(robot.stream->Finish().ok());
  ExpectUntouched(bystander, 40);
  EXPECT_TRUE(AdmittedWithin(*stub, "cut-robot", std::chrono::seconds(5)));
}

TEST(FaultTest, AHalfOpenConnectionIsFoundByKeepaliveAndItsSessionReleased) {
  TestServer server(FaultConfig());
  auto stub = server.NewStub();
  TcpProxy proxy(server.server().port());
  // The vanished robot does not ping: only the server's keepalive can notice.
  ProxiedRobot robot(proxy, "vanished");
  ASSERT_TRUE(robot.started);
  proxy.Blackhole();
  // While the dead session holds the robot's only slot, the robot is refused...
  {
    TestStream again(*stub);
    EXPECT_FALSE(again.Start("vanished"));
    EXPECT_EQ(again.Finish().error_code(), grpc::StatusCode::RESOURCE_EXHAUSTED);
  }
  Bystander bystander(server.address(), 60);
  // ...until keepalive (1 s without traffic, 1 s for the ping's answer) drops the connection.
  const auto cut_at = Clock::now();
  EXPECT_TRUE(AdmittedWithin(*stub, "vanished", std::chrono::seconds(10)));
  const double freed_after_s = std::chrono::duration<double>(Clock::now() - cut_at).count();
  EXPECT_LT(freed_after_s, 8.0);
  ExpectUntouched(bystander, 60);
  robot.context.TryCancel();
}

}  // namespace
}  // namespace pointcull::testing
