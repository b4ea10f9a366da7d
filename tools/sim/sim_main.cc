// pointcull-sim: writes simulated Xtion frames with ground truth.
//   pointcull-sim --set A|B|C|train [--frames N] [--laps L] [--seed S] --out DIR [--png FILE]
// Sets: one test run around the set (N frames a lap, speed changes and pauses). train: one
// revolution of N frames around each of the six objects alone, in DIR/<class>/.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "tools/sim/ground_truth.h"
#include "tools/sim/png_writer.h"
#include "tools/sim/simulation.h"

namespace {

void Usage() {
  std::printf(
      "usage: pointcull-sim --set A|B|C|train --out DIR [--frames N] [--laps L] [--seed S]\n"
      "                     [--png FILE] [--no-noise]\n"
      "  --set     A (box, coffee can, shoe), B (coffee can, water heater, paper roll, shuttle),\n"
      "            C (all six, close together), or train (one revolution around each object)\n"
      "  --frames  frames per lap (sets, default 31) or per revolution (train, default 36)\n"
      "  --laps    laps around the set (default 1)\n"
      "  --seed    noise seed (default 1); the same seed gives the same frames\n"
      "  --out     directory for frame_NNNN.pcd (label = object id) + frame_NNNN.txt\n"
      "  --png     also write the first frame's colour and label images side by side\n");
}

}  // namespace

int main(int argc, char** argv) {
  std::string set, out, png;
  int frames = 0, laps = 1;
  std::uint64_t seed = 1;
  bool noise = true;
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&]() -> std::string { return i + 1 < argc ? argv[++i] : ""; };
    if (f == "--help" || f == "-h") {
      Usage();
      return 0;
    } else if (f == "--set") {
      set = value();
    } else if (f == "--out") {
      out = value();
    } else if (f == "--png") {
      png = value();
    } else if (f == "--frames") {
      frames = std::atoi(value().c_str());
    } else if (f == "--laps") {
      laps = std::atoi(value().c_str());
    } else if (f == "--seed") {
      seed = std::strtoull(value().c_str(), nullptr, 10);
    } else if (f == "--no-noise") {
      noise = false;
    } else {
      std::fprintf(stderr, "pointcull-sim: unknown argument '%s'\n", f.c_str());
      Usage();
      return 2;
    }
  }
  if (set.empty() || out.empty() || laps < 1 || frames < 0) {
    Usage();
    return 2;
  }
  pointcull::sim::SensorModel sensor;
  sensor.noise = noise;
  std::vector<pointcull::sim::Capture> captures;
  if (set == "train") {
    captures = pointcull::sim::TrainingCaptures(frames > 0 ? frames : 36);
  } else if (auto s = pointcull::sim::ParseSet(set)) {
    captures = {pointcull::sim::TestRunCapture(*s, laps, frames > 0 ? frames : 31)};
  } else {
    std::fprintf(stderr, "pointcull-sim: unknown set '%s'\n", set.c_str());
    return 2;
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
