// pointcull-stream: a robot in a loop. Each frame (PCD files given with --pcd, or the synthetic
// tabletop) goes through the SDK's culler; frames it sends are streamed to a pointcull-server, and
// the server's results and threshold updates are printed (updates are applied to the culler). Used
// by the README's demo until the SDK session takes its place.
#include <grpcpp/grpcpp.h>

#include <chrono>
#include <cstdlib>
#include <cstring>
#include <iomanip>
#include <iostream>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/culler.h"
#include "pointcull/pcd_io.h"
#include "pointcull/v1/classifier.grpc.pb.h"
#include "pointcull/version.h"
#include "tools/sim/simulation.h"

namespace {

struct Args {
  std::string target = "127.0.0.1:50051";
  std::string robot_id = "demo-robot";
  int frames = 0;  // 0: the whole simulated lap
  std::string set = "A";
  pointcull::Codec codec = pointcull::Codec::kVoxel;
  std::vector<std::string> pcd_files;
};

void Usage() {
  std::cout << "usage: pointcull-stream [--target host:port] [--set A|B|C] [--frames N]\n"
               "                        [--codec voxel|draco|raw] [--robot-id ID] [--pcd FILE ...]\n"
               "Culls the frames of a simulated robot's lap around an object set (or the given\n"
               "PCD files in turn), streams the ones the culler sends on one session and prints\n"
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
    } else if (f == "--frames" && (v = next())) {
      a.frames = std::atoi(v);
    } else if (f == "--set" && (v = next())) {
      a.set = v;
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

void PrintResult(const pointcull::v1::FrameResult& r, std::size_t payload_bytes, double entropy) {
  std::cout << "frame " << std::setw(3) << r.sequence() << "  sent     H " << std::fixed
            << std::setprecision(4) << entropy << "  payload " << std::setw(6) << payload_bytes
            << " B  decoded " << std::setw(6) << r.decoded_point_count()
            << " pts  server " << std::setw(5) << r.timings().total_us() << " us ";
  for (const auto& o : r.objects()) {
    std::cout << " [" << o.track_id() << " " << o.label() << " " << std::setprecision(2)
              << o.confidence() << "]";
  }
  std::cout << std::setprecision(4);
  if (r.has_error()) {
    std::cout << "  ERROR " << pointcull::v1::FrameErrorCode_Name(r.error().code()) << ": "
              << r.error().message();
  }
  std::cout << "\n";
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (!Parse(argc, argv, a)) return 2;
  auto channel = grpc::CreateChannel(a.target, grpc::InsecureChannelCredentials());
  auto stub = pointcull::v1::ClassifierService::NewStub(channel);
  grpc::ClientContext ctx;
  ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::minutes(5));
  auto stream = stub->Stream(&ctx);

  pointcull::v1::StreamRequest start;
  start.mutable_start()->set_robot_id(a.robot_id);
  start.mutable_start()->set_sdk_version(POINTCULL_VERSION_STRING);
  start.mutable_start()->add_supported_codecs(static_cast<pointcull::v1::Codec>(a.codec));
  pointcull::v1::StreamResponse response;
  if (!stream->Write(start) || !stream->Read(&response) || !response.has_accepted()) {
    grpc::Status s = stream->Finish();
    std::cerr << "pointcull-stream: session not accepted: " << s.error_message() << "\n";
    return 1;
  }
  std::cout << "session " << response.accepted().session_id() << " on replica "
            << response.accepted().replica_id() << ", threshold "
            << response.accepted().entropy_threshold() << "\n";

  pointcull::CullerOptions culler_options;
  culler_options.encode.codec = a.codec;
  culler_options.policy.initial_threshold = response.accepted().entropy_threshold();
  auto culler = pointcull::Culler::Create(culler_options);
  if (!culler.ok()) {
    std::cerr << "pointcull-stream: " << culler.status().ToString() << "\n";
    return 1;
  }
  int errors = 0;
  FrameSource source(a);
  for (int i = 0; i < source.count(); ++i) {
    auto cloud = source.Frame(i);
    if (!cloud.ok()) {
      std::cerr << "pointcull-stream: " << cloud.status().ToString() << "\n";
      return 1;
    }
    const std::uint64_t sequence = static_cast<std::uint64_t>(i) + 1;
    pointcull::CullResult culled = (*culler)->Process(*cloud, std::chrono::steady_clock::now());
    if (culled.outcome == pointcull::CullOutcome::kError) {
      std::cerr << "pointcull-stream: " << culled.error.ToString() << "\n";
      return 1;
    }
    if (culled.outcome == pointcull::CullOutcome::kCulled) {
      std::cout << "frame " << std::setw(3) << sequence << "  culled   H " << std::fixed
                << std::setprecision(4) << culled.entropy << "  (threshold " << culled.threshold
                << ")\n";
      continue;
    }
    pointcull::v1::StreamRequest req;
    pointcull::v1::Frame* f = req.mutable_frame();
    f->set_sequence(sequence);
    f->set_codec(static_cast<pointcull::v1::Codec>(a.codec));
    f->set_payload(culled.payload.data(), culled.payload.size());
    f->set_point_count(culled.point_count);
    f->set_scene_entropy(culled.entropy);
    f->set_raw_bytes(culled.raw_bytes);
    f->set_culled_frames_since_last(culled.culled_frames_since_last);
    f->set_culled_raw_bytes_since_last(culled.culled_raw_bytes_since_last);
    f->set_forced(culled.forced);
    if (!stream->Write(req)) break;
    // Lock-step: read until this frame's result; threshold updates go to the culler on the way.
    while (stream->Read(&response)) {
      if (response.has_threshold_update()) {
        const double t = response.threshold_update().threshold();
        (*culler)->SetThreshold(t);
        std::cout << "           threshold -> " << t << "\n";
        continue;
      }
      if (response.has_result()) {
        PrintResult(response.result(), culled.payload.size(), culled.entropy);
        errors += response.result().has_error() ? 1 : 0;
        break;
      }
    }
  }
  stream->WritesDone();
  while (stream->Read(&response)) {  // what the server still had to say (a last update)
    if (response.has_threshold_update()) {
      (*culler)->SetThreshold(response.threshold_update().threshold());
      std::cout << "           threshold -> " << response.threshold_update().threshold() << "\n";
    }
  }
  grpc::Status status = stream->Finish();
  if (!status.ok()) {
    std::cerr << "pointcull-stream: stream ended with " << status.error_code() << ": "
              << status.error_message() << "\n";
    return 1;
  }
  const pointcull::CullerCounters c = (*culler)->counters();
  std::cout << "captured " << c.captured << ", sent " << c.sent << ", culled " << c.culled
            << "; raw " << c.raw_bytes << " B, on the wire " << c.wire_bytes << " B ("
            << std::setprecision(0)
            << (c.wire_bytes ? static_cast<double>(c.raw_bytes) / c.wire_bytes : 0.0)
            << "x fewer); " << errors << " frame errors\n";
  return errors == 0 ? 0 : 1;
}
