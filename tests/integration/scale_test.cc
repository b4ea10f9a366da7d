// Horizontal scale on loopback: three pointcull-server replicas behind nginx running
// deploy/nginx/pointcull-grpc.conf (only its listen port and replica addresses substituted),
// 30 concurrent SDK sessions streaming simulated frames through it. Sessions spread over the
// replicas; one replica is SIGKILLed mid-run and its sessions reconnect through nginx to the
// others and resume; another is SIGTERMed and drains. Every frame the SDK transmitted gets exactly
// one result or is reported lost; sessions of the surviving replicas are not disturbed; the
// drain loses nothing.
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include "pointcull/session.h"
#include "support/child_process.h"
#include "support/nginx_balancer.h"
#include "support/http_client.h"
#include "support/test_server.h"
#include "sim/simulation.h"

namespace pointcull::testing {
namespace {

constexpr int kReplicas = 3;
constexpr int kSessions = 30;

// The value of `series` (name and labels, exactly as exposed) in a /metrics text; 0 if absent.
double Metric(int port, const std::string& series) {
  std::istringstream in(HttpGet(port, "/metrics").body);
  double sum = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(series, 0) == 0 && (line[series.size()] == ' ' || line[series.size()] == '{')) {
      sum += std::stod(line.substr(line.rfind(' ') + 1));
    }
  }
  return sum;
}


// The shipped balancer with the replicas as a static group (a variable naming a defined group is
// taken as that group, not resolved) and the test's listen port.
std::string BalancerConfig(int listen_port, const std::vector<int>& replica_ports) {
  std::string group = "upstream pointcull_replicas {\n";
  for (const int p : replica_ports) group += "    server 127.0.0.1:" + std::to_string(p) + " max_fails=1 fail_timeout=10s;\n";
  group += "}\n";
  return DeployBalancerConfig({{"resolver", group},
                               {"upstream", "    set $pointcull_classifier pointcull_replicas;\n"},
                               {"listen", "    listen 127.0.0.1:" + std::to_string(listen_port) + " http2;\n"}});
}

// What one session saw.
struct SessionLog {
  std::mutex mu;
  std::map<std::uint64_t, int> results;  // sequence -> results received
  std::set<std::uint64_t> lost;
  std::uint64_t queued = 0;
  int session_start_updates = 0;  // the server overriding the robot's threshold at a (re)start
  std::vector<SessionError> errors;
};

TEST(ScaleTest, SessionsSpreadSurviveAKilledReplicaAndADrainedOne) {
  ASSERT_TRUE(std::filesystem::exists(kNginx)) << kNginx << " is missing: scripts/install-deps.sh installs nginx";
  const std::string dir = TempPath("pointcull-scale");
  std::filesystem::create_directories(dir);

  std::vector<std::unique_ptr<ChildProcess>> replicas;
  std::vector<int> grpc_ports, metrics_ports;
  for (int r = 0; r < kReplicas; ++r) {
    metrics_ports.push_back(FreeLoopbackPort());
    const std::string port_file = dir + "/port" + std::to_string(r);
    replicas.push_back(std::make_unique<ChildProcess>(
        POINTCULL_SERVER_BINARY,
        std::vector<std::string>{"--listen=127.0.0.1:0", "--port-file=" + port_file,
                                 "--metrics-listen=127.0.0.1:" + std::to_string(metrics_ports.back()),
                                 "--replica-id=replica-" + std::to_string(r), "--workers=1", "--shutdown-grace=10"},
        dir + "/replica" + std::to_string(r) + ".log"));
    grpc_ports.push_back(WaitForPortFile(port_file));
    ASSERT_GT(grpc_ports.back(), 0) << "replica " << r << " did not start";
  }
  const int balancer_port = FreeLoopbackPort();
  ChildProcess nginx(kNginx, WriteNginxConfig(dir, BalancerConfig(balancer_port, grpc_ports)), dir + "/nginx.out");
  ASSERT_TRUE(WaitForTcp(balancer_port, std::chrono::seconds(10))) << "nginx did not listen";

  // A few pre-rendered frames: the run measures the stack, not the renderer.
  std::vector<PointCloud> frames;
  {
    const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA, 1, 6);
    sim::Renderer renderer;
    sim::SimFrame frame;
    for (std::size_t k = 0; k < lap.poses.size(); ++k) {
      sim::RenderCaptureFrame(renderer, lap, k, 1, frame);
      frames.push_back(frame.cloud);
    }
  }

  std::vector<std::unique_ptr<Session>> sessions;
  std::vector<std::unique_ptr<SessionLog>> logs;
  for (int s = 0; s < kSessions; ++s) {
    SessionOptions o;
    o.target = "127.0.0.1:" + std::to_string(balancer_port);
    o.robot_id = "robot-" + std::to_string(s);
    o.culler.policy.mode = CullMode::kSendAll;
    o.reconnect_initial_backoff = std::chrono::milliseconds(50);
    o.reconnect_max_backoff = std::chrono::milliseconds(500);
    auto session = Session::Start(o);
    ASSERT_TRUE(session.ok()) << session.status().ToString();
    logs.push_back(std::make_unique<SessionLog>());
    SessionLog* log = logs.back().get();
    (*session)->OnResult([log](const FrameResultInfo& r) {
      std::lock_guard<std::mutex> lock(log->mu);
      ++log->results[r.sequence];
    });
    (*session)->OnThresholdUpdate([log](const ThresholdChange& c) {
      std::lock_guard<std::mutex> lock(log->mu);
      log->session_start_updates += c.reason == ThresholdChangeReason::kSessionStart ? 1 : 0;
    });
    (*session)->OnFrameLost([log](std::uint64_t sequence) {
      std::lock_guard<std::mutex> lock(log->mu);
      log->lost.insert(sequence);
    });
    (*session)->OnError([log](const SessionError& e) {
      std::lock_guard<std::mutex> lock(log->mu);
      log->errors.push_back(e);
    });
    sessions.push_back(std::move(session).value());
  }

  // Two sensor threads, 15 robots each, one frame per robot every 300 ms until told to stop.
  std::atomic<bool> stop{false};
  const auto started = std::chrono::steady_clock::now();
  auto drive = [&](int first) {
    for (std::size_t tick = 0; !stop; ++tick) {
      const auto next = started + std::chrono::milliseconds(300) * static_cast<int>(tick + 1);
      for (int s = first; s < kSessions; s += 2) {
        if (sessions[static_cast<std::size_t>(s)]->Submit(frames[tick % frames.size()]) == SubmitOutcome::kQueued) {
          std::lock_guard<std::mutex> lock(logs[static_cast<std::size_t>(s)]->mu);
          ++logs[static_cast<std::size_t>(s)]->queued;
        }
      }
      std::this_thread::sleep_until(next);
    }
  };
  std::thread driver_a(drive, 0), driver_b(drive, 1);
  auto at = [&](double seconds) { std::this_thread::sleep_until(started + std::chrono::milliseconds(static_cast<int>(seconds * 1000))); };
  auto replica_of = [&] {
    std::vector<std::string> r;
    for (const auto& s : sessions) r.push_back(s->replica_id());
    return r;
  };

  at(2.5);
  std::vector<double> started_on(kReplicas), decoded_before(kReplicas);
  for (int r = 0; r < kReplicas; ++r) {
    started_on[r] = Metric(metrics_ports[r], "pointcull_sessions_started_total");
    decoded_before[r] = Metric(metrics_ports[r], "pointcull_frames_decoded_total");
    EXPECT_GE(started_on[r], 5) << "replica " << r << " took too few of the " << kSessions << " sessions";
  }
  const std::vector<std::string> before_kill = replica_of();
  std::vector<std::string> ids;
  for (const auto& s : sessions) ids.push_back(s->session_id());

  replicas[0]->Signal(SIGKILL);
  const auto killed_at = std::chrono::steady_clock::now();
  at(6.0);
  const std::vector<std::string> after_kill = replica_of();
  std::vector<std::uint64_t> reconnects_after_kill;
  for (const auto& s : sessions) reconnects_after_kill.push_back(s->counters().reconnects);
  const double decoded_r1 = Metric(metrics_ports[1], "pointcull_frames_decoded_total");
  replicas[1]->Signal(SIGTERM);
  at(9.5);
  stop = true;
  driver_a.join();
  driver_b.join();
  const double run_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  for (const auto& s : sessions) EXPECT_TRUE(s->Flush(std::chrono::seconds(30)));
  EXPECT_EQ(replicas[1]->WaitExit(std::chrono::seconds(15)), 0) << "the drained replica exits cleanly";
  const std::vector<std::string> at_end = replica_of();
  const double decoded_r2 = Metric(metrics_ports[2], "pointcull_frames_decoded_total");
  const double resumed_r2 = Metric(metrics_ports[2], "pointcull_sessions_started_total{resumed=\"true\"}");

  std::uint64_t results = 0, lost = 0, killed_sessions = 0, drained_sessions = 0;
  for (int s = 0; s < kSessions; ++s) {
    const auto i = static_cast<std::size_t>(s);
    SessionLog& log = *logs[i];
    std::lock_guard<std::mutex> lock(log.mu);
    const SessionCounters c = sessions[i]->counters();
    std::uint64_t answered = 0;
    for (const auto& [sequence, n] : log.results) {
      EXPECT_EQ(n, 1) << "robot " << s << " frame " << sequence << " got " << n << " results";
      EXPECT_EQ(log.lost.count(sequence), 0U) << "robot " << s << " frame " << sequence << " answered and lost";
      ++answered;
    }
    // Every transmitted frame: one result or reported lost (queued frames dropped for congestion
    // before they were sent are counted apart).
    EXPECT_EQ(answered + log.lost.size() + c.congestion_dropped, log.queued) << "robot " << s;
    EXPECT_EQ(sessions[i]->session_id(), ids[i]) << "robot " << s << " resumed its session";
    // The robot starts at the server's initial threshold; a resume elsewhere keeps the threshold
    // the robot echoes, so no replica ever overrides it at a (re)start.
    EXPECT_EQ(log.session_start_updates, 0) << "robot " << s << " did not resume with its threshold";
    results += answered;
    lost += log.lost.size();
    // Every stream end was reported, none failed the session: a killed or draining replica is
    // something a session outlives.
    EXPECT_FALSE(sessions[i]->failed()) << "robot " << s;
    for (const SessionError& e : log.errors) EXPECT_TRUE(e.will_retry) << "robot " << s << ": " << e.ToString();
    if (c.reconnects == 0) {
      EXPECT_TRUE(log.errors.empty()) << "robot " << s << " never reconnected: " << log.errors.front().ToString();
    }
    if (before_kill[i] == "replica-0") {
      EXPECT_FALSE(log.errors.empty()) << "robot " << s << ": the kill was reported";
    }
    if (after_kill[i] == "replica-1") {
      const bool drain_reported = std::any_of(log.errors.begin(), log.errors.end(), [](const SessionError& e) {
        return e.code == StreamCode::kUnavailable && e.message.find("draining") != std::string::npos;
      });
      EXPECT_TRUE(drain_reported) << "robot " << s << ": UNAVAILABLE from the draining replica was reported";
    }
    if (before_kill[i] == "replica-0") {
      ++killed_sessions;
      EXPECT_NE(after_kill[i], "replica-0") << "robot " << s << " moved off the killed replica";
      EXPECT_GE(reconnects_after_kill[i], 1U);
    } else {
      EXPECT_EQ(reconnects_after_kill[i], 0U) << "robot " << s << " on " << before_kill[i] << " was disturbed by the kill";
    }
    if (after_kill[i] == "replica-1") {
      ++drained_sessions;
      EXPECT_TRUE(log.lost.empty()) << "robot " << s << " lost frames in the drain";
      EXPECT_EQ(at_end[i], "replica-2") << "robot " << s << " moved to the last replica";
    }
    if (before_kill[i] != "replica-0") {
      EXPECT_TRUE(log.lost.empty()) << "robot " << s;
    }
  }
  EXPECT_GE(killed_sessions, 5U);
  EXPECT_GE(drained_sessions, 5U);
  EXPECT_GE(resumed_r2, 1) << "sessions resumed on the surviving replica";
  for (auto& s : sessions) s->Stop();

  const double killed_window = std::chrono::duration<double>(killed_at - started).count();
  std::printf("throughput: replica-0 %.1f frames/s (until killed at %.1f s), replica-1 %.1f frames/s (until drained "
              "at 6 s), replica-2 %.1f frames/s; overall %.1f frames/s answered over %.1f s, %llu lost of %llu\n",
              decoded_before[0] / 2.5, killed_window, decoded_r1 / 6.0, decoded_r2 / run_seconds, results / run_seconds,
              run_seconds, static_cast<unsigned long long>(lost), static_cast<unsigned long long>(results + lost));
  std::printf("sessions at 2.5 s: %.0f / %.0f / %.0f; moved by the kill: %llu; drained: %llu\n", started_on[0],
              started_on[1], started_on[2], static_cast<unsigned long long>(killed_sessions),
              static_cast<unsigned long long>(drained_sessions));
  nginx.Signal(SIGTERM);
  nginx.WaitExit(std::chrono::seconds(5));
  replicas[2]->Signal(SIGTERM);
  replicas[2]->WaitExit(std::chrono::seconds(15));
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}

}  // namespace
}  // namespace pointcull::testing
