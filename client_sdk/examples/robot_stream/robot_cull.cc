// What a robot program does with the PointCull SDK: run every sensor frame through the culler and
// send only what it encodes. Frames come from PCD files here (a recording); on a robot they come
// from the camera driver (see pointcull/pcl_adapter.h for PCL clouds).
//   robot_cull FRAME.pcd [FRAME.pcd ...]
#include <pointcull/culler.h>
#include <pointcull/pcd_io.h>
#include <pointcull/version.h>

#include <chrono>
#include <cstdio>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: robot_cull FRAME.pcd [FRAME.pcd ...]\n");
    return 2;
  }
  pointcull::CullerOptions options;  // Xtion range, 1 cm voxels, delta mode, voxel codec
  options.policy.initial_threshold = 0.02;
  auto culler = pointcull::Culler::Create(options);
  if (!culler.ok()) {
    std::fprintf(stderr, "culler: %s\n", culler.status().ToString().c_str());
    return 1;
  }
  std::printf("PointCull SDK %s\n", POINTCULL_VERSION_STRING);
  for (int i = 1; i < argc; ++i) {
    auto frame = pointcull::LoadPcd(argv[i]);
    if (!frame.ok()) {
      std::fprintf(stderr, "%s: %s\n", argv[i], frame.status().ToString().c_str());
      return 1;
    }
    const pointcull::CullResult r = (*culler)->Process(*frame, std::chrono::steady_clock::now());
    const char* what = r.outcome == pointcull::CullOutcome::kEncoded ? "send"
                       : r.outcome == pointcull::CullOutcome::kCulled ? "cull"
                                                                      : "error";
    std::printf("%-5s H=%.4f nats  %u points -> %zu bytes  (filter %u us)\n", what, r.entropy,
                r.point_count, r.payload.size(), r.filter_us);
    if (r.outcome == pointcull::CullOutcome::kError) {
      std::fprintf(stderr, "%s\n", r.error.ToString().c_str());
      return 1;
    }
  }
  const pointcull::CullerCounters c = (*culler)->counters();
  std::printf("captured %llu, sent %llu, culled %llu; raw %llu bytes, wire %llu bytes\n",
              static_cast<unsigned long long>(c.captured), static_cast<unsigned long long>(c.sent),
              static_cast<unsigned long long>(c.culled),
              static_cast<unsigned long long>(c.raw_bytes),
              static_cast<unsigned long long>(c.wire_bytes));
  return c.sent > 0 ? 0 : 1;
}
