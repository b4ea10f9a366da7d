// pointcull-vision-bench: the server's vision pipeline, measured.
//   --only speed         payload -> result on the real VGA frames after the SDK's filtering, beside
//                        stock PCL (kd-tree EuclideanClusterExtraction + NormalEstimation); stage
//                        breakdown; 2 sessions on 2 threads
//   --only segmentation  mOSD: share of ground-truth objects recovered as one cluster (IoU >= 0.8),
//                        PointCull beside stock PCL (supervoxels + LCCP; EuclideanClusterExtraction),
//                        then the segmentation's parameters by leave-one-group-out cross-validation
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
#include "bench/mosd_scenes.h"
#include "bench/segmentation_cv.h"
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
                                  const service::SupportPlane& plane, service::SessionVision& session,
                                  Codec codec = Codec::kVoxel) {
  service::FrameInput in;
  in.sequence = 1;
  in.codec = codec;
  in.payload = std::string_view(reinterpret_cast<const char*>(payload.data()), payload.size());
  in.declared_points = points;
  in.support_plane = plane;
  return processor.Process(in, &session);
}

// What a frame costs the server when the client did not filter it: the sensor's whole organized
// VGA frame, NaN pixels and all, as RAW (issue 21: bounded by voxelizing on arrival).
void UnfilteredTable(const Args& a, const service::FrameProcessor& processor, const FramePipeline& pipeline) {
  std::printf("\n== Unfiltered frames: the sensor's whole VGA frame as RAW (NaN pixels flagged), one core ==\n");
  std::printf("target: median <= 15 ms. After its plane, at most %u voxels (the nearest) are analysed; depth_m:\n"
              "how deep the analysed part reaches (0: all of the frame), objects: what the frame's result holds\n",
              pipeline.options().max_unfiltered_voxels);
  std::printf("%-38s %7s %7s %8s %8s | %8s %8s %8s %8s | %7s %7s\n", "frame", "points", "valid", "med_ms", "p99_ms",
              "decode", "segment", "normals", "describe", "depth_m", "objects");
  for (const std::string& name : bench::kVgaFrames) {
    auto raw = LoadPcd(a.data + "/real/" + name);
    if (!raw.ok()) {
      ok_speed = false;
      continue;
    }
    auto payload = EncodePayload(*raw, EncodeOptions{.codec = Codec::kRaw});
    if (!payload.ok()) {
      std::printf("%-38s %s\n", name.c_str(), payload.status().ToString().c_str());
      ok_speed = false;
      continue;
    }
    service::SessionVision session(pipeline.options(), service::ThresholdPolicyConfig{}, 0.02);
    std::vector<double> times;
    std::vector<double> stage_sum(4, 0);
    std::uint32_t valid = 0;
    float depth = 0;
    std::size_t objects = 0;
    const int reps = std::max(5, a.reps / 3);
    for (int r = 0; r < reps + 1; ++r) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto out = ProcessOnce(processor, *payload, static_cast<std::uint32_t>(raw->size()), std::nullopt,
                                   session, Codec::kRaw);
      const double ms = bench::MsSince(t0);
      if (!out.error.ok()) {
        std::printf("%-38s %s\n", name.c_str(), out.error.ToString().c_str());
        ok_speed = false;
        break;
      }
      if (r < 1) continue;
      valid = out.decoded_points;
      depth = out.analysed_depth_m;
      objects = out.objects.size();
      times.push_back(ms);
      const std::uint32_t st[4] = {out.times.decode_us, out.times.segment_us, out.times.normals_us,
                                   out.times.describe_us};
      for (int k = 0; k < 4; ++k) stage_sum[static_cast<std::size_t>(k)] += st[k] / 1000.0;
    }
    if (times.empty()) continue;
    const double n = static_cast<double>(times.size());
    // Issue 21's bound: a client's whole VGA frame costs the server at most 15 ms (voxelized on
    // arrival nearest first, then at most max_unfiltered_voxels voxels analysed).
    if (bench::Percentile(times, 0.5) > 15.0) ok_speed = false;
    std::printf("%-38s %7zu %7u %8.2f %8.2f | %8.2f %8.2f %8.2f %8.2f | %7.2f %7zu\n", name.c_str(), raw->size(),
                valid, bench::Percentile(times, 0.5), bench::Percentile(times, 0.99), stage_sum[0] / n,
                stage_sum[1] / n, stage_sum[2] / n, stage_sum[3] / n, depth, objects);
  }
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
  const std::vector<std::string>& frames = bench::kVgaFrames;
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
    if ((typical && med > 6.0) || (!typical && med > 50.0) || stock_med / med < 2.0) ok_speed = false;
  }
  if (!only_throughput) UnfilteredTable(a, processor, pipeline);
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

using bench::GroundTruthObjects;
using bench::kRecoveredIoU;
using bench::LoadMosd;
using bench::MosdFilter;
using bench::MosdFrame;
using bench::MosdPipeline;
using bench::MosdScenes;
using bench::Scene;
using bench::SceneScore;

// Target of issue 19 on the learn set: held out (leave one group out), every group at or above
// LCCP (as the issue measured it: no sanity criterion) and >= 80 % of all objects, and no group
// more than 10 points below its all-in figure.
void PrintCrossValidation(const std::vector<Scene>& scenes, const std::vector<MosdFrame>& frames,
                          const std::vector<SceneScore>& lccp) {
  std::printf("\n== Segmentation parameters by leave-one-group-out cross-validation ==\n");
  const auto t0 = std::chrono::steady_clock::now();
  const bench::CrossValidation cv =
      bench::LeaveOneGroupOut(scenes, frames, bench::SegmentationGrid(MosdPipeline()));
  std::printf("%zu candidates (convexity segmenter x rim merge) on %zu scenes in %.0f s; chosen by objects"
              " recovered, then the grid neighbours' mean, then summed IoU\n", cv.candidates.size(), scenes.size(),
              bench::MsSince(t0) / 1000);
  auto group_score = [](const std::vector<SceneScore>& scores, const std::string& group) {
    std::pair<int, int> r{0, 0};
    for (const SceneScore& s : scores) {
      if (s.group == group) r.first += s.recovered, r.second += s.objects;
    }
    return r;
  };
  std::printf("%-14s | %-17s | %-17s | %-13s | %s\n", "group", "held out (LOGO)", "all-in choice", "PCL LCCP",
              "chosen without the group");
  int held = 0, objects = 0, all_in = 0;
  bool met = true;
  for (const auto& fold : cv.folds) {
    const auto in = group_score(cv.scores[cv.all_in], fold.held_out);
    const auto anchor = group_score(lccp, fold.held_out);
    const double held_pct = fold.objects ? 100.0 * fold.recovered / fold.objects : 0;
    const double in_pct = in.second ? 100.0 * in.first / in.second : 0;
    std::printf("%-14s | %3d/%-3d %6.1f%%    | %3d/%-3d %6.1f%%    | %3d/%-3d      | %s\n", fold.held_out.c_str(),
                fold.recovered, fold.objects, held_pct, in.first, in.second, in_pct, anchor.first, anchor.second,
                cv.candidates[fold.chosen].name.c_str());
    held += fold.recovered, objects += fold.objects, all_in += in.first;
    if (fold.recovered < anchor.first || held_pct < in_pct - 10.0) met = false;
  }
  const double held_pct = objects ? 100.0 * held / objects : 0;
  std::printf("%-14s | %3d/%-3d %6.1f%%    | %3d/%-3d %6.1f%%    |\n", "all", held, objects, held_pct, all_in,
              objects, objects ? 100.0 * all_in / objects : 0);
  if (held_pct < 80.0) met = false;
  std::printf("all-in choice: %s\n", cv.candidates[cv.all_in].name.c_str());
  // The server's defaults must be that choice, and the pipeline itself must score as the search did.
  const bool defaults = bench::SameSegmentation(MosdPipeline(), cv.candidates[cv.all_in].options);
  int pipeline_recovered = 0;
  for (std::size_t k = 0; k < scenes.size(); ++k) {
    pipeline_recovered += bench::Score(scenes[k], frames[k], bench::PointCullClusters(frames[k], MosdPipeline())).recovered;
  }
  std::printf("the server's defaults are the all-in choice: %s; the pipeline with them recovers %d (the search: %d)\n",
              defaults ? "yes" : "NO", pipeline_recovered, all_in);
  if (!defaults || pipeline_recovered != all_in) met = false;
  std::printf("cross-validation target (held out: every group >= LCCP, all >= 80 %%, no group > 10 points"
              " below all-in): %s\n", met ? "met" : "MISSED");
  if (!met) ok_segmentation = false;
}

void SegmentationTable(const Args& a) {
  std::printf("\n== Segmentation on mOSD: ground-truth objects recovered as one cluster (IoU >= 0.8 over"
              " all of the object's points) ==\n"
              "PointCull: client filter, then the pipeline's clusters (voxels mapped back to points).\n"
              "PCL LCCP / Euclidean: finite points at z 0.4-3.5 m, RANSAC plane (1 cm) removed, then\n"
              "  supervoxels (7.5 mm / 3 cm) + LCCP (10 deg, smoothness 0.1, k 0; LCCP+SC: with the\n"
              "  sanity criterion), or EuclideanClusterExtraction (1.5 cm, >= 40 points).\n");
  FrameFilter filter(MosdFilter());
  const service::PipelineOptions options = MosdPipeline();
  constexpr int kMethods = 4;
  const char* const names[kMethods] = {"PointCull", "LCCP", "LCCP+SC", "Euclidean"};
  std::vector<SceneScore> runs[kMethods];
  std::vector<SceneScore> pointcull_on_input;  // PointCull over the points the server receives
  std::vector<Scene> scenes;
  std::vector<MosdFrame> frames;
  reference::PclLccpOptions sanity;
  sanity.sanity_criterion = true;
  for (const Scene& scene : MosdScenes(a.data)) {
    MosdFrame f;
    if (!LoadMosd(a.data, scene.index, filter, f)) {
      ok_segmentation = false;
      continue;
    }
    double describe_ms = 0;
    const std::vector<int> pointcull = bench::PointCullClusters(f, options, &describe_ms);
    std::vector<std::uint8_t> kept(f.raw.size(), 0);
    for (std::size_t i = 0; i < f.raw.size(); ++i) kept[i] = f.to_voxel[i] != FrameFilter::kDropped ? 1 : 0;
    runs[0].push_back(bench::Score(scene, f, pointcull));
    runs[0].back().ms = describe_ms;
    runs[0].back().prep_ms = f.filter_ms;
    pointcull_on_input.push_back(bench::Score(scene, f, pointcull, &kept));

    const reference::PclSegmentation pcl[3] = {reference::PclLccpSegmentation(f.raw),
                                               reference::PclLccpSegmentation(f.raw, sanity),
                                               reference::PclEuclideanSegmentation(f.raw)};
    for (int m = 1; m < kMethods; ++m) {
      runs[m].push_back(bench::Score(scene, f, pcl[m - 1].cluster_of_point));
      runs[m].back().ms = pcl[m - 1].segment_ms;
      runs[m].back().prep_ms = pcl[m - 1].prep_ms;
    }

    if (a.verbose) {
      if (runs[0].size() == 1) {
        std::printf("%-8s %-14s %7s |", "scene", "group", "objects");
        for (const char* n : names) std::printf(" %9s", n);
        std::printf(" |");
        for (const char* n : names) std::printf(" %9s", (std::string(n).substr(0, 6) + "_ms").c_str());
        std::printf("\n");
      }
      std::printf("learn%-3d %-14s %7d |", scene.index, scene.group.c_str(), runs[0].back().objects);
      for (const auto& r : runs) std::printf(" %9d", r.back().recovered);
      std::printf(" |");
      for (const auto& r : runs) std::printf(" %9.1f", r.back().ms);
      std::printf("\n");
      for (int m = 0; m < kMethods; ++m) {
        for (const auto& [id, iou] : runs[m].back().best_iou) {
          if (iou < kRecoveredIoU) std::printf("    %-9s missed object %u: best IoU %.2f\n", names[m], id, iou);
        }
      }
    }
    scenes.push_back(scene);
    frames.push_back(std::move(f));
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
  std::printf("%-14s %7s |", "group", "objects");
  for (const char* n : names) std::printf(" %-14s |", n);
  std::printf("| %s\n", "PointCull on server's input");
  auto row = [&](const std::string& label, const std::string* group) {
    std::printf("%-14s %7d |", label.c_str(), count(runs[0], group).objects);
    for (const auto& r : runs) {
      const Counts m = count(r, group);
      std::printf(" %5d %6.1f%% |", m.recovered, percent(m));
    }
    const Counts in = count(pointcull_on_input, group);
    std::printf("| %5d %6.1f%%\n", in.recovered, percent(in));
    return percent(in);
  };
  for (const std::string& group : bench::GroupsOf(scenes)) {
    const double share = row(group, &group);
    if ((group == "boxes" || group == "cylindric") && share < 85.0) ok_segmentation = false;
  }
  row("all", nullptr);

  std::printf("\ntime per scene, ms (median / max over %zu scenes, one core):\n", runs[0].size());
  std::printf("%-10s %-44s %15s %15s %15s\n", "method", "preprocessing", "preprocessing", "segmentation",
              "total");
  const char* const prep_names[kMethods] = {"client filter (range, outliers, plane, voxels)",
                                            "PassThrough z + RANSAC plane", "PassThrough z + RANSAC plane",
                                            "PassThrough z + RANSAC plane"};
  for (int m = 0; m < kMethods; ++m) {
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
  if (!scenes.empty()) PrintCrossValidation(scenes, frames, runs[1]);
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
