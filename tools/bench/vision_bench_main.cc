// pointcull-vision-bench: the server's vision pipeline, measured.
//   --only speed         payload -> result on the real VGA frames after the SDK's filtering, beside
//                        stock PCL (kd-tree EuclideanClusterExtraction + NormalEstimation); stage
//                        breakdown; 2 sessions on 2 threads
//   --only segmentation  mOSD: share of ground-truth objects recovered as one cluster (IoU >= 0.8),
//                        PointCull beside stock PCL (supervoxels + LCCP; EuclideanClusterExtraction)
//   --only real-model    mOSD box vs cylinder model, leave-one-scene-out accuracy
//   pointcull-vision-bench [--data DIR] [--reps N] [--only ...]
#include <malloc.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/frame_filter.h"
#include "pointcull/pcd_io.h"
#include "core/frame_pipeline.h"
#include "core/frame_processor.h"
#include "core/normals.h"
#include "core/svm_classifier.h"
#include "core/svm_training.h"
#include "flags/flag_table.h"
#include "models/default_model.h"
#include "bench/bench_support.h"
#include "reference/pcl_reference.h"
#include "reference/pcl_segmentation_reference.h"

namespace pointcull {
namespace {

using service::FramePipeline;
using service::StageTimes;

struct Args {
  std::string data;
  int reps = 30;
  std::string only;
  bool verbose = false;
};

bool ok_speed = true, ok_segmentation = true, ok_model = true;

service::FrameOutcome ProcessOnce(const service::FrameProcessor& processor,
                                  const std::vector<std::uint8_t>& payload, std::uint32_t points,
                                  const service::SupportPlane& plane, service::SessionVision& session) {
  service::FrameInput in;
  in.sequence = 1;
  in.codec = Codec::kVoxel;
  in.payload = std::string_view(reinterpret_cast<const char*>(payload.data()), payload.size());
  in.declared_points = points;
  in.support_plane = plane;
  return processor.Process(in, &session);
}

void SpeedTable(const Args& a, const service::SvmClassifier& model) {
  std::printf("\n== Server pipeline, payload -> result, one core, real VGA frames after SDK filtering ==\n");
  std::printf("%-38s %6s %8s %8s %8s | %8s %8s %8s %8s %8s %8s | %9s %7s\n", "frame", "points",
              "med_ms", "p99_ms", "max_ms", "decode", "segment", "normals", "describe", "classify",
              "track", "stock_ms", "speedup");
  const FramePipeline pipeline(service::PipelineOptions{}, &model);
  service::FrameProcessorOptions po;
  const service::FrameProcessor processor(po, &pipeline);
  const bool only_throughput = a.only == "throughput";
  const std::vector<std::string> frames = {"milk_cartoon_all_small_clorox.pcd",
                                           "table_scene_mug_stereo_textured.pcd", "office1.pcd"};
  struct Encoded {
    std::vector<std::uint8_t> payload;
    std::uint32_t points;
    service::SupportPlane plane;
  };
  std::vector<Encoded> payloads;
  for (const std::string& name : frames) {
    auto raw = LoadPcd(a.data + "/real/" + name);
    if (!raw.ok()) {
      ok_speed = false;
      continue;
    }
    FrameFilter filter;
    FilteredFrame f;
    filter.Apply(*raw, f);
    auto payload = EncodePayload(f.cloud, EncodeOptions{});
    if (!payload.ok()) continue;
    const auto points = static_cast<std::uint32_t>(f.cloud.size());
    const service::SupportPlane plane = service::SupportPlaneOf(f.stats);
    payloads.push_back(Encoded{*payload, points, plane});
    if (only_throughput) continue;
    service::SessionVision session(pipeline.options(), service::ThresholdPolicyConfig{}, 0.02);
    std::vector<double> times;
    StageTimes st{};
    std::vector<double> stage_sum(6, 0);
    for (int r = 0; r < a.reps + 2; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto out = ProcessOnce(processor, *payload, points, plane, session);
      const double ms = bench::MsSince(t0);
      if (r < 2) continue;
      times.push_back(ms);
      st = out.times;
      const std::uint32_t s[6] = {st.decode_us, st.segment_us, st.normals_us, st.describe_us,
                                  st.classify_us, st.track_us};
      for (int k = 0; k < 6; ++k) stage_sum[static_cast<std::size_t>(k)] += s[k] / 1000.0;
    }
    std::vector<double> stock;
    for (int r = 0; r < 5; ++r) {
      stock.push_back(reference::RunStockSegmentationAndNormals(f.cloud, 0.02F, 0.02F, 40, 40000).total_ms);
    }
    const double med = bench::Percentile(times, 0.5), stock_med = bench::Percentile(stock, 0.5);
    const double n = static_cast<double>(times.size());
    std::printf("%-38s %6u %8.2f %8.2f %8.2f | %8.2f %8.2f %8.2f %8.2f %8.2f %8.2f | %9.2f %6.1fx\n",
                name.c_str(), points, med, bench::Percentile(times, 0.99),
                bench::Percentile(times, 1.0), stage_sum[0] / n, stage_sum[1] / n, stage_sum[2] / n,
                stage_sum[3] / n, stage_sum[4] / n, stage_sum[5] / n, stock_med, stock_med / med);
    const bool typical = name != "office1.pcd";
    if ((typical && med > 6.0) || stock_med / med < 2.0) ok_speed = false;
  }
  // Two sessions on two threads against one on one thread: frames per second.
  if (payloads.size() >= 2) {
    auto run = [&](int sessions) {
      const int per_session = a.reps * 4;
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<std::thread> threads;
      for (int s = 0; s < sessions; ++s) {
        threads.emplace_back([&, s] {
          service::SvmClassifier::SingleThreadedKernels();
          service::SessionVision session(pipeline.options(), service::ThresholdPolicyConfig{}, 0.02);
          // Every session streams the same mix (milk and mug frames alternating).
          for (int k = 0; k < per_session; ++k) {
            const auto& [payload, points, plane] = payloads[static_cast<std::size_t>(k + s) % 2];
            ProcessOnce(processor, payload, points, plane, session);
          }
        });
      }
      for (auto& t : threads) t.join();
      return sessions * per_session / (bench::MsSince(t0) / 1000.0);
    };
    const double one = run(1), two = run(2);
    std::printf("throughput (milk + mug frames): 1 session on 1 thread %.0f frames/s, 2 sessions on "
                "2 threads %.0f frames/s (%.2fx)\n", one, two, two / one);
  }
}

// ---- mOSD ---------------------------------------------------------------------------------

struct Scene {
  int index;
  std::string group;
};

std::vector<Scene> MosdScenes(const std::string& data) {
  std::vector<Scene> out;
  std::ifstream in(data + "/real/mosd/learn_index.csv");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string split, index, group;
    std::getline(s, split, ',');
    std::getline(s, index, ',');
    std::getline(s, group, ',');
    out.push_back(Scene{std::atoi(index.c_str()), group});
  }
  return out;
}

struct MosdFrame {
  PointCloud raw;
  std::vector<std::uint32_t> labels;
  FilteredFrame filtered;
  std::vector<std::uint32_t> to_voxel;
  double filter_ms = 0;  ///< the client filter on `raw`
};

bool LoadMosd(const std::string& data, int index, FrameFilter& filter, MosdFrame& f) {
  auto raw = LoadPcd(data + "/real/mosd/learn/learn" + std::to_string(index) + ".pcd", &f.labels);
  if (!raw.ok() || f.labels.size() != raw->size()) return false;
  f.raw = std::move(raw).value();
  const auto t0 = std::chrono::steady_clock::now();
  filter.Apply(f.raw, f.filtered, nullptr, &f.to_voxel);
  f.filter_ms = bench::MsSince(t0);
  return true;
}

FilterOptions MosdFilter() {
  FilterOptions o;
  o.min_range_m = 0.4F;  // mOSD depths start at 0.46 m
  return o;
}

service::PipelineOptions MosdPipeline() {
  service::PipelineOptions o;
  o.remove_leftover_plane = false;  // the client removed the table; keep voxel indices stable
  return o;
}

// Ground-truth objects (label / 10 >= 2) as sets of original point indices.
std::map<std::uint32_t, std::vector<std::uint32_t>> GroundTruthObjects(const MosdFrame& f) {
  std::map<std::uint32_t, std::vector<std::uint32_t>> objects;
  for (std::size_t i = 0; i < f.labels.size(); ++i) {
    if (f.labels[i] >= 20 && f.raw.points[i].IsFinite()) objects[f.labels[i] / 10].push_back(static_cast<std::uint32_t>(i));
  }
  return objects;
}

// PointCull's clusters over the raw frame: the pipeline's Describe on the filtered frame, each raw
// point in the cluster of the voxel it went into (-1: dropped by the filter or in no cluster).
// `options.remove_leftover_plane` is forced off: removing a plane renumbers the voxels, and
// to_voxel would no longer point at them. `describe_ms` receives Describe's time.
std::vector<int> PointCullClusters(const MosdFrame& f, const service::PipelineOptions& options,
                                   double* describe_ms = nullptr) {
  service::PipelineOptions o = options;
  o.remove_leftover_plane = false;
  const FramePipeline pipeline(o, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  const auto described = pipeline.Describe(f.filtered.cloud, service::SupportPlaneOf(f.filtered.stats));
  if (describe_ms != nullptr) *describe_ms = bench::MsSince(t0);
  std::vector<int> cluster_of_voxel(f.filtered.cloud.size(), -1);
  for (std::size_t c = 0; c < described.clusters.size(); ++c) {
    for (std::uint32_t v : described.clusters[c].indices) cluster_of_voxel[v] = static_cast<int>(c);
  }
  std::vector<int> cluster_of_point(f.raw.size(), -1);
  for (std::size_t i = 0; i < f.raw.size(); ++i) {
    const std::uint32_t v = f.to_voxel[i];
    if (v != FrameFilter::kDropped) cluster_of_point[i] = cluster_of_voxel[v];
  }
  return cluster_of_point;
}

constexpr double kRecoveredIoU = 0.8;

// One method on one scene.
struct SceneScore {
  std::string group;
  int index = 0;
  int objects = 0;
  int recovered = 0;   ///< objects whose best IoU >= kRecoveredIoU
  double ms = 0;       ///< the segmentation (PointCull: Describe; PCL: supervoxels + LCCP, or EC)
  double prep_ms = 0;  ///< what ran before it (PointCull: the client filter; PCL: range + plane)
  std::vector<std::pair<std::uint32_t, double>> best_iou;  ///< (object id, best IoU), by id
};

// Every ground-truth object's best IoU against any cluster of `cluster_of_point` (per raw point,
// -1 = none). A cluster's size and an object's size count raw points. With `only`, both count just
// the points with only[i] != 0 (the "server's input" figure: the points the client filter kept).
SceneScore Score(const Scene& scene, const MosdFrame& f, const std::vector<int>& cluster_of_point,
                 const std::vector<std::uint8_t>* only = nullptr) {
  SceneScore s;
  s.group = scene.group;
  s.index = scene.index;
  auto counted = [&](std::size_t i) { return only == nullptr || (*only)[i] != 0; };
  std::map<int, std::size_t> cluster_points;
  for (std::size_t i = 0; i < cluster_of_point.size(); ++i) {
    if (cluster_of_point[i] >= 0 && counted(i)) ++cluster_points[cluster_of_point[i]];
  }
  for (const auto& [id, points] : GroundTruthObjects(f)) {
    std::map<int, std::size_t> overlap;
    std::size_t size = 0;
    for (std::uint32_t i : points) {
      if (!counted(i)) continue;
      ++size;
      if (cluster_of_point[i] >= 0) ++overlap[cluster_of_point[i]];
    }
    double best = 0;
    for (const auto& [c, inter] : overlap) {
      const double union_size = static_cast<double>(size + cluster_points[c] - inter);
      best = std::max(best, static_cast<double>(inter) / union_size);
    }
    ++s.objects;
    s.recovered += best >= kRecoveredIoU ? 1 : 0;
    s.best_iou.emplace_back(id, best);
  }
  return s;
}

void SegmentationTable(const Args& a) {
  std::printf("\n== Segmentation on mOSD: ground-truth objects recovered as one cluster (IoU >= 0.8 over"
              " all of the object's points) ==\n"
              "PointCull: client filter, then the pipeline's clusters (voxels mapped back to points).\n"
              "PCL LCCP / Euclidean: finite points at z 0.4-3.5 m, RANSAC plane (1 cm) removed, then\n"
              "  supervoxels (7.5 mm / 3 cm) + LCCP (10 deg, smoothness 0.1, k 0, no sanity criterion), or\n"
              "  EuclideanClusterExtraction (1.5 cm, >= 40 points).\n");
  FrameFilter filter(MosdFilter());
  const service::PipelineOptions options = MosdPipeline();
  const char* const names[3] = {"PointCull", "LCCP", "Euclidean"};
  std::vector<SceneScore> runs[3];
  std::vector<SceneScore> pointcull_on_input;  // PointCull over the points the server receives
  std::vector<std::string> group_order;        // as learn_index.csv lists them
  for (const Scene& scene : MosdScenes(a.data)) {
    MosdFrame f;
    if (!LoadMosd(a.data, scene.index, filter, f)) {
      ok_segmentation = false;
      continue;
    }
    if (std::find(group_order.begin(), group_order.end(), scene.group) == group_order.end()) {
      group_order.push_back(scene.group);
    }
    double describe_ms = 0;
    const std::vector<int> pointcull = PointCullClusters(f, options, &describe_ms);
    std::vector<std::uint8_t> kept(f.raw.size(), 0);
    for (std::size_t i = 0; i < f.raw.size(); ++i) kept[i] = f.to_voxel[i] != FrameFilter::kDropped ? 1 : 0;
    runs[0].push_back(Score(scene, f, pointcull));
    runs[0].back().ms = describe_ms;
    runs[0].back().prep_ms = f.filter_ms;
    pointcull_on_input.push_back(Score(scene, f, pointcull, &kept));

    const auto lccp = reference::PclLccpSegmentation(f.raw);
    runs[1].push_back(Score(scene, f, lccp.cluster_of_point));
    runs[1].back().ms = lccp.segment_ms;
    runs[1].back().prep_ms = lccp.prep_ms;

    const auto euclidean = reference::PclEuclideanSegmentation(f.raw);
    runs[2].push_back(Score(scene, f, euclidean.cluster_of_point));
    runs[2].back().ms = euclidean.segment_ms;
    runs[2].back().prep_ms = euclidean.prep_ms;

    if (a.verbose) {
      if (runs[0].size() == 1) {
        std::printf("%-8s %-14s %7s | %9s %6s %9s | %9s %9s %9s\n", "scene", "group", "objects",
                    "PointCull", "LCCP", "Euclidean", "PC_ms", "LCCP_ms", "Eucl_ms");
      }
      std::printf("learn%-3d %-14s %7d | %9d %6d %9d | %9.1f %9.1f %9.1f\n", scene.index,
                  scene.group.c_str(), runs[0].back().objects, runs[0].back().recovered,
                  runs[1].back().recovered, runs[2].back().recovered, runs[0].back().ms,
                  runs[1].back().ms, runs[2].back().ms);
      for (int m = 0; m < 3; ++m) {
        for (const auto& [id, iou] : runs[m].back().best_iou) {
          if (iou < kRecoveredIoU) std::printf("    %-9s missed object %u: best IoU %.2f\n", names[m], id, iou);
        }
      }
    }
  }

  struct Counts {
    int objects = 0, recovered = 0;
  };
  auto count = [](const std::vector<SceneScore>& scores, const std::string* group) {
    Counts c;
    for (const SceneScore& s : scores) {
      if (group != nullptr && s.group != *group) continue;
      c.objects += s.objects;
      c.recovered += s.recovered;
    }
    return c;
  };
  auto percent = [](const Counts& c) { return c.objects ? 100.0 * c.recovered / c.objects : 0.0; };
  std::printf("%-14s %7s | %-14s | %-14s | %-14s || %s\n", "group", "objects", "PointCull", "PCL LCCP",
              "PCL Euclidean", "PointCull on server's input");
  auto row = [&](const std::string& label, const std::string* group) {
    const Counts c[3] = {count(runs[0], group), count(runs[1], group), count(runs[2], group)};
    const Counts in = count(pointcull_on_input, group);
    std::printf("%-14s %7d |", label.c_str(), c[0].objects);
    for (const Counts& m : c) std::printf(" %5d %6.1f%% |", m.recovered, percent(m));
    std::printf("| %5d %6.1f%%\n", in.recovered, percent(in));
    return percent(in);
  };
  for (const std::string& group : group_order) {
    const double share = row(group, &group);
    if ((group == "boxes" || group == "cylindric") && share < 85.0) ok_segmentation = false;
  }
  row("all", nullptr);

  std::printf("\ntime per scene, ms (median / max over %zu scenes, one core):\n", runs[0].size());
  std::printf("%-10s %-44s %15s %15s %15s\n", "method", "preprocessing", "preprocessing", "segmentation",
              "total");
  const char* const prep_names[3] = {"client filter (range, outliers, plane, voxels)",
                                     "PassThrough z + RANSAC plane", "PassThrough z + RANSAC plane"};
  for (int m = 0; m < 3; ++m) {
    std::vector<double> prep, seg, total;
    for (const SceneScore& s : runs[m]) {
      prep.push_back(s.prep_ms);
      seg.push_back(s.ms);
      total.push_back(s.prep_ms + s.ms);
    }
    auto both = [](const std::vector<double>& v) {
      char text[32];
      std::snprintf(text, sizeof text, "%.1f / %.1f", bench::Percentile(v, 0.5), bench::Percentile(v, 1.0));
      return std::string(text);
    };
    std::printf("%-10s %-44s %15s %15s %15s\n", names[m], prep_names[m], both(prep).c_str(), both(seg).c_str(),
                both(total).c_str());
  }
  std::printf("(PointCull's segmentation: the pipeline's Describe on the filtered frame; LCCP's:"
              " supervoxels + LCCP + labels back to points; Euclidean's: kd-tree + EC)\n");
}

void RealModelTable(const Args& a) {
  std::printf("\n== Real two-class model on mOSD (box: boxes + stacked_boxes; cylinder: cylindric),"
              " leave-one-scene-out ==\n");
  FrameFilter filter(MosdFilter());
  const FramePipeline pipeline(MosdPipeline(), nullptr);
  std::vector<service::TrainingSample> samples;
  for (const Scene& scene : MosdScenes(a.data)) {
    int label = -1;
    if (scene.group == "boxes" || scene.group == "stacked_boxes") label = 0;
    if (scene.group == "cylindric") label = 1;
    if (label < 0) continue;
    MosdFrame f;
    if (!LoadMosd(a.data, scene.index, filter, f)) continue;
    // Each object's voxels: those holding most of its points; normals over the whole frame.
    const service::Neighbourhood nb = service::FindNeighbours(f.filtered.cloud.points, 0.01F, 0.02F);
    const auto normals = service::EstimateNormals(f.filtered.cloud.points, nb);
    for (const auto& [id, points] : GroundTruthObjects(f)) {
      std::map<std::uint32_t, int> votes;
      for (std::uint32_t i : points) {
        if (f.to_voxel[i] != FrameFilter::kDropped) ++votes[f.to_voxel[i]];
      }
      std::vector<std::uint32_t> voxels;
      for (const auto& [v, count] : votes) {
        if (count * 2 >= static_cast<int>(f.filtered.voxel_counts[v])) voxels.push_back(v);
      }
      if (voxels.size() < 20) continue;
      service::TrainingSample s;
      s.x = service::DescribeCluster(f.filtered.cloud.points, normals, voxels, service::DescriptorSettings{});
      s.label = label;
      s.group = "learn" + std::to_string(scene.index);
      samples.push_back(s);
    }
  }
  std::set<std::string> groups;
  for (const auto& s : samples) groups.insert(s.group);
  std::vector<int> truth, predicted;
  for (const std::string& held : groups) {
    std::vector<service::TrainingSample> train, test;
    for (const auto& s : samples) (s.group == held ? test : train).push_back(s);
    service::GridSearchOptions grid;
    grid.folds = 3;
    const auto best = service::GridSearch(train, grid);
    auto model = service::TrainClassifier(train, best.c, best.gamma, {"mosd", "1", {"box", "cylinder"}},
                                          service::DescriptorSettings{}, 1);
    if (!model.ok()) continue;
    for (const auto& s : test) {
      truth.push_back(s.label);
      predicted.push_back((*model)->Predict(s.x).label_id);
    }
  }
  const auto e = service::Evaluate(truth, predicted, 2);
  std::printf("%zu objects from %zu scenes\n%s", samples.size(), groups.size(),
              service::FormatEvaluation(e, {"box", "cylinder"}).c_str());
  if (e.accuracy < 0.9) ok_model = false;
}

}  // namespace
}  // namespace pointcull

int main(int argc, char** argv) {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);  // as pointcull-server does
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  pointcull::Args a;
  std::string data;
  pointcull::flags::FlagTable flags("pointcull-vision-bench",
                                    "usage: pointcull-vision-bench [--data DIR] [--reps N]\n"
                                    "                              [--only speed|throughput|segmentation|real-model]\n"
                                    "The server's vision pipeline measured on the real frames and mOSD scenes;\n"
                                    "exits 1 when a target is missed.\n");
  flags.String("data", &data, "test data directory (real/ and real/mosd/ under it)")
      .ValueName("DIR")
      .Env("POINTCULL_DATA_DIR")
      .DefaultText("../shared/data");
  flags.Int("reps", &a.reps, 1, 100000, "timed runs per frame");
  flags.Switch("verbose", &a.verbose, "segmentation: a row per scene and every object a method missed");
  flags.Choice("only", &a.only, {"speed", "throughput", "segmentation", "real-model"},
               "run one table (throughput: the speed table's two-session line alone)")
      .DefaultText("all");
  if (auto exit_code = flags.ParseCommandLine(argc, argv)) return *exit_code;
  a.data = pointcull::bench::DataDir(data);
  if (!std::filesystem::exists(a.data + "/real")) {
    std::fprintf(stderr, "pointcull-vision-bench: no real data at %s (use --data)\n", a.data.c_str());
    return 2;
  }
  auto model = pointcull::service::SvmClassifier::Parse(pointcull::service::DefaultModelText());
  if (!model.ok()) return 1;
  pointcull::service::SvmClassifier::SingleThreadedKernels();  // one core per frame, as the server
  if (a.only.empty() || a.only == "speed" || a.only == "throughput") pointcull::SpeedTable(a, **model);
  if (a.only.empty() || a.only == "segmentation") pointcull::SegmentationTable(a);
  if (a.only.empty() || a.only == "real-model") pointcull::RealModelTable(a);
  std::printf("\ntargets: speed %s, segmentation %s, real model %s\n", pointcull::ok_speed ? "met" : "MISSED",
              pointcull::ok_segmentation ? "met" : "MISSED", pointcull::ok_model ? "met" : "MISSED");
  return pointcull::ok_speed && pointcull::ok_segmentation && pointcull::ok_model ? 0 : 1;
}
