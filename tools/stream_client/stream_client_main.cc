// pointcull-stream: a robot in a loop, on the SDK's Session. Each frame (the simulated robot's lap
// around an object set, or PCD files given with --pcd) goes through the culler; frames it sends
// stream to a pointcull-server, whose results and threshold updates are printed as they arrive.
// This is the README's demo.
#include <chrono>
#include <iomanip>
#include <iostream>
#include <optional>
#include <string>
#include <vector>

#include "pointcull/pcd_io.h"
#include "pointcull/session.h"
#include "flags/codec_choices.h"
#include "flags/flag_table.h"
#include "sim/simulation.h"

namespace {

struct Args {
  std::string target = "127.0.0.1:50051";
  std::string robot_id = "demo-robot";
  std::string set = "A";
  int frames = 0;  // 0: the whole simulated lap (or every PCD file once)
  pointcull::Codec codec = pointcull::Codec::kVoxel;
  std::vector<std::string> pcd_files;
};

constexpr const char* kAbout =
    "usage: pointcull-stream [--target host:port] [--set A|B|C] [--frames N] [--robot-id ID]\n"
    "                        [--codec voxel|draco|raw|pcl_octree] [--pcd FILE ...]\n"
    "Culls the frames of a simulated robot's lap around an object set (or the given\n"
    "PCD files in turn), streams the ones the culler sends on one SDK session and prints\n"
    "each result. --frames N stops (or wraps around) after N frames.\n";

// Returns the exit status when the program should stop now (--help, a bad command line).
std::optional<int> Parse(int argc, char** argv, Args& a) {
  pointcull::flags::FlagTable flags("pointcull-stream", kAbout);
  flags.String("target", &a.target, "pointcull-server address").ValueName("HOST:PORT");
  flags.String("robot-id", &a.robot_id, "robot id the session starts with").ValueName("ID");
  flags.Choice("set", &a.set, {"A", "B", "C"}, "object set the simulated robot drives around");
  flags.Int("frames", &a.frames, 0, 1000000, "frames to submit (0 = the whole lap, or every PCD file once)");
  flags.Enum("codec", &a.codec, pointcull::flags::CodecChoices(), "codec of the frames sent");
  flags.Repeated("pcd", &a.pcd_files, "stream this PCD file instead of simulated frames").ValueName("FILE");
  return flags.ParseCommandLine(argc, argv);
}

// Frames from PCD files in turn, or the simulated robot's test run around an object set.
class FrameSource {
 public:
  explicit FrameSource(const Args& a)
      : args_(a), capture_(pointcull::sim::TestRunCapture(*pointcull::sim::ParseSet(a.set))) {}

  int count() const {
    if (args_.frames > 0) return args_.frames;
    return args_.pcd_files.empty() ? static_cast<int>(capture_.poses.size())
                                   : static_cast<int>(args_.pcd_files.size());
  }

  pointcull::Result<pointcull::PointCloud> Frame(int index) {
    if (!args_.pcd_files.empty()) {
      return pointcull::LoadPcd(args_.pcd_files[static_cast<std::size_t>(index) % args_.pcd_files.size()]);
    }
    const std::size_t k = static_cast<std::size_t>(index) % capture_.poses.size();
    pointcull::sim::RenderCaptureFrame(renderer_, capture_, k, 1, frame_);
    return frame_.cloud;
  }

 private:
  const Args& args_;
  pointcull::sim::Capture capture_;
  pointcull::sim::Renderer renderer_;
  pointcull::sim::SimFrame frame_;
};

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (auto exit_code = Parse(argc, argv, a)) return *exit_code;
  pointcull::SessionOptions options;
  options.target = a.target;
  options.robot_id = a.robot_id;
  options.culler.encode.codec = a.codec;
  auto session = pointcull::Session::Start(options);
  if (!session.ok()) {
    std::cerr << "pointcull-stream: " << session.status().ToString() << "\n";
    return 1;
  }
  int errors = 0;
  (*session)->OnResult([&errors](const pointcull::FrameResultInfo& r) {
    std::cout << "frame " << std::setw(3) << r.sequence << "  result   " << std::setw(5)
              << r.decoded_points << " pts  server " << std::setw(5) << r.server_us << " us ";
    for (const auto& o : r.objects) {
      std::cout << " [" << o.track_id << " " << o.label << " " << std::fixed << std::setprecision(2)
                << o.confidence << "]";
    }
    if (!r.error.ok()) {
      std::cout << "  ERROR " << r.error.ToString();
      ++errors;
    }
    std::cout << "\n";
  });
  (*session)->OnThresholdUpdate([](const pointcull::ThresholdChange& c) {
    std::cout << "           threshold " << std::fixed << std::setprecision(4) << c.previous << " -> "
              << c.threshold << " (" << pointcull::ThresholdChangeReasonName(c.reason) << ")\n";
  });
  (*session)->OnError([](const pointcull::SessionError& e) { std::cerr << "pointcull-stream: " << e.ToString() << "\n"; });
  (*session)->OnFrameLost([](std::uint64_t s) { std::cout << "frame " << s << " lost\n"; });

  FrameSource source(a);
  for (int i = 0; i < source.count(); ++i) {
    auto cloud = source.Frame(i);
    if (!cloud.ok()) {
      std::cerr << "pointcull-stream: " << cloud.status().ToString() << "\n";
      return 1;
    }
    pointcull::SubmitInfo info;
    const auto outcome = (*session)->Submit(*cloud, std::chrono::steady_clock::now(), &info);
    if (outcome == pointcull::SubmitOutcome::kCulled) {
      std::cout << "frame " << std::setw(3) << (*session)->last_sequence() << "  culled\n";
    } else if (outcome == pointcull::SubmitOutcome::kError) {
      // Either this frame could not be encoded, or the service refused the session for good.
      std::cerr << "pointcull-stream: frame " << i << ": " << info.error.ToString() << "\n";
      return 1;
    }
    // A robot's sensor runs at its own pace; waiting here keeps the printout in frame order.
    (*session)->Flush(std::chrono::seconds(10));
  }
  const bool done = (*session)->Flush(std::chrono::seconds(30));
  (*session)->Stop();
  const pointcull::SessionCounters c = (*session)->counters();
  std::cout << "session " << (*session)->session_id() << ": captured " << c.captured << ", sent "
            << c.sent << ", culled " << c.culled << ", answered " << c.acknowledged << ", lost "
            << c.lost << "; raw " << c.raw_bytes << " B, on the wire " << c.wire_bytes << " B ("
            << std::setprecision(0) << std::fixed
            << (c.wire_bytes ? static_cast<double>(c.raw_bytes) / static_cast<double>(c.wire_bytes) : 0.0)
            << "x fewer); final threshold " << std::setprecision(4) << c.threshold << "\n";
  return done && errors == 0 && c.lost == 0 ? 0 : 1;
}
