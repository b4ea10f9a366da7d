// pointcull::Session against a real server on loopback: a whole session, a server restart, a slow
// server, 50 sessions at once, and the errors a session reports (refusals that fail it, stream
// ends it survives, frames the server could not process).
#include "pointcull/version.h"
#include "pointcull/session.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <prometheus/registry.h>
#include <prometheus/text_serializer.h>

#include "grpc/robot_auth.h"
#include "metrics/server_metrics.h"
#include "support/child_process.h"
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

// What OnError reported, in order.
class ErrorLog {
 public:
  std::function<void(const SessionError&)> Recorder() {
    return [this](const SessionError& e) {
      std::lock_guard<std::mutex> lock(mu_);
      errors_.push_back(e);
    };
  }
  std::vector<SessionError> errors() const {
    std::lock_guard<std::mutex> lock(mu_);
    return errors_;
  }

 private:
  mutable std::mutex mu_;
  std::vector<SessionError> errors_;
};

std::string Describe(const std::vector<SessionError>& errors) {
  std::string out;
  for (const SessionError& e : errors) out += "\n  " + e.ToString();
  return out;
}

// A small flat cloud that every filter keeps whole: `n` points 11 mm apart.
PointCloud FlatCloud(int n) {
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    cloud.points.push_back(PointXYZRGB{0.011F * static_cast<float>(i % 50), 0.011F * static_cast<float>(i / 50), 1.5F});
  }
  return cloud;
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
    EXPECT_TRUE(r.error.ok()) << r.error.ToString();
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
    if (c.reason == ThresholdChangeReason::kSessionStart) ++session_starts;
  });
  ErrorLog errors;
  (*session)->OnError(errors.Recorder());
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
  // The new replica took the echoed threshold as it was, and so did the first at the start (the
  // robot's threshold lies within the policy): no replica set one of its own.
  EXPECT_EQ(session_starts.load(), 0);
  EXPECT_GE(threshold_before, 0.0);
  EXPECT_EQ(static_cast<std::uint64_t>(lost.load()), c.lost);
  ExpectAccounted(c);
  EXPECT_GE(c.acknowledged, 15U) << "frames after the restart were answered";
  // The replica drained its stream on the way down: reported, retried, not a failure. Attempts
  // while it was away may add connect errors; none of them fails the session either.
  const std::vector<SessionError> seen = errors.errors();
  ASSERT_FALSE(seen.empty()) << "the stream's end was reported";
  EXPECT_EQ(seen.front().code, StreamCode::kUnavailable) << Describe(seen);
  EXPECT_EQ(seen.front().phase, SessionErrorPhase::kStream) << Describe(seen);
  EXPECT_NE(seen.front().message.find("draining"), std::string::npos) << Describe(seen);
  for (const SessionError& e : seen) EXPECT_TRUE(e.will_retry) << e.ToString();
  EXPECT_GE(c.reconnects, seen.size()) << "each reported end was followed by a reconnect";
  EXPECT_FALSE((*session)->failed());
  EXPECT_TRUE(c.connected);
  (*session)->Stop();
  EXPECT_EQ(errors.errors().size(), seen.size()) << "Stop() itself is not reported";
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

// The gRPC status of a refused session reaches the robot once; then the session stops connecting.
class SessionRefusalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    tokens_ = TempPath("pointcull-session-tokens");
    std::ofstream(tokens_) << service::RobotAuthenticator::TokenFileLine("robot-a", "secret-of-a") << "\n"
                           << service::RobotAuthenticator::TokenFileLine("robot-b", "secret-of-b") << "\n";
  }
  void TearDown() override { std::filesystem::remove(tokens_); }

  service::ServerConfig Config(const std::string& session_key = "00112233445566778899aabbccddeeff") const {
    service::ServerConfig c = TestServer::DefaultConfig();
    c.auth_tokens_file = tokens_;
    c.session_key = session_key;
    return c;
  }
  static SessionOptions Robot(const std::string& target, const std::string& robot, const std::string& token) {
    SessionOptions o = Options(target, robot);
    o.bearer_token = token;
    // Backoffs far below the observation window: a session that kept retrying would show it.
    o.reconnect_initial_backoff = std::chrono::milliseconds(20);
    o.reconnect_max_backoff = std::chrono::milliseconds(80);
    // A connection that took over 2 s on a loaded machine would be reported (and retried) before
    // the refusal these tests count: only the refusal is under test.
    o.connect_timeout = std::chrono::seconds(10);
    o.culler.policy.mode = CullMode::kSendAll;
    o.culler.filter.plane_enabled = false;  // FlatCloud() is one plane: it would be removed whole
    o.culler.filter.outlier_enabled = false;
    return o;
  }

  // Starts a session that the server refuses with `code`, submits frames around the refusal, and
  // checks that it is reported once and ends the session: no reconnects in the 1.5 s after it
  // (some 20 backoffs), failed(), the frames it held lost, Submit() refused with the reason.
  void ExpectFailsOnce(const service::ServerConfig& config, SessionOptions options, StreamCode code,
                       SessionErrorPhase phase, const std::string& message_part) {
    TestServer server(config);
    options.target = server.address();
    auto session = Session::Start(options);
    ASSERT_TRUE(session.ok()) << session.status().ToString();
    ErrorLog errors;
    std::atomic<std::uint64_t> lost{0};
    (*session)->OnError(errors.Recorder());
    (*session)->OnFrameLost([&](std::uint64_t) { ++lost; });
    // Whether these are queued before the refusal depends on timing; either way each one must end
    // as queued-then-lost or refused.
    std::uint64_t queued = 0, refused = 0;
    for (int k = 0; k < 3; ++k) {
      switch ((*session)->Submit(FlatCloud(200 + k))) {
        case SubmitOutcome::kQueued: ++queued; break;
        case SubmitOutcome::kError: ++refused; break;
        case SubmitOutcome::kCulled: ADD_FAILURE() << "kSendAll culls nothing"; break;
      }
    }
    // Until the refusal (loopback: milliseconds; a loaded machine: longer), then 1.5 s more, some
    // 20 backoffs, in which a session that kept retrying would reconnect and report again.
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (errors.errors().empty() && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    const std::vector<SessionError> seen = errors.errors();
    ASSERT_EQ(seen.size(), 1U) << "reported exactly once:" << Describe(seen);
    EXPECT_EQ(seen[0].code, code) << seen[0].ToString();
    EXPECT_EQ(seen[0].phase, phase) << seen[0].ToString();
    EXPECT_FALSE(seen[0].will_retry);
    EXPECT_NE(seen[0].message.find(message_part), std::string::npos) << seen[0].ToString();
    const SessionCounters c = (*session)->counters();
    EXPECT_EQ(c.reconnects, 0U) << "a refusal that cannot heal is not retried";
    EXPECT_FALSE(c.connected);
    EXPECT_EQ(c.acknowledged, 0U);
    EXPECT_TRUE((*session)->failed());
    ASSERT_TRUE((*session)->last_error().has_value());
    EXPECT_EQ((*session)->last_error()->code, code);
    EXPECT_EQ(lost.load(), queued) << "every frame it held is reported lost";
    EXPECT_EQ(c.lost, queued);
    EXPECT_EQ(queued + refused, 3U);
    EXPECT_TRUE((*session)->Flush(std::chrono::milliseconds(100))) << "nothing is outstanding";

    SubmitInfo info;
    EXPECT_EQ((*session)->Submit(FlatCloud(300), std::chrono::steady_clock::now(), &info), SubmitOutcome::kError);
    EXPECT_EQ(info.error.code(), ErrorCode::kSessionFailed);
    EXPECT_NE(info.error.message().find(StreamCodeName(code)), std::string::npos) << info.error.ToString();
    EXPECT_EQ((*session)->counters().captured, c.captured) << "a refused Submit() is not counted";
    (*session)->Stop();
    EXPECT_EQ(errors.errors().size(), 1U) << "Stop() after a failure reports nothing more";
  }

  std::string tokens_;
};

TEST_F(SessionRefusalTest, AWrongTokenIsReportedOnceAsUnauthenticatedAndFailsTheSession) {
  ExpectFailsOnce(Config(), Robot("", "robot-a", "secret-of-c"), StreamCode::kUnauthenticated,
                  SessionErrorPhase::kStart, "not one this server knows");
}

TEST_F(SessionRefusalTest, AnotherRobotsTokenIsReportedOnceAsPermissionDeniedAndFailsTheSession) {
  ExpectFailsOnce(Config(), Robot("", "robot-b", "secret-of-a"), StreamCode::kPermissionDenied,
                  SessionErrorPhase::kStart, "belongs to robot 'robot-a'");
}

TEST_F(SessionRefusalTest, NoCodecInCommonIsReportedOnceAsInvalidArgumentAndFailsTheSession) {
  service::ServerConfig config = Config();
  config.codecs = {Codec::kRaw};
  SessionOptions options = Robot("", "robot-a", "secret-of-a");
  options.culler.encode.codec = Codec::kDraco;
  ExpectFailsOnce(config, options, StreamCode::kInvalidArgument, SessionErrorPhase::kStart, "no codec in common");
}

TEST_F(SessionRefusalTest, AResumeThatTheNextReplicaRefusesFailsTheSessionAndLosesWhatItHeld) {
  // The session starts on one replica; the one that takes the port over has another session key,
  // so the session id was not issued by anyone it trusts.
  const int port = FreeLoopbackPort();
  service::ServerConfig first = Config();
  first.listen_address = "127.0.0.1:" + std::to_string(port);
  auto server = std::make_unique<TestServer>(first);
  auto session = Session::Start(Robot(server->address(), "robot-a", "secret-of-a"));
  ASSERT_TRUE(session.ok());
  ErrorLog errors;
  std::atomic<std::uint64_t> lost{0};
  (*session)->OnError(errors.Recorder());
  (*session)->OnFrameLost([&](std::uint64_t) { ++lost; });
  ASSERT_EQ((*session)->Submit(FlatCloud(200)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  const std::uint64_t answered = (*session)->counters().acknowledged;
  EXPECT_EQ(answered, 1U);

  server.reset();
  // Queued while no replica is there: the session holds them when the refusal comes.
  std::uint64_t queued = 0;
  for (int k = 0; k < 3; ++k) queued += (*session)->Submit(FlatCloud(210 + k)) == SubmitOutcome::kQueued ? 1 : 0;
  EXPECT_EQ(queued, 3U);
  service::ServerConfig stranger = first;
  stranger.session_key = "ffeeddccbbaa99887766554433221100";
  server = std::make_unique<TestServer>(stranger);
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!(*session)->failed() && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  ASSERT_TRUE((*session)->failed()) << Describe(errors.errors());
  const std::uint64_t reconnects = (*session)->counters().reconnects;
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  const std::vector<SessionError> seen = errors.errors();
  ASSERT_GE(seen.size(), 2U) << Describe(seen);
  EXPECT_EQ(seen.front().code, StreamCode::kUnavailable) << "the first replica drained:" << Describe(seen);
  for (std::size_t i = 0; i + 1 < seen.size(); ++i) EXPECT_TRUE(seen[i].will_retry) << seen[i].ToString();
  EXPECT_EQ(seen.back().code, StreamCode::kPermissionDenied) << Describe(seen);
  EXPECT_EQ(seen.back().phase, SessionErrorPhase::kStart);
  EXPECT_FALSE(seen.back().will_retry);
  EXPECT_NE(seen.back().message.find("was not issued to robot 'robot-a'"), std::string::npos) << seen.back().ToString();
  const SessionCounters c = (*session)->counters();
  EXPECT_EQ(c.reconnects, reconnects) << "no attempt after the refusal";
  EXPECT_EQ(lost.load(), queued);
  EXPECT_EQ(c.lost, queued);
  EXPECT_EQ(c.acknowledged, answered);
  ExpectAccounted(c);
  EXPECT_EQ((*session)->Submit(FlatCloud(220)), SubmitOutcome::kError);
  (*session)->Stop();
}

TEST(SessionErrorTest, ConnectTimeoutsAreReportedAndRetried) {
  SessionOptions options = Options("127.0.0.1:" + std::to_string(FreeLoopbackPort()), "robot-alone");
  options.connect_timeout = std::chrono::milliseconds(100);
  options.reconnect_initial_backoff = std::chrono::milliseconds(20);
  options.reconnect_max_backoff = std::chrono::milliseconds(40);
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  ErrorLog errors;
  (*session)->OnError(errors.Recorder());
  std::this_thread::sleep_for(std::chrono::milliseconds(800));
  const SessionCounters c = (*session)->counters();
  (*session)->Stop();
  const std::vector<SessionError> seen = errors.errors();
  ASSERT_GE(seen.size(), 2U) << "every failed attempt is reported:" << Describe(seen);
  for (const SessionError& e : seen) {
    EXPECT_EQ(e.code, StreamCode::kUnavailable) << e.ToString();
    EXPECT_EQ(e.phase, SessionErrorPhase::kConnect) << e.ToString();
    EXPECT_TRUE(e.will_retry);
    EXPECT_NE(e.message.find(options.target), std::string::npos) << e.ToString();
  }
  // One report an attempt: the first attempt is not a reconnect, and one may have ended after
  // the counters were read (an attempt cut short by Stop() is not reported).
  EXPECT_LE(seen.size(), c.reconnects + 2);
  EXPECT_FALSE((*session)->failed());
}

TEST(SessionErrorTest, FramesOverTheRateLimitAreAnsweredWithRateLimited) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_frames_per_second = 5;
  TestServer server(config);
  SessionOptions options = Options(server.address(), "robot-flooding");
  options.culler.policy.mode = CullMode::kSendAll;
  options.culler.filter.plane_enabled = false;
  options.culler.filter.outlier_enabled = false;
  options.max_queued_frames = 16;
  options.max_in_flight_frames = 16;
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  std::mutex mu;
  std::vector<FrameResultInfo> results;
  (*session)->OnResult([&](const FrameResultInfo& r) {
    std::lock_guard<std::mutex> lock(mu);
    results.push_back(r);
  });
  for (int k = 0; k < 14; ++k) ASSERT_EQ((*session)->Submit(FlatCloud(200 + k)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  (*session)->Stop();
  std::lock_guard<std::mutex> lock(mu);
  ASSERT_EQ(results.size(), 14U);
  int ok = 0, limited = 0;
  for (const FrameResultInfo& r : results) {
    if (r.error.ok()) {
      ++ok;
      EXPECT_GT(r.decoded_points, 0U);
    } else {
      EXPECT_EQ(r.error.code(), ErrorCode::kRateLimited) << "frame " << r.sequence << ": " << r.error.ToString();
      EXPECT_NE(r.error.message().find("frames/s"), std::string::npos) << r.error.ToString();
      EXPECT_TRUE(r.objects.empty());
      ++limited;
    }
  }
  EXPECT_GE(ok, 5) << "the burst is processed";
  EXPECT_GE(limited, 1) << "14 frames in well under a second exceed 5 frames/s";
  EXPECT_FALSE((*session)->failed()) << "a frame error is not a session error";
}

TEST(SessionErrorTest, AFrameOverTheServersPointLimitIsAnsweredWithTooManyPoints) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_points_per_frame = 100;
  TestServer server(config);
  SessionOptions options = Options(server.address(), "robot-many");
  options.culler.policy.mode = CullMode::kSendAll;
  options.culler.filter.plane_enabled = false;
  options.culler.filter.outlier_enabled = false;
  // The server's own check is what this test is about: the SDK's (the default) would not send the
  // frame (SessionErrorTest.FramesOverTheServersLimitsAreNotSent).
  options.respect_server_limits = false;
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  ErrorLog errors;
  (*session)->OnError(errors.Recorder());
  ASSERT_EQ((*session)->Submit(FlatCloud(60)), SubmitOutcome::kQueued);
  ASSERT_EQ((*session)->Submit(FlatCloud(400)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  std::optional<FrameResultInfo> small = (*session)->PollResult();
  std::optional<FrameResultInfo> large = (*session)->PollResult();
  ASSERT_TRUE(small.has_value());
  ASSERT_TRUE(large.has_value());
  EXPECT_TRUE(small->error.ok()) << small->error.ToString();
  EXPECT_EQ(small->decoded_points, 60U);
  EXPECT_EQ(large->error.code(), ErrorCode::kTooManyPoints) << large->error.ToString();
  EXPECT_FALSE(large->error.message().empty());
  EXPECT_EQ(large->decoded_points, 0U);
  EXPECT_TRUE((*session)->counters().connected) << "the session goes on";
  (*session)->Stop();
  EXPECT_TRUE(errors.errors().empty()) << Describe(errors.errors());
}

SessionOptions FlatOptions(const std::string& target, const std::string& robot) {
  SessionOptions o = Options(target, robot);
  o.culler.policy.mode = CullMode::kSendAll;
  o.culler.filter.plane_enabled = false;  // FlatCloud() is one plane
  o.culler.filter.outlier_enabled = false;
  return o;
}

std::string Scrape(prometheus::Registry& registry) {
  std::ostringstream out;
  prometheus::TextSerializer().Serialize(out, registry.Collect());
  return out.str();
}

double Sample(const std::string& text, const std::string& series) {
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

// The registry's text once `series` reads `value` (metrics are observed on the server's threads,
// after the robot has its answer), or after 2 s.
std::string ScrapeOnce(prometheus::Registry& registry, const std::string& series, double value) {
  std::string text;
  for (int i = 0; i < 100; ++i) {
    text = Scrape(registry);
    if (Sample(text, series) == value) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return text;
}

// The capture time given to Submit() is the frame's on the wire (the server measures from it) and
// comes back as the result's capture_to_result, on the robot's steady clock.
TEST(SessionCaptureTimeTest, ResultsCarryTheLatencySinceTheCallersCaptureTime) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  TestServer server(TestServer::DefaultConfig(), &metrics);
  auto session = Session::Start(FlatOptions(server.address(), "robot-capture"));
  ASSERT_TRUE(session.ok());
  const auto captured = std::chrono::steady_clock::now() - std::chrono::milliseconds(300);
  const auto submitted = std::chrono::steady_clock::now();
  ASSERT_EQ((*session)->Submit(FlatCloud(200), captured), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  const auto flushed = std::chrono::steady_clock::now();
  const std::optional<FrameResultInfo> r = (*session)->PollResult();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->error.ok()) << r->error.ToString();
  EXPECT_EQ(r->capture_time, captured);
  EXPECT_GE(r->capture_to_result, std::chrono::milliseconds(300));
  EXPECT_LE(r->capture_to_result, flushed - captured);
  EXPECT_GE(r->capture_to_result, submitted - captured);
  (*session)->Stop();
  // The server measured from the same instant: the frame carried the caller's capture time, not
  // the time it was sent.
  const std::string text = ScrapeOnce(*registry, "pointcull_capture_to_result_seconds_count", 1);
  EXPECT_EQ(Sample(text, "pointcull_capture_to_result_seconds_count"), 1);
  EXPECT_GE(Sample(text, "pointcull_capture_to_result_seconds_sum"), 0.3);
  EXPECT_LE(Sample(text, "pointcull_capture_to_result_seconds_sum"),
            std::chrono::duration<double>(flushed - captured).count() + 0.05);
  EXPECT_EQ(Sample(text, "pointcull_capture_time_skewed_total"), 0);
  EXPECT_EQ(Sample(text, "pointcull_sdk_sessions_total{sdk_version=\"" + std::to_string(POINTCULL_VERSION_MAJOR) + "." +
                                std::to_string(POINTCULL_VERSION_MINOR) + "\"}"), 1) << "the SDK's own version";
}

// A frame submitted with the sensor's stamp (a ROS header's) gets it back on its result, exactly;
// the server's latency counts from the sensor's time. Without one the wall-clock reading of the
// steady capture time comes back, and no frame id. An overlong frame id is refused at Submit().
TEST(SessionStampTest, ResultsCarryTheSensorsStampAndFrameId) {
  auto registry = std::make_shared<prometheus::Registry>();
  service::ServerMetrics metrics(registry);
  TestServer server(TestServer::DefaultConfig(), &metrics);
  auto session = Session::Start(FlatOptions(server.address(), "robot-stamp"));
  ASSERT_TRUE(session.ok());
  const auto sensor_time = std::chrono::time_point_cast<std::chrono::nanoseconds>(
      std::chrono::system_clock::now() - std::chrono::seconds(2));
  const FrameStamp stamp{sensor_time, "camera_color_optical_frame"};
  ASSERT_EQ((*session)->Submit(FlatCloud(200), stamp), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  std::optional<FrameResultInfo> r = (*session)->PollResult();
  ASSERT_TRUE(r.has_value());
  ASSERT_TRUE(r->error.ok()) << r->error.ToString();
  EXPECT_EQ(r->stamp.capture_time, sensor_time);
  EXPECT_EQ(r->stamp.frame_id, "camera_color_optical_frame");
  EXPECT_LT(r->capture_to_result, std::chrono::seconds(2)) << "the robot's own latency counts from Submit()";

  const auto before = std::chrono::system_clock::now();
  ASSERT_EQ((*session)->Submit(FlatCloud(210)), SubmitOutcome::kQueued);
  const auto after = std::chrono::system_clock::now();
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  r = (*session)->PollResult();
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->stamp.frame_id.empty());
  EXPECT_GE(r->stamp.capture_time, before - std::chrono::milliseconds(5));
  EXPECT_LE(r->stamp.capture_time, after + std::chrono::milliseconds(5));

  SubmitInfo info;
  const FrameStamp overlong{sensor_time, std::string(kMaxFrameIdBytes + 1, 'f')};
  EXPECT_EQ((*session)->Submit(FlatCloud(200), overlong, std::chrono::steady_clock::now(), &info),
            SubmitOutcome::kError);
  EXPECT_EQ(info.error.code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ((*session)->counters().captured, 2U) << "refused before the culler saw it";
  (*session)->Stop();
  // The server measured the stamped frame from the sensor's time: over 2 s.
  const std::string text = ScrapeOnce(*registry, "pointcull_capture_to_result_seconds_count", 2);
  EXPECT_EQ(Sample(text, "pointcull_capture_to_result_seconds_count"), 2);
  EXPECT_GE(Sample(text, "pointcull_capture_to_result_seconds_sum"), 2.0);
}

// SessionAccepted.limits: frames over the server's point or message limit are not sent (Submit()
// says why), and one queued before the limits were known is reported lost instead of being sent.
TEST(SessionErrorTest, FramesOverTheServersLimitsAreNotSent) {
  const int port = FreeLoopbackPort();
  service::ServerConfig config = TestServer::DefaultConfig();
  config.listen_address = "127.0.0.1:" + std::to_string(port);
  config.max_points_per_frame = 100;
  config.max_message_bytes = 4096;
  SessionOptions options = FlatOptions(config.listen_address, "robot-limits");
  options.culler.encode.codec = Codec::kRaw;  // 16 bytes a point: 300 points are a 4.8-kB message
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  ErrorLog errors;
  std::mutex mu;
  std::vector<std::uint64_t> lost;
  (*session)->OnError(errors.Recorder());
  (*session)->OnFrameLost([&](std::uint64_t sequence) {
    std::lock_guard<std::mutex> lock(mu);
    lost.push_back(sequence);
  });
  // No server yet, so no limits: the large frame is queued.
  EXPECT_FALSE((*session)->server_limits().has_value());
  ASSERT_EQ((*session)->Submit(FlatCloud(300)), SubmitOutcome::kQueued);
  const std::uint64_t queued_large = (*session)->last_sequence();
  TestServer server(config);
  ASSERT_EQ((*session)->Submit(FlatCloud(60)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  {
    std::lock_guard<std::mutex> lock(mu);
    EXPECT_EQ(lost, std::vector<std::uint64_t>{queued_large}) << "found over the limits when its turn came";
  }
  const std::optional<SessionLimits> limits = (*session)->server_limits();
  ASSERT_TRUE(limits.has_value());
  EXPECT_EQ(limits->max_points_per_frame, 100U);
  EXPECT_EQ(limits->max_message_bytes, 4096U);

  // Now Submit() knows them.
  SubmitInfo info;
  EXPECT_EQ((*session)->Submit(FlatCloud(150), std::chrono::steady_clock::now(), &info), SubmitOutcome::kError);
  EXPECT_EQ(info.error.code(), ErrorCode::kTooManyPoints) << info.error.ToString();
  EXPECT_NE(info.error.message().find("at most 100"), std::string::npos) << info.error.ToString();
  EXPECT_EQ(info.payload_bytes, 0U);
  // 99 points fit both (99 x 16 bytes of RAW body < 4096).
  EXPECT_EQ((*session)->Submit(FlatCloud(99), std::chrono::steady_clock::now(), &info), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  const SessionCounters c = (*session)->counters();
  EXPECT_EQ(c.over_limit, 2U);
  EXPECT_EQ(c.lost, 1U);
  EXPECT_EQ(c.acknowledged, 2U);
  EXPECT_EQ(c.sent, 2U) << "neither frame over the limits went out";
  std::optional<FrameResultInfo> r;
  while ((r = (*session)->PollResult())) EXPECT_TRUE(r->error.ok()) << r->error.ToString();
  EXPECT_TRUE(c.connected);
  EXPECT_FALSE((*session)->failed());
  (*session)->Stop();
  // Only the missing server before it came was an error (connect attempts), nothing after.
  for (const SessionError& e : errors.errors()) EXPECT_EQ(e.phase, SessionErrorPhase::kConnect) << e.ToString();
}

TEST(SessionErrorTest, AMessageOverTheServersSizeLimitIsNotSent) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_message_bytes = 4096;
  TestServer server(config);
  SessionOptions options = FlatOptions(server.address(), "robot-bytes");
  options.culler.encode.codec = Codec::kRaw;
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  ASSERT_EQ((*session)->Submit(FlatCloud(60)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  SubmitInfo info;
  EXPECT_EQ((*session)->Submit(FlatCloud(300), std::chrono::steady_clock::now(), &info), SubmitOutcome::kError);
  EXPECT_EQ(info.error.code(), ErrorCode::kSizeLimit) << info.error.ToString();
  EXPECT_NE(info.error.message().find("at most 4096"), std::string::npos) << info.error.ToString();
  ASSERT_EQ((*session)->Submit(FlatCloud(61)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  const SessionCounters c = (*session)->counters();
  EXPECT_EQ(c.over_limit, 1U);
  EXPECT_EQ(c.acknowledged, 2U);
  EXPECT_EQ(c.reconnects, 0U) << "no RESOURCE_EXHAUSTED stream end";
  (*session)->Stop();
}

// The server holds at most max_in_flight_frames of a session: the SDK keeps no more unanswered,
// whatever its own window.
TEST(SessionErrorTest, TheInFlightWindowIsCappedAtTheServersLimit) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.max_in_flight_frames = 2;
  config.debug_frame_delay_ms = 60;
  TestServer server(config);
  SessionOptions options = FlatOptions(server.address(), "robot-window");
  options.max_in_flight_frames = 8;
  options.max_queued_frames = 8;
  auto session = Session::Start(options);
  ASSERT_TRUE(session.ok());
  ASSERT_EQ((*session)->Submit(FlatCloud(60)), SubmitOutcome::kQueued);
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));  // accepted: the limits are known
  ASSERT_TRUE((*session)->server_limits().has_value());
  EXPECT_EQ((*session)->server_limits()->max_in_flight_frames, 2U);
  for (int k = 0; k < 6; ++k) ASSERT_EQ((*session)->Submit(FlatCloud(61 + k)), SubmitOutcome::kQueued);
  std::uint64_t most = 0;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (!(*session)->Flush(std::chrono::milliseconds(1)) && std::chrono::steady_clock::now() < until) {
    most = std::max(most, (*session)->counters().in_flight);
  }
  ASSERT_TRUE((*session)->Flush(std::chrono::seconds(10)));
  EXPECT_GE(most, 1U);
  EXPECT_LE(most, 2U) << "6 frames queued at once, 6 x 60 ms of work: an uncapped window shows 6";
  const SessionCounters c = (*session)->counters();
  EXPECT_EQ(c.acknowledged, 7U);
  EXPECT_EQ(c.in_flight, 0U);
  ExpectAccounted(c);
  (*session)->Stop();
}

}  // namespace
}  // namespace pointcull::testing
