// Overload without collapse, on a real server on loopback: past its capacity a replica answers
// frames it cannot serve in time with FRAME_ERROR_OVERLOADED at once and in order (never a lost
// frame, never a label a second late), tells balancers it is saturated through its health, and the
// SDK sends less and counts the shed frames as congestion drops, not losses.
// "Slow" here is the server's testing aid (--debug-frame-delay-ms: every frame takes that long),
// so the overload does not depend on how fast this machine is.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "health/health_check.h"
#include "pointcull/codec.h"
#include "pointcull/session.h"
#include "sim/synthetic_scene.h"
#include "support/test_deadlines.h"
#include "support/test_server.h"

namespace pointcull::testing {
namespace {

using namespace std::chrono_literals;

PointCloud SmallCloud(int index = 0) {
  sim::SyntheticSceneOptions options;
  options.points_per_m2 = 3000;
  return sim::MakeSyntheticTabletop(index, options);
}

std::vector<std::uint8_t> RawPayload(const PointCloud& cloud) {
  auto payload = EncodePayload(cloud, EncodeOptions{.codec = Codec::kRaw});
  EXPECT_TRUE(payload.ok());
  return payload.ok() ? *payload : std::vector<std::uint8_t>{};
}

service::ServerConfig SlowServer(std::uint32_t frame_ms, std::uint32_t budget_ms) {
  service::ServerConfig config = TestServer::DefaultConfig();
  config.worker_threads = 1;
  config.debug_frame_delay_ms = frame_ms;
  config.queue_budget_ms = budget_ms;
  config.max_frames_per_second = 0;
  return config;
}

// Two robots, one worker that takes 60 ms a frame and a 20 ms budget: a frame that waits for the
// other robot's frame is too late and is shed when the worker reaches it, cheaply; each robot's
// answers stay in order and none is missing.
TEST(OverloadTest, AFrameOverTheQueueBudgetIsAnsweredOverloadedInOrderAndTheSessionGoesOn) {
  TestServer server(SlowServer(60, 20));
  auto stub = server.NewStub();
  TestStream a(*stub), b(*stub);
  ASSERT_TRUE(a.Start("robot-a"));
  ASSERT_TRUE(b.Start("robot-b"));
  const PointCloud cloud = SmallCloud();
  const auto points = static_cast<std::uint32_t>(cloud.size());
  const std::vector<std::uint8_t> payload = RawPayload(cloud);
  for (std::uint64_t k = 1; k <= 3; ++k) {
    ASSERT_TRUE(a.SendFrame(k, Codec::kRaw, payload, points));
    ASSERT_TRUE(b.SendFrame(k, Codec::kRaw, payload, points));
  }
  int ok = 0, shed = 0;
  for (TestStream* s : {&a, &b}) {
    for (std::uint64_t k = 1; k <= 3; ++k) {
      v1::FrameResult r;
      ASSERT_TRUE(s->ReadResult(&r));
      EXPECT_EQ(r.sequence(), k) << "answers stay in frame order";
      if (!r.has_error()) {
        ++ok;
        EXPECT_GT(r.objects_size(), 0);
        continue;
      }
      ++shed;
      EXPECT_EQ(r.error().code(), v1::FRAME_ERROR_OVERLOADED) << r.error().message();
      EXPECT_NE(r.error().message().find("over this replica's 20 ms budget"), std::string::npos) << r.error().message();
      EXPECT_EQ(r.objects_size(), 0);
      EXPECT_LT(r.timings().decode_us() + r.timings().segment_us(), 1000U) << "a shed frame is not processed";
    }
  }
  EXPECT_GE(ok, 1);
  EXPECT_GE(shed, 2);
  // The sessions go on: a frame sent once the worker is free is served.
  ASSERT_TRUE(b.SendFrame(4, Codec::kRaw, payload, points));
  v1::FrameResult fresh;
  ASSERT_TRUE(b.ReadResult(&fresh));
  EXPECT_FALSE(fresh.has_error()) << fresh.error().message();
  EXPECT_GT(fresh.objects_size(), 0);
  for (TestStream* s : {&a, &b}) EXPECT_TRUE(s->Finish().ok());
}

// A burst past the replica's bound of waiting frames is refused as it arrives: answered in its
// turn, without waiting for a worker.
TEST(OverloadTest, FramesBeyondTheWaitingBoundAreRefusedOnArrival) {
  service::ServerConfig config = SlowServer(300, kTestQueueBudgetMs);
  config.max_waiting_frames = 2;
  config.max_in_flight_frames = 16;  // read the whole burst at once
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-bursting"));
  const PointCloud cloud = SmallCloud(1);
  const auto points = static_cast<std::uint32_t>(cloud.size());
  const std::vector<std::uint8_t> payload = RawPayload(cloud);
  for (std::uint64_t k = 1; k <= 8; ++k) ASSERT_TRUE(stream.SendFrame(k, Codec::kRaw, payload, points));
  int ok = 0, refused = 0;
  for (std::uint64_t k = 1; k <= 8; ++k) {
    v1::FrameResult r;
    ASSERT_TRUE(stream.ReadResult(&r));
    EXPECT_EQ(r.sequence(), k);
    if (!r.has_error()) {
      ++ok;
    } else {
      ++refused;
      EXPECT_EQ(r.error().code(), v1::FRAME_ERROR_OVERLOADED);
      EXPECT_NE(r.error().message().find("its bound"), std::string::npos) << r.error().message();
    }
  }
  // The first two always find room (the first may still be waiting for the worker when the
  // second arrives); what arrives while two wait is refused (one arriving after a worker took one
  // finds room again).
  EXPECT_GE(ok, 2);
  EXPECT_GE(refused, 3);
  EXPECT_TRUE(stream.Finish().ok());
}

// Robots that keep a one-worker replica shedding for seconds: its classifier health turns
// NOT_SERVING (balancers and readiness probes send new sessions elsewhere) while its liveness stays
// SERVING, and it comes back once the load is gone.
TEST(OverloadTest, ASaturatedReplicaReportsNotServingForNewSessionsAndRecovers) {
  TestServer server(SlowServer(25, 5));
  const std::string service = "pointcull.v1.ClassifierService";
  ASSERT_EQ(health::CheckHealth(server.address(), service), health::Serving::kServing);
  std::atomic<bool> stop{false};
  std::vector<std::thread> robots;
  for (int r = 0; r < 3; ++r) {
    robots.emplace_back([&, r] {
      auto stub = server.NewStub();
      TestStream stream(*stub);
      if (!stream.Start("robot-saturating-" + std::to_string(r))) return;
      const PointCloud cloud = SmallCloud(r);
      const std::vector<std::uint8_t> payload = RawPayload(cloud);
      // One frame in flight per robot: three robots still keep one worker's queue over budget.
      for (std::uint64_t k = 1; !stop; ++k) {
        v1::FrameResult result;
        if (!stream.SendFrame(k, Codec::kRaw, payload, static_cast<std::uint32_t>(cloud.size())) ||
            !stream.ReadResult(&result)) {
          break;
        }
        std::this_thread::sleep_for(2ms);
      }
      (void)stream.Finish();
    });
  }
  bool went_not_serving = false;
  for (int i = 0; i < 100 && !went_not_serving; ++i) {
    std::this_thread::sleep_for(100ms);
    went_not_serving = health::CheckHealth(server.address(), service) == health::Serving::kNotServing;
  }
  EXPECT_TRUE(went_not_serving) << "10 s of shedding and the classifier still reports SERVING";
  EXPECT_EQ(health::CheckHealth(server.address(), ""), health::Serving::kServing) << "a busy replica is alive";
  stop = true;
  for (auto& t : robots) t.join();
  bool recovered = false;
  for (int i = 0; i < 100 && !recovered; ++i) {
    std::this_thread::sleep_for(100ms);
    recovered = health::CheckHealth(server.address(), service) == health::Serving::kServing;
  }
  EXPECT_TRUE(recovered);
}

// The SDK against a replica it overloads: shed frames come back as results with kOverloaded and
// count as congestion drops, never as lost; the window closes down from its maximum.
TEST(OverloadTest, TheSdkCountsShedFramesAsCongestionDropsAndNarrowsItsWindow) {
  TestServer server(SlowServer(20, 5));
  std::vector<std::unique_ptr<Session>> sessions;
  std::atomic<int> lost_callbacks{0}, overloaded{0};
  std::atomic<std::uint32_t> least_window{1000};
  for (int r = 0; r < 3; ++r) {
    SessionOptions options;
    options.target = server.address();
    options.robot_id = "robot-sdk-overload-" + std::to_string(r);
    options.culler.policy.mode = CullMode::kSendAll;
    options.culler.encode.codec = Codec::kRaw;
    auto session = Session::Start(options);
    ASSERT_TRUE(session.ok()) << session.status().ToString();
    (*session)->OnFrameLost([&](std::uint64_t) { ++lost_callbacks; });
    (*session)->OnResult([&](const FrameResultInfo& info) {
      if (info.error.code() == ErrorCode::kOverloaded) ++overloaded;
    });
    sessions.push_back(std::move(session).value());
  }
  for (int k = 0; k < 40; ++k) {
    for (int r = 0; r < 3; ++r) {
      (void)sessions[static_cast<std::size_t>(r)]->Submit(SmallCloud(r));
      const std::uint32_t w = sessions[static_cast<std::size_t>(r)]->counters().window;
      std::uint32_t seen = least_window;
      while (w < seen && !least_window.compare_exchange_weak(seen, w)) {
      }
    }
    std::this_thread::sleep_for(5ms);
  }
  std::uint64_t shed = 0, dropped = 0;
  for (auto& s : sessions) {
    ASSERT_TRUE(s->Flush(60s));
    const SessionCounters c = s->counters();
    EXPECT_EQ(c.lost, 0U) << "a shed frame is answered, not lost";
    EXPECT_EQ(c.acknowledged + c.shed, c.sent) << "each frame sent is answered: with labels, or shed";
    EXPECT_GE(c.congestion_dropped, c.shed);
    shed += c.shed;
    dropped += c.congestion_dropped;
    s->Stop();
  }
  EXPECT_GT(shed, 0U) << "the replica never shed: the test did not overload it";
  EXPECT_EQ(shed, static_cast<std::uint64_t>(overloaded.load()));
  EXPECT_EQ(lost_callbacks, 0);
  EXPECT_LT(least_window.load(), 8U) << "the window never closed below its maximum";
}

// A Draco robot on a replica whose cores other work keeps at 100 %: its helper gets a fraction of
// a core, so a legitimate frame takes longer on the wall clock than the codec's deadline — and is
// still decoded, not called corrupt, because the deadline is the helper's CPU time (a hostile
// frame that spins is still cut by it, and one that hangs by the 4x wall-clock cap: the deadline
// tests and fuzzers cover those).
TEST(OverloadTest, ADracoFrameOnAReplicaAtFullCpuIsDecodedNotCalledCorrupt) {
  sim::SyntheticSceneOptions dense;
  dense.points_per_m2 = 60000;
  const PointCloud cloud = sim::MakeSyntheticTabletop(3, dense);
  auto payload = EncodePayload(cloud, EncodeOptions{.codec = Codec::kDraco});
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  // What decoding costs here, unloaded (in this process: no helper, no IPC).
  double decode_ms = 1e9;
  for (int i = 0; i < 5; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    auto decoded = DecodePayload(*payload, DecodeLimits{});
    ASSERT_TRUE(decoded.ok());
    decode_ms = std::min(decode_ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  service::ServerConfig config = TestServer::DefaultConfig();
  config.worker_threads = 1;
  // Eight times what it costs unloaded (production: 250 ms for a frame that costs ~10): a helper
  // beside busy threads spends up to four times the CPU time (measured here: a hyperthread sibling
  // busy, caches cold), and on the wall clock 4 busy threads per core make that five times longer.
  config.draco_timeout_ms = static_cast<std::uint32_t>(std::max(30.0, 8 * decode_ms));
  TestServer server(config);
  auto stub = server.NewStub();
  TestStream stream(*stub);
  ASSERT_TRUE(stream.Start("robot-draco-under-load"));

  std::atomic<bool> stop{false};
  std::vector<std::thread> hogs;
  const unsigned cores = std::max(1U, std::thread::hardware_concurrency());
  for (unsigned h = 0; h < 4 * cores; ++h) {
    hogs.emplace_back([&stop] {
      volatile std::uint64_t x = 0;
      while (!stop.load(std::memory_order_relaxed)) x = x + 1;
    });
  }
  std::uint32_t slowest_decode_us = 0;
  int corrupt = 0;
  for (std::uint64_t k = 1; k <= 8; ++k) {
    ASSERT_TRUE(stream.SendFrame(k, Codec::kDraco, *payload, static_cast<std::uint32_t>(cloud.size())));
    v1::FrameResult r;
    ASSERT_TRUE(stream.ReadResult(&r));
    if (r.has_error()) {
      corrupt += r.error().code() == v1::FRAME_ERROR_CORRUPT ? 1 : 0;
      ADD_FAILURE() << "frame " << k << ": " << r.error().message();
      continue;
    }
    EXPECT_EQ(r.decoded_point_count(), cloud.size());
    slowest_decode_us = std::max(slowest_decode_us, r.timings().decode_us());
  }
  stop = true;
  for (auto& t : hogs) t.join();
  EXPECT_EQ(corrupt, 0);
  EXPECT_GT(slowest_decode_us, config.draco_timeout_ms * 1000U)
      << "the decodes never took longer than the deadline on the wall clock (" << decode_ms
      << " ms unloaded): the load did not slow them, and the test proved nothing";
  EXPECT_TRUE(stream.Finish().ok());
}

}  // namespace
}  // namespace pointcull::testing
