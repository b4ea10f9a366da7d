// pointcull-bench: the paper's Table I through the real stack (simulator -> SDK session with culler
// and codec -> gRPC -> server pipeline and Algorithm 2 -> threshold updates back), for object sets
// A, B and C, several seeds and five policies on the same frames; or, with --replay, on a
// directory of recorded PCD frames. Writes CSV files and PNG plots.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"
#include "pointcull/pcd_io.h"
#include "flags/flag_table.h"
#include "grpc/grpc_server.h"
#include "bench/bench_support.h"
#include "paper_bench/policy_run.h"
#include "paper_bench/table_report.h"
#include "sim/simulation.h"

namespace {

using namespace pointcull;
using namespace pointcull::paper_bench;

struct Args {
  std::vector<std::string> sets = {"A", "B", "C"};
  int seeds = 3;
  int first_seed = 1;
  int frames_per_lap = 31;
  std::string out = "pointcull-bench-out";
  std::string target;  // empty: an in-process server on a loopback port
  std::string replay;
  double initial_threshold = 0.02;
  double threshold_delta = -1, threshold_max = -1;  // < 0: the server's defaults
  ObjectGuardOptions object_guard;
  bool progress = true;
};

constexpr const char* kAbout =
    "usage: pointcull-bench [--sets A,B,C] [--seeds N] [--first-seed K] [--frames-per-lap N] [--out DIR]\n"
    "                       [--target HOST:PORT] [--initial-threshold NATS] [--no-progress]\n"
    "                       [--threshold-delta NATS] [--threshold-max NATS] (in-process server)\n"
    "                       [--object-link M] [--object-min-points N] (paper_loop's object guard)\n"
    "       pointcull-bench --replay DIR [--out DIR] [--target HOST:PORT]\n"
    "Runs six frame-selection policies on the same captured frames through a real\n"
    "pointcull-server (in-process on a loopback port unless --target names one) and\n"
    "prints the paper's Table I per set: frames sent, accuracy (a frame is correct when\n"
    "every object in it carries its true label among the labels in effect), phantom\n"
    "objects per frame (results matching no true object), the share of true objects\n"
    "labelled right, savings and bytes on the wire. Writes DIR/frames.csv, DIR/summary.csv and DIR/set_<S>.png.\n"
    "--replay DIR streams the PCD files of DIR in file-name order instead (no accuracy:\n"
    "no ground truth) and lists the labels of every frame paper_loop sent.\n"
    "Deterministic for a seed: each frame is answered before the next is captured.\n";

// Returns the exit status when the program should stop now (--help, a bad command line).
std::optional<int> Parse(int argc, char** argv, Args& a) {
  flags::FlagTable t("pointcull-bench", kAbout);
  t.EnumList<std::string>("sets", &a.sets, {{"A", "A"}, {"B", "B"}, {"C", "C"}}, "object sets to run")
      .ValueName("SET,...");
  t.Int("seeds", &a.seeds, 1, 1000, "seeds per set (from --first-seed on): each renders its own frames");
  t.Int("first-seed", &a.first_seed, 1, 1000000,
        "the first seed: the targets are scored on seeds 1-3; later ones render frames nothing was tuned on");
  t.Int("frames-per-lap", &a.frames_per_lap, 2, 10000, "frames of the robot's lap around a set");
  t.String("out", &a.out, "directory for the CSV files and plots").ValueName("DIR");
  t.String("target", &a.target, "a running pointcull-server (default: one in process on a loopback port)")
      .ValueName("HOST:PORT");
  t.String("replay", &a.replay, "stream the PCD files of DIR in file-name order instead of simulated sets")
      .ValueName("DIR");
  t.Real("initial-threshold", &a.initial_threshold, 0, 100, "entropy threshold the sessions start with, nats")
      .ValueName("NATS");
  t.Real("threshold-delta", &a.threshold_delta, 0, 100, "the in-process server's Algorithm 2 step, nats")
      .ValueName("NATS")
      .DefaultText("the server's");
  t.Real("threshold-max", &a.threshold_max, 0, 100, "the in-process server's threshold ceiling, nats")
      .ValueName("NATS")
      .DefaultText("the server's");
  t.Real("object-link", &a.object_guard.link_m, 0.001, 1, "paper_loop's object guard: cell edge that links voxels, m")
      .ValueName("M");
  t.Int("object-min-points", &a.object_guard.min_points, 0u, 1000000u,
        "paper_loop's object guard: smallest piece that counts as an object, points");
  bool no_progress = false;
  t.Switch("no-progress", &no_progress, "no progress line on stderr");
  if (auto exit_code = t.ParseCommandLine(argc, argv)) return exit_code;
  a.progress = !no_progress;
  return std::nullopt;
}

std::vector<CapturedFrame> RenderSet(sim::ObjectSet set, int seed, int frames_per_lap) {
  const sim::Capture lap = sim::TestRunCapture(set, 1, frames_per_lap);
  sim::Renderer renderer;
  sim::SimFrame frame;
  std::vector<CapturedFrame> frames;
  for (std::size_t k = 0; k < lap.poses.size(); ++k) {
    sim::RenderCaptureFrame(renderer, lap, k, static_cast<std::uint64_t>(seed), frame);
    frames.push_back(CapturedFrame{std::string(sim::SetName(set)) + "/" + std::to_string(k), frame.cloud, true,
                                   ObjectsInFrame(lap.scene, frame)});
  }
  return frames;
}

Result<std::vector<CapturedFrame>> LoadReplay(const std::string& dir) {
  std::vector<std::filesystem::path> files;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(dir, ec)) {
    if (entry.path().extension() == ".pcd") files.push_back(entry.path());
  }
  if (ec) return Status(ErrorCode::kIo, "cannot list " + dir + ": " + ec.message());
  if (files.empty()) return Status(ErrorCode::kIo, "no .pcd files in " + dir);
  std::sort(files.begin(), files.end());
  std::vector<CapturedFrame> frames;
  for (const auto& f : files) {
    auto cloud = LoadPcd(f.string());
    if (!cloud.ok()) return cloud.status();
    frames.push_back(CapturedFrame{f.filename().string(), std::move(cloud).value(), false, {}});
  }
  return frames;
}

// Every policy over one captured sequence; uniform takes paper_loop's frame count.
bool RunAll(const std::vector<CapturedFrame>& frames, const std::string& label, int seed, const Args& a,
            SetRuns& into) {
  std::size_t paper_sent = 0;
  for (const Policy p : AllPolicies()) {
    RunSettings settings;
    settings.target = a.target;
    settings.robot_id = "bench-" + label + "-" + std::to_string(seed) + "-" + PolicyName(p);
    settings.initial_threshold = a.initial_threshold;
    settings.object_guard = a.object_guard;
    if (p == Policy::kUniform) settings.uniform_choice = UniformChoice(frames.size(), paper_sent);
    if (a.progress) {
      settings.progress = [&](std::size_t done, std::size_t total) {
        std::fprintf(stderr, "\r  set %s seed %d: %-14s %3zu/%zu", label.c_str(), seed, PolicyName(p), done, total);
        std::fflush(stderr);
      };
    }
    auto run = RunPolicy(frames, p, settings);
    if (!run.ok()) {
      std::fprintf(stderr, "\npointcull-bench: %s\n", run.status().ToString().c_str());
      return false;
    }
    if (p == Policy::kPaperLoop) paper_sent = run->sent;
    into.runs.push_back(SetRuns::Run{seed, std::move(run).value()});
  }
  if (a.progress) std::fprintf(stderr, "\r%60s\r", "");
  return true;
}

void PrintLegend() {
  std::printf("policies:\n");
  for (const Policy p : AllPolicies()) std::printf("  %-15s %s\n", PolicyName(p), PolicyDescription(p));
}

// The targets, each with the figures it is judged on.
void PrintTargets(const std::vector<SetRuns>& sets, double seconds) {
  std::printf("\ntargets:\n");
  for (const SetRuns& s : sets) {
    const PolicyTotals all = Totals(s, Policy::kSendAll), loop = Totals(s, Policy::kPaperLoop),
                       ref = Totals(s, Policy::kReferenceRule), uni = Totals(s, Policy::kUniform);
    const double limit = s.set == "C" ? 0.8 : 0.6;
    std::printf("  set %s: paper_loop sends %.0f%% of frames (<= %.0f%%: %s); accuracy %.1f%% vs send_all %.1f%% "
                "(within 2 points: %s)\n",
                s.set.c_str(), 100 * loop.sent_share(), 100 * limit, loop.sent_share() <= limit ? "met" : "MISSED",
                loop.accuracy(), all.accuracy(), loop.accuracy() >= all.accuracy() - 2 ? "met" : "MISSED");
    std::printf("         beats uniform at the same count (%.1f%% vs %.1f%%): %s; beats reference_rule on accuracy "
                "(%.1f%% vs %.1f%%) or frames (%zu vs %zu): %s\n",
                loop.accuracy(), uni.accuracy(), loop.accuracy() > uni.accuracy() ? "yes" : "NO", loop.accuracy(),
                ref.accuracy(), loop.sent, ref.sent,
                loop.accuracy() > ref.accuracy() || loop.sent < ref.sent ? "yes" : "NO");
    const PolicyTotals bare = Totals(s, Policy::kEntropyOnly);
    std::printf("         without the object guard (entropy_only): %.0f%% of frames, accuracy %.1f%%\n",
                100 * bare.sent_share(), bare.accuracy());
    const double ratio = loop.wire_bytes ? loop.raw_per_captured() / loop.wire_per_captured() : 0;
    std::printf("         paper_loop wire bytes per captured frame %.0f, %.0fx fewer than raw (>= 1000x: %s)\n",
                loop.wire_per_captured(), ratio, ratio >= 1000 ? "met" : "MISSED");
    std::printf("         true objects labelled right: send_all %.1f%%, paper_loop %.1f%%\n", all.object_share(),
                loop.object_share());
    if (s.set == "C") {
      // Clutter: result objects where there is no object ("unknown" ones included).
      constexpr double kMaxPhantoms = 0.2;
      std::printf("         paper_loop phantom objects per frame %.2f (<= %.1f: %s); send_all phantom objects per "
                  "frame %.2f (<= %.1f: %s)\n",
                  loop.phantoms_per_frame(), kMaxPhantoms, loop.phantoms_per_frame() <= kMaxPhantoms ? "met" : "MISSED",
                  all.phantoms_per_frame(), kMaxPhantoms, all.phantoms_per_frame() <= kMaxPhantoms ? "met" : "MISSED");
    }
  }
  std::printf("  whole run %.1f s (< 180 s for three sets: %s)\n", seconds, seconds < 180 ? "met" : "MISSED");
}

}  // namespace

int main(int argc, char** argv) {
  // As pointcull-server does, before any thread: the in-process server's Draco helpers fork from it.
  if (Status launcher = sandbox::StartDecoderLauncher(); !launcher.ok()) std::cerr << "pointcull-bench: " << launcher.message() << "\n";
  Args a;
  if (auto exit_code = Parse(argc, argv, a)) return *exit_code;
  const auto started = std::chrono::steady_clock::now();
  std::unique_ptr<service::GrpcServer> server;
  if (a.target.empty()) {
    service::ServerConfig config;
    config.listen_address = "127.0.0.1:0";
    config.metrics_listen.clear();
    if (a.threshold_delta >= 0) config.threshold_delta = a.threshold_delta;
    if (a.threshold_max >= 0) config.threshold_max = a.threshold_max;
    auto s = service::GrpcServer::Start(config);
    if (!s.ok()) {
      std::cerr << "pointcull-bench: cannot start the server: " << s.status().ToString() << "\n";
      return 1;
    }
    server = std::move(s).value();
    a.target = "127.0.0.1:" + std::to_string(server->port());
    std::printf("pointcull-bench: pointcull-server (built-in model) in process on %s\n", a.target.c_str());
  } else {
    std::printf("pointcull-bench: pointcull-server at %s\n", a.target.c_str());
  }
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);

  std::vector<SetRuns> sets;
  bool ok = true;
  if (!a.replay.empty()) {
    auto frames = LoadReplay(a.replay);
    if (!frames.ok()) {
      std::cerr << "pointcull-bench: " << frames.status().ToString() << "\n";
      return 1;
    }
    SetRuns replay{"replay", false, {}};
    ok = RunAll(*frames, "replay", 0, a, replay);
    sets.push_back(std::move(replay));
  } else {
    for (const std::string& name : a.sets) {
      SetRuns set{name, true, {}};
      for (int seed = a.first_seed; seed < a.first_seed + a.seeds && ok; ++seed) {
        const auto frames = RenderSet(*sim::ParseSet(name), seed, a.frames_per_lap);
        ok = RunAll(frames, name, seed, a, set);
      }
      sets.push_back(std::move(set));
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  PrintLegend();
  for (std::size_t i = 0; i < sets.size(); ++i) {
    PrintTable(stdout, sets[i]);
    AppendFramesCsv(a.out + "/frames.csv", sets[i], i == 0);
    AppendSummaryCsv(a.out + "/summary.csv", sets[i], i == 0);
    const std::string png = PlotSet(a.out, sets[i]);
    std::printf("  plot: %s\n", png.empty() ? "(gnuplot missing or failed)" : png.c_str());
  }
  if (!a.replay.empty() && !sets.empty()) {
    std::printf("\nlabels per frame paper_loop sent:\n");
    for (const auto& r : sets[0].runs) {
      if (r.run.policy != Policy::kPaperLoop) continue;
      for (std::size_t t = 0; t < r.run.frames.size(); ++t) {
        const FrameRecord& f = r.run.frames[t];
        if (!f.sent) continue;
        std::printf("  %4zu  H %.4f  threshold %.4f ", t, f.entropy, f.threshold);
        for (const std::string& l : f.labels) std::printf(" %s", l.c_str());
        std::printf("%s\n", f.answered ? "" : "  (no result)");
      }
    }
  } else {
    PrintTargets(sets, seconds);
  }
  std::printf("\nCSV: %s/frames.csv, %s/summary.csv\n", a.out.c_str(), a.out.c_str());
  if (server) {
    server->Shutdown(std::chrono::milliseconds(500));
    server->Wait();
  }
  return ok ? 0 : 1;
}
