// What a robot program does with the PointCull SDK. Frames come from PCD files here (a recording);
// on a robot they come from the camera driver (see pointcull/pcl_adapter.h for PCL clouds).
//   robot_cull FRAME.pcd [...]                    cull on the robot only: what would be sent
//   robot_cull --target HOST:PORT FRAME.pcd [...] stream to a pointcull-server and print its labels
#include <pointcull/culler.h>
#include <pointcull/pcd_io.h>
#include <pointcull/session.h>
#include <pointcull/version.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

int CullOnly(const std::vector<pointcull::PointCloud>& frames) {
  pointcull::CullerOptions options;  // Xtion range, 1 cm voxels, delta mode, voxel codec
  auto culler = pointcull::Culler::Create(options);
  if (!culler.ok()) return 1;
  for (const auto& frame : frames) {
    const pointcull::CullResult r = (*culler)->Process(frame, std::chrono::steady_clock::now());
    const char* what = r.outcome == pointcull::CullOutcome::kEncoded ? "send"
                       : r.outcome == pointcull::CullOutcome::kCulled ? "cull"
                                                                      : "error";
    std::printf("%-5s H=%.4f nats  %u points -> %zu bytes  (filter %u us)\n", what, r.entropy,
                r.point_count, r.payload.size(), r.filter_us);
    if (r.outcome == pointcull::CullOutcome::kError) return 1;
  }
  const pointcull::CullerCounters c = (*culler)->counters();
  std::printf("captured %llu, sent %llu, culled %llu; raw %llu bytes, wire %llu bytes\n",
              static_cast<unsigned long long>(c.captured), static_cast<unsigned long long>(c.sent),
              static_cast<unsigned long long>(c.culled), static_cast<unsigned long long>(c.raw_bytes),
              static_cast<unsigned long long>(c.wire_bytes));
  return c.sent > 0 ? 0 : 1;
}

int Stream(const std::string& target, const std::vector<pointcull::PointCloud>& frames) {
  pointcull::SessionOptions options;
  options.target = target;
  options.robot_id = "example-robot";
  options.culler.policy.mode = pointcull::CullMode::kSendAll;  // a short recording: send it all
  auto session = pointcull::Session::Start(options);
  if (!session.ok()) {
    std::fprintf(stderr, "session: %s\n", session.status().ToString().c_str());
    return 1;
  }
  (*session)->OnResult([](const pointcull::FrameResultInfo& r) {
    std::printf("frame %llu:", static_cast<unsigned long long>(r.sequence));
    for (const auto& o : r.objects) std::printf(" [%u %s %.2f]", o.track_id, o.label.c_str(), o.confidence);
    std::printf("%s%s\n", r.error.ok() ? "" : " error ", r.error.ok() ? "" : r.error.ToString().c_str());
  });
  (*session)->OnThresholdUpdate([](const pointcull::ThresholdChange& c) {
    std::printf("threshold %.4f -> %.4f (%s)\n", c.previous, c.threshold,
                pointcull::ThresholdChangeReasonName(c.reason));
  });
  // A wrong token or robot id fails the session (will_retry false): nothing more would be answered.
  (*session)->OnError([](const pointcull::SessionError& e) {
    std::fprintf(stderr, "stream: %s\n", e.ToString().c_str());
  });
  for (const auto& frame : frames) (*session)->Submit(frame);
  const bool done = (*session)->Flush(std::chrono::seconds(30));
  (*session)->Stop();
  const pointcull::SessionCounters c = (*session)->counters();
  std::printf("captured %llu, acknowledged %llu, lost %llu, threshold %.4f\n",
              static_cast<unsigned long long>(c.captured),
              static_cast<unsigned long long>(c.acknowledged),
              static_cast<unsigned long long>(c.lost), c.threshold);
  return done && c.acknowledged == c.captured ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  std::string target;
  std::vector<pointcull::PointCloud> frames;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--target") == 0 && i + 1 < argc) {
      target = argv[++i];
      continue;
    }
    auto frame = pointcull::LoadPcd(argv[i]);
    if (!frame.ok()) {
      std::fprintf(stderr, "%s: %s\n", argv[i], frame.status().ToString().c_str());
      return 1;
    }
    frames.push_back(std::move(frame).value());
  }
  if (frames.empty()) {
    std::fprintf(stderr, "usage: robot_cull [--target HOST:PORT] FRAME.pcd [...]\n");
    return 2;
  }
  std::printf("PointCull SDK %s\n", POINTCULL_VERSION_STRING);
  return target.empty() ? CullOnly(frames) : Stream(target, frames);
}
