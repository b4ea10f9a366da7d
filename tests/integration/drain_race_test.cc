// Robots that connect while a replica drains (SIGTERM during a rollout, with the balancer still
// sending new streams for a moment). The drain visits every open stream while new streams take
// their place in the session limits: if either side held its own lock while calling into the
// other, the replica would hang in its drain and never exit. Each round here runs against a real
// server on loopback; the rounds run in a child process with a watchdog, so a hang fails the test
// instead of hanging the suite.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "support/test_server.h"

namespace pointcull::testing {
namespace {

constexpr int kRounds = 25;
constexpr int kIdleSessions = 150;   // a long drain pass: every one of them is visited
constexpr int kConnectingRobots = 6;  // open streams and send SessionStart in a loop
constexpr unsigned kWatchdogSeconds = 120;

// One round: idle sessions, robots connecting in a loop, and a drain in the middle of it.
// Returns the number of streams the connecting robots had admitted (the test needs some).
int DrainWhileRobotsConnect(int round) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.worker_threads = 2;
  TestServer server(config);
  std::vector<std::unique_ptr<v1::ClassifierService::Stub>> stubs;
  std::vector<std::unique_ptr<TestStream>> idle;
  for (int i = 0; i < kIdleSessions; ++i) {
    if (i % 25 == 0) stubs.push_back(server.NewStub());
    idle.push_back(std::make_unique<TestStream>(*stubs.back()));
    if (!idle.back()->Start("idle-" + std::to_string(i))) return -1;
  }
  std::atomic<bool> stop{false};
  std::atomic<int> admitted{0};
  std::vector<std::thread> robots;
  for (int r = 0; r < kConnectingRobots; ++r) {
    robots.emplace_back([&, r] {
      auto stub = server.NewStub();
      for (int k = 0; !stop.load(); ++k) {
        TestStream stream(*stub);
        if (stream.Start("robot-" + std::to_string(r) + "-" + std::to_string(k % 3))) ++admitted;
      }
    });
  }
  // Let the connecting robots get going, then drain with their starts in flight; the delay moves
  // a little each round so the drain meets the starts at different points.
  std::this_thread::sleep_for(std::chrono::milliseconds(40 + (round * 7) % 30));
  server.server().Shutdown(std::chrono::seconds(3));
  stop = true;
  for (std::thread& t : robots) t.join();
  return admitted.load();
}

void RunRoundsUnderAWatchdog() {
  alarm(kWatchdogSeconds);  // SIGALRM ends the child: a hung drain shows as a signal, not a pass
  int admitted = 0;
  for (int round = 0; round < kRounds; ++round) {
    const int n = DrainWhileRobotsConnect(round);
    if (n < 0) {
      std::fprintf(stderr, "round %d: an idle session was not admitted\n", round);
      std::_Exit(3);
    }
    admitted += n;
  }
  // The robots must have been connecting for real, or the test proves nothing.
  std::_Exit(admitted > kRounds ? 0 : 4);
}

TEST(DrainTest, RobotsConnectingDuringADrainNeverHangTheReplica) {
  // "threadsafe": the child re-runs this test alone in a fresh process (the suite has threads).
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(RunRoundsUnderAWatchdog(), ::testing::ExitedWithCode(0), "")
      << "a drain with robots connecting hung (killed by the " << kWatchdogSeconds
      << " s watchdog: SIGALRM) or the rounds did not run";
}

}  // namespace
}  // namespace pointcull::testing
