// pointcull-filter-ab: two builds of the robot library's filter (libpointcull_cull.so), timed call
// by call on the same real VGA frames in one process, each call of one beside a call of the other.
//   pointcull-filter-ab --baseline DIR --candidate DIR [--data DIR] [--reps N]
//
// Why: on a shared host the decision's time drifts by a fifth or more within minutes (the memory
// is shared with other guests), which swamps a change worth a few per cent when two builds are run
// one after the other. Alternating the two call by call gives both the same host, and the median
// of the per-pair ratios is stable to a few per cent (two copies of one build: 0.97-1.01).
//
// Each library is loaded from its own path with its symbols kept local, so neither build's calls
// resolve into the other (the tool refuses two paths to one file, which the loader would load
// once). Both must have been built from sources whose public headers (FrameFilter, FilterOptions,
// FilteredFrame) are those this tool was compiled with. What the filter calls in
// libpointcull_wire comes from this tool's build for both (the filter calls none of it today):
// only libpointcull_cull's own code is compared.
#include <dlfcn.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "pointcull/frame_filter.h"
#include "pointcull/pcd_io.h"
#include "bench/bench_support.h"
#include "flags/flag_table.h"

namespace pointcull {
namespace {

constexpr const char* kAbout =
    "usage: pointcull-filter-ab --baseline DIR --candidate DIR [--data DIR] [--reps N]\n"
    "Times FrameFilter::Apply of two builds (each DIR holds a libpointcull_cull.so, e.g. a build\n"
    "tree's client_sdk/) alternately, call by call, on the real VGA frames, and prints each frame's\n"
    "median times, the median of the per-call ratios candidate / baseline with its quartiles, and\n"
    "whether the two builds' outputs are identical (also unorganized, with per-point outputs). Exits\n"
    "1 when a library cannot be used, both paths are one file, or the outputs differ.\n";

static_assert(sizeof(FrameFilter) == sizeof(void*), "FrameFilter is a pointer to its implementation");

constexpr const char* kApplySymbol =
    "_ZN9pointcull11FrameFilter5ApplyERKNS_10PointCloudERNS_13FilteredFrameEPSt6vectorIhSaIhEEPS6_IjSaIjEE";

// A FrameFilter of one build, through its exported (Itanium-mangled) members.
class LoadedFilter {
 public:
  bool Open(const std::string& dir, const FilterOptions& options = {}) {
    const std::string path = dir + "/libpointcull_cull.so";
    handle_ = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (handle_ == nullptr) {
      std::fprintf(stderr, "cannot load %s: %s\n", path.c_str(), dlerror());
      return false;
    }
    construct_ = reinterpret_cast<Construct>(dlsym(handle_, "_ZN9pointcull11FrameFilterC1ERKNS_13FilterOptionsE"));
    destroy_ = reinterpret_cast<Destroy>(dlsym(handle_, "_ZN9pointcull11FrameFilterD1Ev"));
    apply_ = reinterpret_cast<ApplyFn>(dlsym(handle_, kApplySymbol));
    if (construct_ == nullptr || destroy_ == nullptr || apply_ == nullptr) {
      std::fprintf(stderr, "%s lacks FrameFilter's constructor, destructor or Apply (another API?)\n", path.c_str());
      return false;
    }
    construct_(storage_, options);
    constructed_ = true;
    return true;
  }
  ~LoadedFilter() {
    if (constructed_) destroy_(storage_);
    // The library stays loaded: its thread-local and static objects may outlive this one.
  }
  void Apply(const PointCloud& frame, FilteredFrame& out, std::vector<std::uint8_t>* kept_mask = nullptr,
             std::vector<std::uint32_t>* point_to_output = nullptr) {
    apply_(storage_, frame, out, kept_mask, point_to_output);
  }
  void* handle() const { return handle_; }
  // The file the loader actually mapped for this copy.
  std::string LoadedFrom() const {
    Dl_info info{};
    return dladdr(reinterpret_cast<void*>(apply_), &info) != 0 && info.dli_fname != nullptr ? info.dli_fname : "?";
  }

 private:
  using Construct = void (*)(void*, const FilterOptions&);
  using Destroy = void (*)(void*);
  using ApplyFn = void (*)(void*, const PointCloud&, FilteredFrame&, std::vector<std::uint8_t>*,
                           std::vector<std::uint32_t>*);
  void* handle_ = nullptr;
  Construct construct_ = nullptr;
  Destroy destroy_ = nullptr;
  ApplyFn apply_ = nullptr;
  alignas(FrameFilter) unsigned char storage_[sizeof(FrameFilter)] = {};
  bool constructed_ = false;
};

bool SameStats(const FilterStats& a, const FilterStats& b) {
  return a.input_points == b.input_points && a.finite_points == b.finite_points &&
         a.in_range_points == b.in_range_points && a.outlier_points == b.outlier_points &&
         a.plane_points == b.plane_points && a.kept_points == b.kept_points && a.kept_voxels == b.kept_voxels &&
         a.beyond_budget_points == b.beyond_budget_points &&
         std::memcmp(&a.budget_depth_m, &b.budget_depth_m, sizeof a.budget_depth_m) == 0 &&
         a.plane_found == b.plane_found && std::memcmp(a.plane.data(), b.plane.data(), sizeof a.plane) == 0;
}

bool SameOutput(const FilteredFrame& a, const FilteredFrame& b) {
  return a.cloud.width == b.cloud.width && a.cloud.height == b.cloud.height &&
         a.cloud.points.size() == b.cloud.points.size() && a.voxel_counts == b.voxel_counts &&
         std::memcmp(a.cloud.points.data(), b.cloud.points.data(), a.cloud.points.size() * sizeof(PointXYZRGB)) == 0 &&
         SameStats(a.stats, b.stats);
}

// Both builds on the frame as it is and as an unorganized cloud (the chunked path), with the
// per-point outputs, and with a voxel budget (the nearest-first path): all outputs identical.
bool SameOnEveryPath(LoadedFilter (&filter)[2], LoadedFilter (&budgeted)[2], const PointCloud& frame) {
  PointCloud unorganized = frame;
  unorganized.width = static_cast<std::uint32_t>(frame.points.size());
  unorganized.height = 1;
  for (LoadedFilter(*pair)[2] : {&filter, &budgeted}) {
    for (const PointCloud* f : {&frame, static_cast<const PointCloud*>(&unorganized)}) {
      FilteredFrame out[2];
      std::vector<std::uint8_t> kept[2];
      std::vector<std::uint32_t> to_output[2];
      for (int k = 0; k < 2; ++k) (*pair)[k].Apply(*f, out[k], &kept[k], &to_output[k]);
      if (!SameOutput(out[0], out[1]) || kept[0] != kept[1] || to_output[0] != to_output[1]) return false;
    }
  }
  return true;
}

}  // namespace
}  // namespace pointcull

int main(int argc, char** argv) {
  using namespace pointcull;
  std::string baseline, candidate, data_flag;
  int reps = 300;
  flags::FlagTable table("pointcull-filter-ab", kAbout);
  table.String("baseline", &baseline, "directory of the baseline build's libpointcull_cull.so").ValueName("DIR");
  table.String("candidate", &candidate, "directory of the candidate build's libpointcull_cull.so").ValueName("DIR");
  table.String("data", &data_flag, "test data directory (real/ under it)")
      .ValueName("DIR")
      .Env("POINTCULL_DATA_DIR")
      .DefaultText("../shared/data");
  table.Int("reps", &reps, 10, 100000, "timed pairs of calls per frame");
  if (auto exit_code = table.ParseCommandLine(argc, argv)) return *exit_code;
  if (baseline.empty() || candidate.empty()) {
    std::fprintf(stderr, "--baseline and --candidate are required\n");
    return 2;
  }
  LoadedFilter filter[2];
  if (!filter[0].Open(baseline) || !filter[1].Open(candidate)) return 1;
  if (filter[0].handle() == filter[1].handle()) {
    std::fprintf(stderr, "%s and %s are one library file: the loader maps it once, so there is nothing to compare\n",
                 baseline.c_str(), candidate.c_str());
    return 1;
  }
  if (dlsym(RTLD_DEFAULT, kApplySymbol) != nullptr) {
    std::fprintf(stderr, "a libpointcull_cull is loaded globally: it would take the two copies' own calls\n");
    return 1;
  }
  std::printf("baseline:  %s\ncandidate: %s\n", filter[0].LoadedFrom().c_str(), filter[1].LoadedFrom().c_str());
  FilterOptions budget;
  budget.max_voxels = 3000;  // a tenth of a room's voxels: the nearest-first path stops early
  LoadedFilter budgeted[2];
  if (!budgeted[0].Open(baseline, budget) || !budgeted[1].Open(candidate, budget)) return 1;
  const std::string data = bench::DataDir(data_flag);
  std::printf("%-38s %9s %9s %8s %8s %8s %9s\n", "frame", "base_us", "cand_us", "ratio", "p25", "p75", "identical");
  bool all_identical = true;
  for (const std::string& name : bench::kVgaFrames) {
    auto frame = LoadPcd(data + "/real/" + name);
    if (!frame.ok()) {
      std::printf("%-38s %s\n", name.c_str(), frame.status().ToString().c_str());
      return 1;
    }
    FilteredFrame out[2];
    std::vector<double> times[2], ratios;
    constexpr int kWarm = 4;
    // Strictly alternating, so that every call follows one of the other build (a build called
    // twice in a row finds its buffers warm: 0.9 / 1.1 ratios between two copies of one build).
    for (int r = 0; r < reps + kWarm; ++r) {
      double pair[2];
      for (int k = 0; k < 2; ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        filter[k].Apply(*frame, out[k]);
        pair[k] = 1000.0 * bench::MsSince(t0);
      }
      if (r < kWarm) continue;
      times[0].push_back(pair[0]);
      times[1].push_back(pair[1]);
      ratios.push_back(pair[1] / pair[0]);
    }
    const bool identical = SameOutput(out[0], out[1]) && SameOnEveryPath(filter, budgeted, *frame);
    all_identical = all_identical && identical;
    std::printf("%-38s %9.0f %9.0f %8.3f %8.3f %8.3f %9s\n", name.c_str(), bench::Percentile(times[0], 0.5),
                bench::Percentile(times[1], 0.5), bench::Percentile(ratios, 0.5), bench::Percentile(ratios, 0.25),
                bench::Percentile(ratios, 0.75), identical ? "yes" : "NO");
  }
  return all_identical ? 0 : 1;
}
