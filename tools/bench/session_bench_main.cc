// pointcull-session-bench: how long Session::Submit() takes on the sensor thread when the server is
// fast and when it is slow (it must not wait for the network), with the drops that follow.
// Starts an in-process pointcull server on loopback; frames are simulated set A views.
//   pointcull-session-bench [--frames N] [--delay-ms D]
#include <cstdio>
#include <string>
#include <vector>

#include "pointcull/session.h"
#include "flags/flag_table.h"
#include "grpc/grpc_server.h"
#include "bench/bench_support.h"
#include "sim/simulation.h"

int main(int argc, char** argv) {
  int frames = 120;
  std::vector<unsigned> delays = {0, 100};
  pointcull::flags::FlagTable flags("pointcull-session-bench",
                                    "usage: pointcull-session-bench [--frames N] [--delay-ms D]\n"
                                    "Times Session::Submit() on the sensor thread against an in-process server\n"
                                    "that answers after each delay in turn, with the frames dropped meanwhile.\n");
  flags.Int("frames", &frames, 10, 100000, "frames submitted per delay");
  flags.IntList("delay-ms", &delays, 0u, 60000u, "the server's delay before each frame, ms (one run each)")
      .ValueName("D,...");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  // Pre-render the frames so the loop measures Submit() alone.
  const auto lap = pointcull::sim::TestRunCapture(pointcull::sim::ObjectSet::kA);
  std::vector<pointcull::PointCloud> clouds;
  pointcull::sim::Renderer renderer;
  pointcull::sim::SimFrame frame;
  for (std::size_t k = 0; k < lap.poses.size(); ++k) {
    pointcull::sim::RenderCaptureFrame(renderer, lap, k, 1, frame);
    clouds.push_back(frame.cloud);
  }
  std::printf("%-14s %7s %9s %9s %9s %8s %8s %8s\n", "server delay", "frames", "median_ms", "p99_ms",
              "max_ms", "sent", "dropped", "answered");
  for (unsigned delay : delays) {
    pointcull::service::ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.metrics_listen.clear();
    config.debug_frame_delay_ms = delay;
    auto server = pointcull::service::GrpcServer::Start(config);
    if (!server.ok()) return 1;
    pointcull::SessionOptions options;
    options.target = "127.0.0.1:" + std::to_string((*server)->port());
    options.robot_id = "bench";
    options.culler.policy.mode = pointcull::CullMode::kSendAll;  // every frame goes to the queue
    options.max_queued_frames = 4;
    auto session = pointcull::Session::Start(options);
    if (!session.ok()) return 1;
    (*session)->Flush(std::chrono::seconds(5));
    std::vector<double> times;
    for (int k = 0; k < frames; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      (*session)->Submit(clouds[static_cast<std::size_t>(k) % clouds.size()]);
      times.push_back(pointcull::bench::MsSince(t0));
    }
    (*session)->Flush(std::chrono::seconds(60));
    (*session)->Stop();
    const auto c = (*session)->counters();
    std::printf("%-11u ms %7d %9.2f %9.2f %9.2f %8llu %8llu %8llu\n", delay, frames,
                pointcull::bench::Percentile(times, 0.5), pointcull::bench::Percentile(times, 0.99),
                pointcull::bench::Percentile(times, 1.0), static_cast<unsigned long long>(c.sent),
                static_cast<unsigned long long>(c.congestion_dropped),
                static_cast<unsigned long long>(c.acknowledged));
    (*server)->Shutdown(std::chrono::milliseconds(500));
    (*server)->Wait();
  }
  return 0;
}
