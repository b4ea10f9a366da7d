// pointcull-helper-bench: what a fresh decoder helper costs, forked from the decoding process
// itself or by the decoder launcher, as that process grows (a server's model, queues and buffers;
// a fuzzer's corpus). Each configuration runs in its own child process (forked before any thread,
// so the launcher can start there first, as in pointcull-server) holding BALLAST MB of touched
// heap; it decodes one Draco frame per helper (idle_decoder_helpers = 0, so every frame is a new
// helper) and, for reference, the same frames on one reused helper.
//   pointcull-helper-bench [--frames N] [--ballast-mb 0,256,1024]
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"
#include "flags/flag_table.h"
#include "bench/bench_support.h"

namespace {

using pointcull::bench::Percentile;
using Clock = std::chrono::steady_clock;

struct Row {
  double fresh_p50_ms, fresh_p99_ms, reused_p50_ms;
  int failures;
};

std::vector<std::uint8_t> DracoFrame() {
  pointcull::PointCloud cloud;
  for (int i = 0; i < 3000; ++i) {
    cloud.points.push_back({0.001F * static_cast<float>(i % 60), 0.001F * static_cast<float>(i / 60), 1.5F, 90,
                            static_cast<std::uint8_t>(i), 30, 255});
  }
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  pointcull::EncodeOptions options;
  options.codec = pointcull::Codec::kDraco;
  return *pointcull::EncodePayload(cloud, options);
}

// Runs in the configuration's child.
Row Measure(bool launcher, std::size_t ballast_mb, int frames) {
  if (launcher && !pointcull::sandbox::StartDecoderLauncher().ok()) std::exit(3);
  std::vector<char> ballast(ballast_mb << 20);
  for (std::size_t i = 0; i < ballast.size(); i += 4096) ballast[i] = static_cast<char>(i);  // resident
  const std::vector<std::uint8_t> frame = DracoFrame();
  Row row{0, 0, 0, 0};
  auto time_frames = [&](std::uint32_t idle, std::uint64_t key) {
    pointcull::sandbox::SandboxLimits sandbox;
    sandbox.idle_helpers = idle;
    std::vector<double> ms;
    for (int i = 0; i < frames; ++i) {
      const auto start = Clock::now();
      if (!pointcull::sandbox::DecodeUntrustedPayload(frame, pointcull::DecodeLimits{}, sandbox, key).ok()) ++row.failures;
      ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - start).count());
    }
    pointcull::sandbox::RetireDecoderHelpers(key);
    return ms;
  };
  const std::vector<double> fresh = time_frames(0, 1);
  row.fresh_p50_ms = Percentile(fresh, 0.5);
  row.fresh_p99_ms = Percentile(fresh, 0.99);
  row.reused_p50_ms = Percentile(time_frames(4, 2), 0.5);
  asm volatile("" : : "r"(ballast.data()) : "memory");  // the ballast lives to the end
  return row;
}

}  // namespace

int main(int argc, char** argv) {
  int frames = 200;
  std::vector<std::size_t> ballasts = {0, 256, 1024};
  pointcull::flags::FlagTable flags("pointcull-helper-bench",
                                    "usage: pointcull-helper-bench [--frames N] [--ballast-mb 0,256,1024]\n"
                                    "Times a fresh Draco decoder helper, forked by the decoding process itself and\n"
                                    "by the decoder launcher, as that process holds more heap.\n");
  flags.Int("frames", &frames, 1, 100000, "Draco frames decoded per row");
  flags.IntList("ballast-mb", &ballasts, std::size_t{0}, std::size_t{65536},
                "touched heap the decoding process holds, MB (one pair of rows each)")
      .ValueName("MB,...");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  std::printf("one Draco frame (3,000 points) per fresh helper, %d frames per row\n\n", frames);
  std::printf("| helpers forked by | process heap | fresh helper + decode p50 | p99 | reused helper p50 | failed |\n");
  std::printf("| --- | --- | --- | --- | --- | --- |\n");
  for (std::size_t ballast : ballasts) {
    for (bool launcher : {false, true}) {
      int fds[2];
      if (pipe(fds) != 0) return 1;
      const pid_t child = fork();
      if (child == 0) {
        close(fds[0]);
        const Row row = Measure(launcher, ballast, frames);
        const bool written = write(fds[1], &row, sizeof(row)) == static_cast<ssize_t>(sizeof(row));
        _exit(written ? 0 : 1);
      }
      close(fds[1]);
      Row row{};
      const bool read_ok = read(fds[0], &row, sizeof(row)) == static_cast<ssize_t>(sizeof(row));
      close(fds[0]);
      int wstatus = 0;
      waitpid(child, &wstatus, 0);
      if (!read_ok) {
        std::fprintf(stderr, "pointcull-helper-bench: the %s row failed (wait status %d)\n",
                     launcher ? "launcher" : "direct", wstatus);
        return 1;
      }
      std::printf("| %s | %zu MB | %.2f ms | %.2f ms | %.3f ms | %d |\n", launcher ? "the launcher" : "the process itself",
                  ballast, row.fresh_p50_ms, row.fresh_p99_ms, row.reused_p50_ms, row.failures);
    }
  }
  return 0;
}
