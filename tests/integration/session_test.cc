// pointcull::Session against a real server on loopback: a whole session, a server restart, a slow
// server, and 50 sessions at once.
#include "pointcull/session.h"

#include <gtest/gtest.h>

#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "support/test_server.h"
#include "sim/simulation.h"
#include "sim/synthetic_scene.h"

namespace pointcull::testing {
namespace {

SessionOptions Options(const std::string& target, const std::string& robot) {
  SessionOptions o;
  o.target = target;
  o.robot_id = robot;
  o.reconnect_initial_backoff = std::chrono::milliseconds(50);
  o.reconnect_max_backoff = std::chrono::milliseconds(400);
  o.connect_timeout = std::chrono::milliseconds(2000);
  return o;
}

// Every encoded frame ends one way: answered, lost, or dropped for congestion.
void ExpectAccounted(const SessionCounters& c) {
  const std::uint64_t encoded = c.captured - c.culled;
  EXPECT_EQ(encoded, c.acknowledged + c.lost + c.congestion_dropped)
      << "captured " << c.captured << " culled " << c.culled << " acked " << c.acknowledged
      << " lost " << c.lost << " dropped " << c.congestion_dropped;
}

TEST(SessionTest, AFullSessionAnswersEveryFrameAndEndsOnTheServersThreshold) {
  TestServer server;
  auto session = Session::Start(Options(server.address(), "robot-session"));
  ASSERT_TRUE(session.ok()) << session.status().ToString();
  std::mutex mu;
  std::set<std::uint64_t> answered;
  double last_update = -1;
  int updates = 0;
  (*session)->OnResult([&](const FrameResultInfo& r) {
    std::lock_guard<std::mutex> lock(mu);
    EXPECT_TRUE(r.error.empty()) << r.error;
    EXPECT_TRUE(answered.insert(r.sequence).second) << "one result per frame";
  });
  (*session)->OnThresholdUpdate([&](const ThresholdChange& c) {
    std::lock_guard<std::mutex> lock(mu);
    last_update = c.threshold;
    ++updates;
  });
  const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA);
  sim::Renderer renderer;
  sim::SimFrame frame;
  std::set<std::uint64_t> queued;
  for (std::size_t k = 0; k < lap.poses.size(); ++k) {
    sim::RenderCaptureFrame(renderer, lap, k, 3, frame);
    if ((*session)->Submit(frame.cloud) == SubmitOutcome::kQueued) queued.insert((*session)->last_sequence());
    // A robot at ~10 Hz: let the link keep up, so nothing is dropped for congestion.
    ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  }
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  const SessionCounters c = (*session)->counters();
  EXPECT_FALSE((*session)->session_id().empty());
  EXPECT_GT(queued.size(), 5U);
  {
    std::lock_guard<std::mutex> lock(mu);
    EXPECT_EQ(answered, queued);
    EXPECT_GT(updates, 0);
    EXPECT_DOUBLE_EQ(c.threshold, last_update) << "the culler ends on the server's last update";
  }
  EXPECT_EQ(c.lost, 0U);
  EXPECT_EQ(c.congestion_dropped, 0U);
  ExpectAccounted(c);
  EXPECT_FALSE((*session)->LabelsInEffect().empty()) << "labels in effect after the lap";
  EXPECT_TRUE((*session)->PollResult().has_value());
  (*session)->Stop();
}

TEST(SessionTest, AServerRestartIsSurvivedWithTheSameSessionAndThreshold) {
  const int port = FreeLoopbackPort();
  service::ServerConfig config = TestServer::DefaultConfig();
  config.listen_address = "127.0.0.1:" + std::to_string(port);
  auto server = std::make_unique<TestServer>(config);
  SessionOptions options = Options(server->address(), "robot-restart");
  options.culler.policy.mode = CullMode::kSendAll;  // every frame matters here
  options.culler.policy.initial_threshold = 0.03;     // the server starts sessions at 0.02
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  std::atomic<int> lost{0}, session_starts{0};
  (*session)->OnFrameLost([&](std::uint64_t) { ++lost; });
  (*session)->OnThresholdUpdate([&](const ThresholdChange& c) {
    if (c.reason == "session_start") ++session_starts;
  });
  sim::SyntheticSceneOptions scene;
  scene.points_per_m2 = 20000;
  for (int k = 0; k < 10; ++k) (*session)->Submit(sim::MakeSyntheticTabletop(k, scene));
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  const std::string id = (*session)->session_id();
  const double threshold_before = (*session)->counters().threshold;
  ASSERT_FALSE(id.empty());

  server.reset();  // the replica goes away
  for (int k = 10; k < 15; ++k) (*session)->Submit(sim::MakeSyntheticTabletop(k, scene));
  server = std::make_unique<TestServer>(config);  // ...and comes back (or another takes over)
  for (int k = 15; k < 20; ++k) (*session)->Submit(sim::MakeSyntheticTabletop(k, scene));
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(20)));
  const SessionCounters c = (*session)->counters();
  EXPECT_GE(c.reconnects, 1U);
  EXPECT_EQ((*session)->session_id(), id) << "resumed, not a new session";
  // The new replica took the echoed threshold as it was: it set one only when the session began.
  EXPECT_EQ(session_starts.load(), 1);
  EXPECT_GE(threshold_before, 0.0);
  EXPECT_EQ(static_cast<std::uint64_t>(lost.load()), c.lost);
  ExpectAccounted(c);
  EXPECT_GE(c.acknowledged, 15U) << "frames after the restart were answered";
  (*session)->Stop();
}

TEST(SessionTest, ASlowServerNeverBlocksSubmitAndTheQueueBoundHolds) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.debug_frame_delay_ms = 50;
  TestServer server(config);
  SessionOptions options = Options(server.address(), "robot-slow");
  options.culler.policy.mode = CullMode::kSendAll;
  options.max_queued_frames = 4;
  options.max_in_flight_frames = 2;
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  sim::SyntheticSceneOptions scene;
  scene.points_per_m2 = 5000;
  for (int k = 0; k < 60; ++k) (*session)->Submit(sim::MakeSyntheticTabletop(k, scene));
  const SessionCounters mid = (*session)->counters();
  EXPECT_GT(mid.congestion_dropped, 0U) << "the link could not keep up: oldest frames dropped";
  EXPECT_LE(mid.captured - mid.culled - mid.congestion_dropped - mid.acknowledged, 4U + 2U + 1U)
      << "no more than the queue and the in-flight window outstanding";
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(20)));
  ExpectAccounted((*session)->counters());
  (*session)->Stop();
}

TEST(SessionTest, FiftyConcurrentSessionsGetOnlyTheirOwnResults) {
  TestServer server;
  constexpr int kSessions = 50, kFrames = 4;
  std::vector<std::unique_ptr<Session>> sessions;
  std::vector<std::map<std::uint64_t, std::uint32_t>> sent(kSessions), got(kSessions);
  std::mutex mu;
  for (int s = 0; s < kSessions; ++s) {
    SessionOptions options = Options(server.address(), "robot-" + std::to_string(s));
    options.culler.policy.mode = CullMode::kSendAll;
    options.culler.filter.plane_enabled = false;
    options.culler.filter.outlier_enabled = false;
    auto session = Session::Start(options);
    ASSERT_TRUE(session.ok());
    (*session)->OnResult([&, s](const FrameResultInfo& r) {
      std::lock_guard<std::mutex> lock(mu);
      got[static_cast<std::size_t>(s)][r.sequence] = r.decoded_points;
    });
    sessions.push_back(std::move(session).value());
  }
  // Each session's frames have a point count of their own: a result that reached the wrong
  // session would show another's count.
  std::vector<std::thread> robots;
  for (int s = 0; s < kSessions; ++s) {
    robots.emplace_back([&, s] {
      for (int k = 0; k < kFrames; ++k) {
        PointCloud cloud;
        const int n = 100 + 10 * s + k;
        for (int i = 0; i < n; ++i) {
          cloud.points.push_back(PointXYZRGB{0.011F * static_cast<float>(i % 50), 0.011F * static_cast<float>(i / 50), 1.5F});
        }
        sessions[static_cast<std::size_t>(s)]->Submit(cloud);
        std::lock_guard<std::mutex> lock(mu);
        sent[static_cast<std::size_t>(s)][sessions[static_cast<std::size_t>(s)]->last_sequence()] = static_cast<std::uint32_t>(n);
      }
    });
  }
  for (auto& t : robots) t.join();
  for (auto& s : sessions) ASSERT_TRUE(s->Flush(std::chrono::seconds(30)));
  for (auto& s : sessions) s->Stop();  // before taking mu: no callback can be waiting for it then
  std::lock_guard<std::mutex> lock(mu);
  for (int s = 0; s < kSessions; ++s) {
    EXPECT_EQ(got[static_cast<std::size_t>(s)], sent[static_cast<std::size_t>(s)]) << "session " << s;
    ExpectAccounted(sessions[static_cast<std::size_t>(s)]->counters());
  }
}

TEST(SessionTest, AnIdleSessionKeepsItsStreamWhileKeepalivePingsFlow) {
  TestServer server;
  SessionOptions options = Options(server.address(), "robot-idle");
  options.keepalive_time = std::chrono::milliseconds(1000);  // the fastest the server accepts
  options.keepalive_timeout = std::chrono::milliseconds(1000);
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  sim::SyntheticSceneOptions scene;
  scene.points_per_m2 = 5000;
  (*session)->Submit(sim::MakeSyntheticTabletop(0, scene));
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  // A robot culling everything sends no data for a while: only pings cross the link.
  std::this_thread::sleep_for(std::chrono::milliseconds(4500));
  const SessionCounters c = (*session)->counters();
  EXPECT_EQ(c.reconnects, 0U) << "the server must not answer keepalive pings with GOAWAY";
  EXPECT_TRUE(c.connected);
  (*session)->Stop();
}

TEST(SessionTest, StartValidatesItsOptions) {
  EXPECT_FALSE(Session::Start(SessionOptions{}).ok());
  SessionOptions o = Options("127.0.0.1:1", "");
  EXPECT_EQ(Session::Start(o).status().code(), ErrorCode::kInvalidArgument);
  o = Options("127.0.0.1:1", "r");
  o.max_queued_frames = 0;
  EXPECT_FALSE(Session::Start(o).ok());
}

TEST(SessionTest, StopWithoutAServerReportsQueuedFramesLost) {
  auto session = Session::Start(Options("127.0.0.1:1", "robot-nowhere"));  // nothing listens
  ASSERT_TRUE(session.ok());
  std::atomic<int> lost{0};
  (*session)->OnFrameLost([&](std::uint64_t) { ++lost; });
  sim::SyntheticSceneOptions scene;
  scene.points_per_m2 = 5000;
  SessionOptions probe;
  for (int k = 0; k < 3; ++k) (*session)->Submit(sim::MakeSyntheticTabletop(k * 7, scene));
  (*session)->Stop();
  const SessionCounters c = (*session)->counters();
  EXPECT_EQ(c.acknowledged, 0U);
  EXPECT_EQ(static_cast<std::uint64_t>(lost.load()), c.lost);
  ExpectAccounted(c);
}

}  // namespace
}  // namespace pointcull::testing
