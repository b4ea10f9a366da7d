// pointcull-load: N robot sessions at F frames/s each against one replica (or a balancer), stepping
// N up, with the achieved throughput and the p50/p99 of the server's frame latency (arrival to
// result, queue wait included) and of the round trip. Finds the knee: the largest load whose p99
// stays within the latency budget and whose throughput keeps up with the offered rate.
//
// The robots send what the SDK would (simulated set A frames, filtered and voxel-encoded once, with
// their support plane) over plain gRPC streams, so the client costs next to nothing and the server
// is what is measured; each keeps the SDK's in-flight window (its flow control, flow_window.h:
// a frame due while the window is full is held back, as the SDK's queue would replace it with a
// newer one). Per step: goodput (frames answered with labels), shed (FRAME_ERROR_OVERLOADED),
// held back at the robot, lost (never answered), and p50/p99 of the frames answered with labels. Pin them apart for a per-core figure:
//   taskset -c 1 pointcull-server --workers=1 --port-file=/tmp/p &
//   taskset -c 0 pointcull-load --target 127.0.0.1:$(cat /tmp/p)
#include <grpcpp/grpcpp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstdio>
#include <iostream>
#include <map>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/frame_filter.h"
#include "pointcull/v1/classifier.grpc.pb.h"
#include "pointcull_internal/flow_window.h"
#include "flags/codec_choices.h"
#include "flags/flag_table.h"
#include "bench/bench_support.h"
#include "sim/simulation.h"

namespace {

using namespace pointcull;
using pointcull::flags::CodecChoices;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string target;
  std::vector<int> sessions = {1, 2, 4, 8, 16, 32, 64};
  Codec codec = Codec::kVoxel;
  double fps = 10;
  double seconds = 5;
  double budget_ms = 50;
  bool strict = false;
  int flooders = 0;          // extra robots sending as fast as their stream takes frames
  double drain_seconds = 1;  // how long answers still due may take after the last frame
  std::string flow = "adaptive";  // the robots' window: adaptive (the SDK's), fixed, none
  int window = 8;                 // the SDK's max_in_flight_frames
  int knee_sessions = 0;          // with multiples: the steps are these multiples of it
  std::string multiples_text;
  std::vector<double> multiples;
};

struct EncodedFrame {
  std::string payload;
  Codec codec = Codec::kVoxel;
  std::uint32_t points = 0;
  std::array<float, 4> plane{};
  bool has_plane = false;
};

std::vector<EncodedFrame> RobotFrames(Codec codec) {
  const sim::Capture lap = sim::TestRunCapture(sim::ObjectSet::kA);
  sim::Renderer renderer;
  sim::SimFrame frame;
  FrameFilter filter;
  std::vector<EncodedFrame> out;
  for (std::size_t k = 0; k < lap.poses.size(); k += 3) {
    sim::RenderCaptureFrame(renderer, lap, k, 1, frame);
    FilteredFrame filtered;
    filter.Apply(frame.cloud, filtered);
    EncodeOptions options;
    options.codec = codec;
    auto payload = EncodePayload(filtered.cloud, options);
    if (!payload.ok()) continue;
    out.push_back(EncodedFrame{std::string(payload->begin(), payload->end()), codec,
                               static_cast<std::uint32_t>(filtered.cloud.size()), filtered.stats.plane,
                               filtered.stats.plane_found});
  }
  return out;
}

struct StepResult {
  int sessions = 0;
  double offered = 0, achieved = 0;
  std::vector<double> server_ms, rtt_ms;  // frames answered with labels
  int errors = 0;                         // answers with another error
  long sent = 0, unanswered = 0;          // frames written; of them, frames never answered
  long shed = 0, held = 0;                // answered OVERLOADED; not sent, the window being full
};

// One robot: a writer paced at `fps` and a reader timing each answer.
void RunSession(v1::ClassifierService::Stub& stub, const std::vector<EncodedFrame>& frames, const std::string& robot,
                int id, double fps, Clock::time_point end, const Args& a, StepResult& result, std::mutex& mu) {
  const double drain_seconds = a.drain_seconds;
  grpc::ClientContext context;
  auto stream = stub.Stream(&context);
  v1::StreamRequest start;
  start.mutable_start()->set_robot_id(robot);
  start.mutable_start()->set_entropy_threshold(0.02);
  v1::StreamResponse response;
  if (!stream->Write(start) || !stream->Read(&response) || !response.has_accepted()) {
    std::lock_guard<std::mutex> lock(mu);
    ++result.errors;
    return;
  }
  std::mutex sent_mu;
  std::map<std::uint64_t, Clock::time_point> sent_at;
  std::vector<double> server_ms, rtt_ms;
  int errors = 0;
  long sent = 0, shed = 0, held = 0;
  std::uint64_t last_sent = 0;
  pointcull::detail::FlowWindow flow(static_cast<std::size_t>(a.window));
  std::thread reader([&] {
    v1::StreamResponse r;
    while (stream->Read(&r)) {
      if (!r.has_result()) continue;
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lock(sent_mu);
      const auto it = sent_at.find(r.result().sequence());
      if (it == sent_at.end()) continue;
      const bool overloaded = r.result().has_error() && r.result().error().code() == v1::FRAME_ERROR_OVERLOADED;
      if (a.flow == "adaptive") flow.OnAnswer(r.result().sequence(), now - it->second, overloaded, last_sent);
      if (overloaded) {
        ++shed;
      } else if (r.result().has_error()) {
        ++errors;
      } else {
        server_ms.push_back(r.result().timings().total_us() / 1000.0);
        rtt_ms.push_back(std::chrono::duration<double, std::milli>(now - it->second).count());
      }
      sent_at.erase(it);
    }
  });
  const auto period = fps > 0 ? std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(1.0 / fps))
                              : Clock::duration::zero();  // 0: as fast as the stream takes them
  // Robots do not start in lockstep.
  auto next = Clock::now() + period * (id % 17) / 17;
  const bool paced = period > Clock::duration::zero();
  for (std::uint64_t seq = 1; (paced ? next : Clock::now()) < end; ++seq, next += period) {
    std::this_thread::sleep_until(next);
    const EncodedFrame& f = frames[(seq + static_cast<std::uint64_t>(id)) % frames.size()];
    v1::StreamRequest request;
    v1::Frame* m = request.mutable_frame();
    m->set_sequence(seq);
    m->set_codec(static_cast<v1::Codec>(f.codec));
    m->set_payload(f.payload);
    m->set_point_count(f.points);
    if (f.has_plane) {
      m->mutable_support_plane()->set_a(f.plane[0]);
      m->mutable_support_plane()->set_b(f.plane[1]);
      m->mutable_support_plane()->set_c(f.plane[2]);
      m->mutable_support_plane()->set_d(f.plane[3]);
    }
    {
      std::lock_guard<std::mutex> lock(sent_mu);
      if (a.flow != "none" && sent_at.size() >= (a.flow == "adaptive" ? flow.size() : static_cast<std::size_t>(a.window))) {
        ++held;  // the SDK would have it wait and then replace it with a newer frame
        continue;
      }
      sent_at[seq] = Clock::now();
      last_sent = seq;
    }
    if (!stream->Write(request)) {
      std::lock_guard<std::mutex> lock(sent_mu);
      sent_at.erase(seq);
      break;
    }
    ++sent;
  }
  // Answers still due come within the drain time or count as unanswered.
  const auto drain_until =
      Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(drain_seconds));
  while (Clock::now() < drain_until) {
    {
      std::lock_guard<std::mutex> lock(sent_mu);
      if (sent_at.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stream->WritesDone();
  context.TryCancel();
  reader.join();
  const long unanswered = static_cast<long>(sent_at.size());
  std::lock_guard<std::mutex> lock(mu);
  result.sent += sent;
  result.unanswered += unanswered;
  result.server_ms.insert(result.server_ms.end(), server_ms.begin(), server_ms.end());
  result.rtt_ms.insert(result.rtt_ms.end(), rtt_ms.begin(), rtt_ms.end());
  result.errors += errors;
  result.shed += shed;
  result.held += held;
}

StepResult RunStep(const std::string& target, const std::vector<EncodedFrame>& frames, int sessions, const Args& a,
                   StepResult& flood) {
  StepResult result;
  result.sessions = sessions;
  result.offered = sessions * a.fps;
  std::mutex mu;
  const auto start = Clock::now();
  const auto end = start + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(a.seconds));
  std::vector<std::thread> robots;
  auto robot = [&](const std::string& name, int s, double fps, StepResult& into) {
    robots.emplace_back([&, name, s, fps] {
      // A connection per robot, as in the field (gRPC would otherwise share one subchannel).
      grpc::ChannelArguments args;
      args.SetInt(GRPC_ARG_USE_LOCAL_SUBCHANNEL_POOL, 1);
      auto stub = v1::ClassifierService::NewStub(
          grpc::CreateCustomChannel(target, grpc::InsecureChannelCredentials(), args));
      RunSession(*stub, frames, name, s, fps, end, a, into, mu);
    });
  };
  for (int s = 0; s < sessions; ++s) robot("load-" + std::to_string(s), s, a.fps, result);
  for (int f = 0; f < a.flooders; ++f) robot("flood-" + std::to_string(f), f, 0, flood);
  for (auto& t : robots) t.join();
  result.achieved = static_cast<double>(result.server_ms.size()) / a.seconds;
  return result;
}

constexpr const char* kAbout =
    "usage: pointcull-load --target HOST:PORT [--sessions 1,2,4,...] [--fps F] [--seconds S]\n"
    "                     [--budget-ms 50] [--flooders K] [--drain-seconds 1] [--strict]\n"
    "                     [--codec voxel|draco|pcl_octree|raw] [--flow adaptive|fixed|none]\n"
    "                     [--knee-sessions N --multiples 0.5,1,1.5,2,3]\n"
    "N sessions at F frames/s each (simulated set A frames, voxel-encoded unless --codec) per\n"
    "step; prints achieved frames/s and p50/p99 server latency (arrival to result) and round\n"
    "trip, and the knee: the largest step within the p99 budget that keeps up with the offered\n"
    "load and sheds nothing. With --multiples every step runs: N x each multiple sessions.\n";

// Returns the exit status when the program should stop now (--help, a bad command line).
std::optional<int> Parse(int argc, char** argv, Args& a) {
  pointcull::flags::FlagTable flags("pointcull-load", kAbout);
  flags.String("target", &a.target, "pointcull-server (or balancer) address").ValueName("HOST:PORT").Required();
  flags.IntList("sessions", &a.sessions, 1, 10000, "robot sessions of each step, in order").ValueName("N,...");
  flags.Real("fps", &a.fps, 0.01, 1000, "frames per second each session sends").ValueName("F");
  flags.Real("seconds", &a.seconds, 0.1, 86400, "length of a step").ValueName("S");
  flags.Real("budget-ms", &a.budget_ms, 0.1, 60000, "p99 server latency a step may reach and still count")
      .ValueName("MS");
  flags.Int("flooders", &a.flooders, 0, 10000,
            "K more robots send as fast as their streams take frames (isolation:\n"
            "the table's latencies stay the paced robots'; a flood line follows each row)")
      .ValueName("K");
  flags.Real("drain-seconds", &a.drain_seconds, 0, 3600,
             "how long answers still due may take after a step's last frame")
      .ValueName("S");
  flags.Enum("codec", &a.codec, CodecChoices(), "codec of the frames sent");
  flags.Choice("flow", &a.flow, {"adaptive", "fixed", "none"},
               "robots' in-flight window: the SDK's flow control, a fixed --window, or none (every frame sent)");
  flags.Int("window", &a.window, 1, 1000, "the SDK's max_in_flight_frames").ValueName("N");
  flags.Int("knee-sessions", &a.knee_sessions, 0, 100000, "sessions at the knee (for --multiples)").ValueName("N");
  flags.String("multiples", &a.multiples_text, "steps as multiples of --knee-sessions, e.g. 0.5,1,1.5,2,3").ValueName("M,...");
  flags.Switch("strict", &a.strict, "exit 1 when any step had an error or a frame left unanswered (soak runs)");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return exit_code;
  if (a.target.empty()) return flags.UsageError("--target is empty");
  for (std::size_t at = 0; at < a.multiples_text.size();) {
    const std::size_t comma = std::min(a.multiples_text.find(',', at), a.multiples_text.size());
    char* end = nullptr;
    const std::string item = a.multiples_text.substr(at, comma - at);
    const double m = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !(m > 0 && m <= 1000)) return flags.UsageError("--multiples: '" + item + "' is not a multiple in (0, 1000]");
    a.multiples.push_back(m);
    at = comma + 1;
  }
  if (!a.multiples.empty()) {
    if (a.knee_sessions <= 0) return flags.UsageError("--multiples needs --knee-sessions");
    a.sessions.clear();
    for (double m : a.multiples) a.sessions.push_back(std::max(1, static_cast<int>(std::lround(m * a.knee_sessions))));
  }
  return std::nullopt;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (auto exit_code = Parse(argc, argv, a)) return *exit_code;
  const std::vector<EncodedFrame> frames = RobotFrames(a.codec);
  std::printf("pointcull-load: %zu distinct frames (set A, %u..%u points, %s), %.1f frames/s per session, %.0f s a step\n",
              frames.size(), frames.front().points, frames.back().points, CodecName(a.codec), a.fps, a.seconds);
  std::printf("robots' window: %s (max %d)\n", a.flow.c_str(), a.window);
  std::printf("%8s %10s %10s %8s %8s %12s %12s %10s %10s %7s %8s %6s\n", "sessions", "offered/s", "goodput/s", "shed/s",
              "held/s", "server_p50", "server_p99", "rtt_p50", "rtt_p99", "errors", "sent", "lost");
  bool clean = true;
  double knee = 0;
  int knee_sessions = 0;
  bool still_keeping_up = true;
  for (const int n : a.sessions) {
    StepResult flood;
    const StepResult r = RunStep(a.target, frames, n, a, flood);
    const double p99 = pointcull::bench::Percentile(r.server_ms, 0.99);
    std::printf("%8d %10.1f %10.1f %8.1f %8.1f %10.2fms %10.2fms %8.2fms %8.2fms %7d %8ld %6ld\n", n, r.offered,
                r.achieved, static_cast<double>(r.shed) / a.seconds, static_cast<double>(r.held) / a.seconds,
                pointcull::bench::Percentile(r.server_ms, 0.5), p99, pointcull::bench::Percentile(r.rtt_ms, 0.5),
                pointcull::bench::Percentile(r.rtt_ms, 0.99), r.errors, r.sent, r.unanswered);
    clean = clean && r.errors == 0 && r.unanswered == 0 && r.sent > 0;
    if (a.flooders > 0) {
      std::printf("   flood: %d robots sent %ld frames (%.0f/s), %zu answered, %d refused (rate limit or error)\n",
                  a.flooders, flood.sent, static_cast<double>(flood.sent) / a.seconds, flood.server_ms.size(),
                  flood.errors);
    }
    std::fflush(stdout);
    const bool keeps_up = r.achieved >= 0.95 * r.offered && p99 <= a.budget_ms && r.errors == 0 && r.shed == 0;
    if (keeps_up && still_keeping_up) {
      knee = r.achieved;
      knee_sessions = n;
    } else {
      still_keeping_up = false;
      if (a.multiples.empty()) break;
    }
  }
  std::printf("knee: %.1f frames/s (%d sessions) with p99 <= %.0f ms\n", knee, knee_sessions, a.budget_ms);
  return a.strict && !clean ? 1 : 0;
}
