// pointcull-filter-bench: the SDK's decision (filter + voxelize + entropy + decide) and codecs on the
// real VGA frames, beside the same work done with stock PCL; and filter quality on the 45 labelled
// mOSD scenes. Prints tables; exits non-zero when a target of the SDK is missed.
//   pointcull-filter-bench [--data DIR] [--reps N] [--skip-reference] [--only speed|codec|quality]
#include <malloc.h>
#include <pcl/kdtree/kdtree_flann.h>
#include <pcl/point_types.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/cull_policy.h"
#include "pointcull/frame_filter.h"
#include "pointcull/object_guard.h"
#include "pointcull/pcd_io.h"
#include "pointcull/scene_entropy.h"
#include "flags/codec_choices.h"
#include "flags/flag_table.h"
#include "bench/bench_support.h"
#include "reference/pcl_reference.h"

namespace pointcull {
namespace {

struct Args {
  std::string data;
  int reps = 20;
  bool reference = true;
  std::string only;
  EncodeOptions encode;
};

constexpr const char* kAbout =
    "usage: pointcull-filter-bench [--data DIR] [--reps N] [--skip-reference]\n"
    "                              [--only speed|codec|quality]\n"
    "                              [--draco-step M] [--color-bits N] [--speed S]\n"
    "The SDK's decision (filter + voxelize + entropy + decide) and codecs on the real VGA frames,\n"
    "beside the same work done with stock PCL, and filter quality on the mOSD scenes; exits 1\n"
    "when a target is missed.\n";

bool speed_ok = true, codec_ok = true, quality_ok = true;
std::string codec_notes;

constexpr double kTargetMs = 2.0;
constexpr double kTargetFloorRatio = 6.0;

// The memory-read floor: the median time to read every byte of the frame once (summed as 32-bit
// words, which the compiler vectorises), measured like the decision: the same frame, warm, in the
// same run. No decision can take less.
double MemoryReadFloorMs(const PointCloud& cloud, int reps) {
  const std::size_t words = cloud.points.size() * sizeof(PointXYZRGB) / sizeof(std::uint32_t);
  std::vector<double> times;
  volatile std::uint32_t sink = 0;
  for (int r = 0; r < reps + 2; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    std::uint32_t sum = 0;
    const auto* bytes = reinterpret_cast<const unsigned char*>(cloud.points.data());
    for (std::size_t i = 0; i < words; ++i) {
      std::uint32_t w;
      std::memcpy(&w, bytes + 4 * i, sizeof w);
      sum += w;
    }
    sink = sink + sum;
    if (r >= 2) times.push_back(bench::MsSince(t0));
  }
  return bench::Percentile(times, 0.5);
}

void SpeedTable(const Args& a) {
  std::printf("\n== Decision time per VGA frame (one core; filter + voxelize + entropy + object guard + decide) ==\n");
  std::printf("targets: sdk_med <= %.0f ms and <= %.0fx floor_ms (reading the frame once, same run)\n", kTargetMs,
              kTargetFloorRatio);
  std::printf("%-38s %8s %8s %8s %8s %8s %7s %9s %9s %8s\n", "frame", "points", "kept_vx", "sdk_med",
              "sdk_p90", "floor_ms", "x_floor", "stock_ms", "stock_sor", "speedup");
  for (const std::string& name : bench::kVgaFrames) {
    auto cloud = LoadPcd(a.data + "/real/" + name);
    if (!cloud.ok()) {
      std::printf("%-38s %s\n", name.c_str(), cloud.status().ToString().c_str());
      speed_ok = false;
      continue;
    }
    FrameFilter filter;
    CullPolicy policy;
    ObjectCounter objects;  // the culler's object guard, on by default
    FilteredFrame out;
    std::vector<double> times, guard_times;
    std::uint32_t counted = 0;
    for (int r = 0; r < a.reps + 2; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      filter.Apply(*cloud, out);
      const double h = SceneEntropy(out.voxel_counts);
      const auto t1 = std::chrono::steady_clock::now();
      const bool guarded = out.cloud.size() <= ObjectGuardOptions{}.max_voxels;  // as the culler does
      counted = guarded ? objects.Count(out.cloud, out.voxel_counts) : 0;
      const double guard_ms = bench::MsSince(t1);
      policy.Decide(h, std::chrono::steady_clock::now(), counted == 0);
      const double ms = bench::MsSince(t0);
      if (r >= 2) {  // the first two warm the buffers
        times.push_back(ms);
        guard_times.push_back(guard_ms);
      }
    }
    const double med = bench::Percentile(times, 0.5);
    const double floor = MemoryReadFloorMs(*cloud, a.reps);
    double stock = 0, sor = 0;
    if (a.reference) {
      std::vector<double> st, so;
      for (int r = 0; r < 3; ++r) {
        auto t = reference::RunStockPipeline(*cloud, 0.8F, 3.5F);
        st.push_back(t.total_ms);
        so.push_back(t.sor_ms);
      }
      stock = bench::Percentile(st, 0.5);
      sor = bench::Percentile(so, 0.5);
    }
    std::printf("%-38s %8zu %8u %8.2f %8.2f %8.3f %6.1fx %9.1f %9.1f %7.0fx\n", name.c_str(), cloud->size(),
                out.stats.kept_voxels, med, bench::Percentile(times, 0.9), floor, med / floor, stock, sor,
                stock > 0 ? stock / med : 0.0);
    std::printf("    stages (last run, us): bin %u, outliers %u, plane %u, output %u; object guard median %.0f us (%u objects)%s\n",
                out.stats.bin_us, out.stats.outlier_us, out.stats.plane_us, out.stats.output_us,
                1000 * bench::Percentile(guard_times, 0.5), counted,
                out.cloud.size() > ObjectGuardOptions{}.max_voxels ? " - over max_voxels: the entropy test decides alone" : "");
    // Issue 20's targets: 2 ms per VGA frame on one core, at most 6x the time to read the frame once.
    if (med > kTargetMs || med > kTargetFloorRatio * floor || (a.reference && stock / med < 50)) speed_ok = false;
  }
}

struct GeometricError {
  double mean_mm = 0, max_mm = 0;
};

// Symmetric nearest-neighbour error between two clouds: the worse direction's mean and the max.
GeometricError Compare(const PointCloud& original, const PointCloud& decoded) {
  auto to_pcl = [](const PointCloud& c) {
    pcl::PointCloud<pcl::PointXYZ>::Ptr out(new pcl::PointCloud<pcl::PointXYZ>);
    for (const auto& p : c.points) out->push_back(pcl::PointXYZ(p.x, p.y, p.z));
    return out;
  };
  auto one_way = [](const pcl::PointCloud<pcl::PointXYZ>::Ptr& from,
                    const pcl::PointCloud<pcl::PointXYZ>::Ptr& to, double& mean, double& max) {
    pcl::KdTreeFLANN<pcl::PointXYZ> tree;
    tree.setInputCloud(to);
    std::vector<int> idx(1);
    std::vector<float> d2(1);
    double sum = 0;
    max = 0;
    for (const auto& p : from->points) {
      tree.nearestKSearch(p, 1, idx, d2);
      const double d = std::sqrt(d2[0]);
      sum += d;
      max = std::max(max, d);
    }
    mean = from->empty() ? 0 : sum / static_cast<double>(from->size());
  };
  auto o = to_pcl(original), d = to_pcl(decoded);
  double m1, x1, m2, x2;
  one_way(d, o, m1, x1);
  one_way(o, d, m2, x2);
  return GeometricError{1000 * std::max(m1, m2), 1000 * std::max(x1, x2)};
}

void CodecTable(const Args& a) {
  std::printf("\n== Wire size of a filtered frame: PCL MED_RES_ONLINE_COMPRESSION_WITH_COLOR vs SDK ==\n");
  std::printf("%-38s %6s | %8s %6s %7s %7s | %8s %6s %7s %7s %7s %6s %7s %7s\n", "frame", "points",
              "pcl_B", "bit/pt", "mean_mm", "max_mm", "sdk_B", "bit/pt", "mean_mm", "max_mm",
              "enc+dec", "ratio", "enc", "dec");
  const EncodeOptions& options = a.encode;
  for (const std::string& name : bench::kVgaFrames) {
    auto cloud = LoadPcd(a.data + "/real/" + name);
    if (!cloud.ok()) continue;
    FrameFilter filter;
    FilteredFrame filtered;
    filter.Apply(*cloud, filtered);
    const PointCloud& f = filtered.cloud;
    PointCloud pcl_decoded;
    const std::string pcl_bytes = reference::PclOctreeCompress(f, &pcl_decoded);
    const GeometricError pcl_err = Compare(f, pcl_decoded);

    std::vector<double> times, encode_times, decode_times;
    std::vector<std::uint8_t> payload;
    PointCloud decoded;
    for (int r = 0; r < std::max(3, a.reps / 2); ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      payload = std::move(EncodePayload(f, options)).value();
      const auto t1 = std::chrono::steady_clock::now();
      decoded = std::move(DecodePayload(payload, DecodeLimits{})).value();
      times.push_back(bench::MsSince(t0));
      encode_times.push_back(bench::MsSince(t0) - bench::MsSince(t1));
      decode_times.push_back(bench::MsSince(t1));
    }
    const GeometricError err = Compare(f, decoded);
    const double n = static_cast<double>(f.size());
    const double ratio = static_cast<double>(pcl_bytes.size()) / static_cast<double>(payload.size());
    std::printf("%-38s %6zu | %8zu %6.1f %7.2f %7.2f | %8zu %6.1f %7.2f %7.2f %6.2fms %5.2fx %5.2fms %5.2fms\n",
                name.c_str(), f.size(), pcl_bytes.size(), 8.0 * pcl_bytes.size() / n,
                pcl_err.mean_mm, pcl_err.max_mm, payload.size(), 8.0 * payload.size() / n,
                err.mean_mm, err.max_mm, bench::Percentile(times, 0.5), ratio,
                bench::Percentile(encode_times, 0.5), bench::Percentile(decode_times, 0.5));
    if (ratio < 2.0 || err.mean_mm > pcl_err.mean_mm || err.max_mm > pcl_err.max_mm) {
      codec_ok = false;
      codec_notes += " size/error missed on " + name + ";";
    }
    if (bench::Percentile(times, 0.5) > 2.0) {
      codec_ok = false;
      codec_notes += " enc+dec over 2 ms on " + name + " (" + std::to_string(f.size()) + " points);";
    }
  }
}

void QualityTable(const Args& a) {
  std::printf("\n== Filter quality on mOSD learn scenes (range 0.4-3.5 m; counted before downsampling) ==\n");
  std::printf("%-10s %8s %8s %9s %8s %9s %8s\n", "scene", "objects", "obj_pts", "obj_kept%",
              "table_pts", "table_rm%", "plane");
  FilterOptions options;
  options.min_range_m = 0.4F;  // mOSD depths start at 0.46 m (learn28), below the Xtion range
  FrameFilter filter(options);
  std::vector<double> survival;
  double worst_table = 100;
  for (int i = 0; i < 45; ++i) {
    const std::string scene = "learn" + std::to_string(i);
    std::vector<std::uint32_t> labels;
    auto cloud = LoadPcd(a.data + "/real/mosd/learn/" + scene + ".pcd", &labels);
    if (!cloud.ok() || labels.size() != cloud->size()) {
      std::printf("%-10s unreadable\n", scene.c_str());
      quality_ok = false;
      continue;
    }
    FilteredFrame out;
    std::vector<std::uint8_t> kept;
    filter.Apply(*cloud, out, &kept);
    std::uint64_t obj = 0, obj_kept = 0, table = 0, table_kept = 0;
    std::map<std::uint32_t, int> objects;
    for (std::size_t p = 0; p < labels.size(); ++p) {
      if (!cloud->points[p].IsFinite()) continue;
      const std::uint32_t l = labels[p];
      if (l >= 1 && l <= 9) {
        ++table;
        table_kept += kept[p];
      } else if (l >= 20) {
        ++obj;
        obj_kept += kept[p];
        objects[l / 10] = 1;
      }
    }
    const double s = obj ? 100.0 * obj_kept / obj : 100.0;
    const double t = table ? 100.0 - 100.0 * table_kept / table : 100.0;
    survival.push_back(s);
    worst_table = std::min(worst_table, t);
    std::printf("%-10s %8zu %8llu %9.1f %8llu %9.1f %8s\n", scene.c_str(), objects.size(),
                static_cast<unsigned long long>(obj), s, static_cast<unsigned long long>(table), t,
                out.stats.plane_found ? "yes" : "no");
    if (s < 85.0 || t < 95.0) quality_ok = false;
  }
  if (survival.empty()) return;
  std::printf("object points kept: min %.1f%%  median %.1f%%;  table points removed: min %.1f%%\n",
              *std::min_element(survival.begin(), survival.end()), bench::Percentile(survival, 0.5),
              worst_table);
  if (bench::Percentile(survival, 0.5) < 92.0) quality_ok = false;
}

}  // namespace
}  // namespace pointcull

int main(int argc, char** argv) {
  // As pointcull-server does: megabyte buffers stay on the heap instead of being mapped per frame.
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  pointcull::Args a;
  std::string data_flag;
  bool skip_reference = false;
  int speed = a.encode.draco_encode_speed;
  pointcull::flags::FlagTable flags("pointcull-filter-bench", pointcull::kAbout);
  flags.String("data", &data_flag, "test data directory (real/ and real/mosd/ under it)")
      .ValueName("DIR")
      .Env("POINTCULL_DATA_DIR")
      .DefaultText("../shared/data");
  flags.Int("reps", &a.reps, 1, 100000, "timed runs per frame");
  flags.Switch("skip-reference", &skip_reference, "leave out the stock PCL pipeline");
  flags.Choice("only", &a.only, {"speed", "codec", "quality"}, "run one table").DefaultText("all three");
  flags.Enum("codec", &a.encode.codec, pointcull::flags::CodecChoices(), "codec of the codec table");
  flags.Real("draco-step", &a.encode.draco_position_step_m, 0, 10,
             "Draco position step, m (0 = the fixed bit count)")
      .ValueName("M");
  flags.Int("offset-bits", &a.encode.voxel_offset_bits, 0, 4, "voxel codec: position bits per axis in a voxel");
  flags.Int("voxel-color-bits", &a.encode.voxel_color_bits, 1, 8, "voxel codec: bits per colour channel");
  flags.Int("color-bits", &a.encode.draco_color_bits, 1, 8, "Draco: bits per colour channel");
  flags.Int("speed", &speed, 0, 10, "Draco encoder and decoder speed (0 = smallest, 10 = fastest)").ValueName("S");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  a.reference = !skip_reference;
  a.encode.draco_encode_speed = a.encode.draco_decode_speed = speed;
  a.data = pointcull::bench::DataDir(data_flag);
  if (!std::filesystem::exists(a.data + "/real")) {
    std::cerr << "pointcull-filter-bench: no real data at " << a.data << " (use --data)\n";
    return 2;
  }
  if (a.only.empty() || a.only == "speed") pointcull::SpeedTable(a);
  if (a.only.empty() || a.only == "codec") pointcull::CodecTable(a);
  if (a.only.empty() || a.only == "quality") pointcull::QualityTable(a);
  std::printf("\ntargets: speed %s, codec %s%s, quality %s\n", pointcull::speed_ok ? "met" : "MISSED",
              pointcull::codec_ok ? "met" : "MISSED", pointcull::codec_notes.c_str(),
              pointcull::quality_ok ? "met" : "MISSED");
  return pointcull::speed_ok && pointcull::codec_ok && pointcull::quality_ok ? 0 : 1;
}
