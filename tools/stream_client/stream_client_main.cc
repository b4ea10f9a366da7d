// pointcull-stream: a robot in a loop, on the SDK's Session. Each frame (the simulated robot's lap
// around an object set, or PCD files given with --pcd) goes through the culler; frames it sends
// stream to a pointcull-server, whose results and threshold updates are printed as they arrive.
// This is the README's demo.
#include <chrono>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "pointcull/pcd_io.h"
#include "pointcull/session.h"
#include "tools/sim/simulation.h"

namespace {

struct Args {
  std::string target = "127.0.0.1:50051";
  std::string robot_id = "demo-robot";
  std::string set = "A";
  int frames = 0;  // 0: the whole simulated lap (or every PCD file once)
  pointcull::Codec codec = pointcull::Codec::kVoxel;
  std::vector<std::string> pcd_files;
};

void Usage() {
  std::cout << "usage: pointcull-stream [--target host:port] [--set A|B|C] [--frames N]\n"
               "                        [--codec voxel|draco|raw] [--robot-id ID] [--pcd FILE ...]\n"
               "Culls the frames of a simulated robot's lap around an object set (or the given\n"
               "PCD files in turn), streams the ones the culler sends on one SDK session and prints\n"
               "each result. --frames N stops (or wraps around) after N frames.\n";
}

bool Parse(int argc, char** argv, Args& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto next = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    const char* v = nullptr;
    if (f == "--help" || f == "-h") {
      Usage();
      std::exit(0);
    } else if (f == "--target" && (v = next())) {
      a.target = v;
    } else if (f == "--robot-id" && (v = next())) {
      a.robot_id = v;
    } else if (f == "--set" && (v = next())) {
      a.set = v;
    } else if (f == "--frames" && (v = next())) {
      a.frames = std::atoi(v);
    } else if (f == "--pcd" && (v = next())) {
      a.pcd_files.emplace_back(v);
    } else if (f == "--codec" && (v = next())) {
      auto c = pointcull::ParseCodec(v);
      if (!c.ok()) {
        std::cerr << c.status().message() << "\n";
        return false;
      }
      a.codec = *c;
    } else {
      std::cerr << "pointcull-stream: bad argument '" << f << "'\n";
      Usage();
      return false;
    }
  }
  return a.frames >= 0 && pointcull::sim::ParseSet(a.set).has_value();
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
  if (!Parse(argc, argv, a)) return 2;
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
