// pointcull-sim-bench: time to render one simulated VGA frame, per set and for training views.
// Target: under 50 ms a frame on one core. Prints a table; exits 1 when the target is missed.
//   pointcull-sim-bench [--frames N]
#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "flags/flag_table.h"
#include "bench/bench_support.h"
#include "sim/simulation.h"

int main(int argc, char** argv) {
  int frames = 31;
  pointcull::flags::FlagTable flags("pointcull-sim-bench",
                                    "usage: pointcull-sim-bench [--frames N]\n"
                                    "Times the rendering of simulated VGA frames, per set and for training views;\n"
                                    "exits 1 when the median is 50 ms a frame or more.\n");
  flags.Int("frames", &frames, 1, 10000, "frames rendered per capture (at most the capture's own)");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  using pointcull::sim::Capture;
  std::vector<Capture> captures = {pointcull::sim::TestRunCapture(pointcull::sim::ObjectSet::kA),
                                   pointcull::sim::TestRunCapture(pointcull::sim::ObjectSet::kB),
                                   pointcull::sim::TestRunCapture(pointcull::sim::ObjectSet::kC),
                                   pointcull::sim::TrainingCaptures(frames)[2]};
  std::printf("%-14s %7s %9s %9s %9s\n", "capture", "frames", "median_ms", "p90_ms", "max_ms");
  bool ok = true;
  for (const Capture& c : captures) {
    std::vector<double> times;
    const int n = std::min<int>(frames, static_cast<int>(c.poses.size()));
    pointcull::sim::Renderer renderer;
    pointcull::sim::SimFrame frame;
    for (int k = 0; k < n; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      pointcull::sim::RenderCaptureFrame(renderer, c, static_cast<std::size_t>(k), 1, frame);
      times.push_back(pointcull::bench::MsSince(t0));
      if (frame.cloud.size() != 640U * 480U) return 1;
    }
    const double median = pointcull::bench::Percentile(times, 0.5);
    std::printf("%-14s %7d %9.1f %9.1f %9.1f\n", c.name.c_str(), n, median,
                pointcull::bench::Percentile(times, 0.9), pointcull::bench::Percentile(times, 1.0));
    ok = ok && median < 50.0;
  }
  std::printf("target (median < 50 ms a frame): %s\n", ok ? "met" : "MISSED");
  return ok ? 0 : 1;
}
