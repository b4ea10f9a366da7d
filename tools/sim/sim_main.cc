// pointcull-sim: writes simulated Xtion frames with ground truth (flags: kAbout and the table).
#include <chrono>
#include <cstdio>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>

#include "flags/flag_table.h"
#include "sim/ground_truth.h"
#include "sim/png_writer.h"
#include "sim/simulation.h"

namespace {

constexpr const char* kAbout =
    "usage: pointcull-sim --set A|B|C|train --out DIR [--frames N] [--laps L] [--seed S]\n"
    "                     [--png FILE] [--no-noise]\n"
    "Writes simulated Xtion frames with ground truth: a test run around an object set (N frames\n"
    "a lap, speed changes and pauses), or train: one revolution of N frames around each of the six\n"
    "objects alone, in DIR/<class>/.\n";

}  // namespace

int main(int argc, char** argv) {
  std::string set, out, png;
  int frames = 0;  // 0: the set's own (31 a lap, 36 a revolution)
  int laps = 1;
  std::uint64_t seed = 1;
  bool no_noise = false;
  pointcull::flags::FlagTable flags("pointcull-sim", kAbout);
  flags.Choice("set", &set, {"A", "B", "C", "train"},
               "A (box, coffee can, shoe), B (coffee can, water heater, paper roll, shuttle),\n"
               "C (all six, close together), or train (one revolution around each object)")
      .Required();
  flags.String("out", &out, "directory for frame_NNNN.pcd (label = object id) + frame_NNNN.txt")
      .ValueName("DIR")
      .Required();
  flags.Int("frames", &frames, 1, 10000, "frames per lap (sets) or per revolution (train)")
      .DefaultText("31 (sets), 36 (train)");
  flags.Int("laps", &laps, 1, 1000, "laps around the set").ValueName("L");
  flags.Int("seed", &seed, std::uint64_t{0}, std::numeric_limits<std::uint64_t>::max(),
            "noise seed; the same seed gives the same frames")
      .ValueName("S");
  flags.String("png", &png, "also write the first frame's colour and label images side by side").ValueName("FILE");
  flags.Switch("no-noise", &no_noise, "render without sensor noise");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  pointcull::sim::SensorModel sensor;
  sensor.noise = !no_noise;
  std::vector<pointcull::sim::Capture> captures;
  if (set == "train") {
    captures = pointcull::sim::TrainingCaptures(frames > 0 ? frames : 36);
  } else {
    captures = {pointcull::sim::TestRunCapture(*pointcull::sim::ParseSet(set), laps, frames > 0 ? frames : 31)};
  }
  const auto start = std::chrono::steady_clock::now();
  int written = 0;
  pointcull::sim::Renderer renderer(sensor);
  pointcull::sim::SimFrame frame;
  for (const auto& capture : captures) {
    const std::filesystem::path dir =
        captures.size() > 1 ? std::filesystem::path(out) / capture.name : std::filesystem::path(out);
    std::filesystem::create_directories(dir);
    for (std::size_t k = 0; k < capture.poses.size(); ++k) {
      pointcull::sim::RenderCaptureFrame(renderer, capture, k, seed, frame);
      char name[32];
      std::snprintf(name, sizeof(name), "frame_%04zu.pcd", k);
      if (auto s = pointcull::sim::WriteSimFrame((dir / name).string(), capture.scene, frame); !s.ok()) {
        std::fprintf(stderr, "pointcull-sim: %s\n", s.ToString().c_str());
        return 1;
      }
      if (!png.empty() && written == 0) {
        if (auto s = pointcull::sim::WriteFramePng(png, frame, 2); !s.ok()) {
          std::fprintf(stderr, "pointcull-sim: %s\n", s.ToString().c_str());
          return 1;
        }
      }
      ++written;
    }
    std::printf("%s: %zu frames in %s\n", capture.name.c_str(), capture.poses.size(),
                dir.string().c_str());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("wrote %d frames in %.1f s\n", written, s);
  return 0;
}
