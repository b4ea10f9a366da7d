// pointcull-train: trains the covariance-descriptor SVM and writes a model file.
//   pointcull-train --views DIR --out MODEL     DIR/<label>/*.pcd, one object per file
//   pointcull-train --sim N --out MODEL         N simulated views around each of the six objects
// Options: see Parse() or --help.
#include <algorithm>
#include <cstdio>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "pointcull/pcd_io.h"
#include "core/clutter_samples.h"
#include "core/frame_pipeline.h"
#include "core/svm_training.h"
#include "core/training_data.h"
#include "flags/flag_table.h"
#include "sim/simulation.h"
#include "train/clutter_scenes.h"

namespace {

using pointcull::service::TrainingSample;

struct Args {
  std::string views, out, model_id = "custom", version = "1";
  int sim = 0, holdout_sim = 0, folds = 5, clutter = 0, scenes = 0, scene_views = 12, holdout_scenes = 0;
  bool scene_unknown = false;
  std::uint64_t seed = 1;
  float min_range = 0.8F;
};

constexpr const char* kAbout =
    "usage: pointcull-train (--views DIR | --sim N) --out MODEL [--folds K] [--seed S]\n"
    "                       [--model-id ID] [--version TEXT] [--min-range M] [--holdout-sim N]\n"
    "Trains the covariance-descriptor SVM (grid search over C and gamma, K-fold cross-validation)\n"
    "on labelled views and writes a model file.\n";

// Returns the exit status when the program should stop now (--help, a bad command line).
std::optional<int> Parse(int argc, char** argv, Args& a) {
  pointcull::flags::FlagTable t("pointcull-train", kAbout);
  t.String("views", &a.views, "labelled views: DIR/<label>/*.pcd, one object per file").ValueName("DIR");
  t.Int("sim", &a.sim, 1, 10000, "N simulated views (one revolution) around each of the six objects")
      .DefaultText("");
  t.String("out", &a.out, "model file to write").ValueName("MODEL").Required();
  t.Int("folds", &a.folds, 2, 100, "cross-validation folds").ValueName("K");
  t.Int("seed", &a.seed, std::uint64_t{0}, std::numeric_limits<std::uint64_t>::max(),
        "seed of the folds, the SVM and the simulated views")
      .ValueName("S");
  t.String("model-id", &a.model_id, "model id written into the model").ValueName("ID");
  t.String("version", &a.version, "model version written into the model");
  t.Real("min-range", &a.min_range, 0, 3.5, "nearest depth the frame filter keeps, m").ValueName("M");
  t.Int("holdout-sim", &a.holdout_sim, 0, 10000,
        "also classify N held-out simulated views per object and report (0 = none; with --sim)");
  t.Int("scenes", &a.scenes, 0, 10000,
        "N random cluttered tables (never the test sets): the clusters that are most of one\n"
        "object, labelled by the simulator's truth, as samples of its class: views of the six\n"
        "objects as clutter shows them, occluded in part (with --sim)");
  t.Int("scene-views", &a.scene_views, 1, 1000, "views of each cluttered table (--scenes)");
  t.Switch("scene-unknown", &a.scene_unknown,
           "also the tables' fragments, merges and floor remnants, as the class \"unknown\"");
  t.Int("holdout-scenes", &a.holdout_scenes, 0, 10000,
        "also classify the object clusters of N other cluttered tables and report (with --sim)");
  t.Int("clutter", &a.clutter, 0, 100000,
        "N fragments and N merges of the views' objects as the class \"unknown\" (0 = none)")
      .DefaultText("0: on the simulator's test laps a class made of these took most real objects with it");
  if (auto exit_code = t.ParseCommandLine(argc, argv)) return exit_code;
  if (a.views.empty() == (a.sim == 0)) return t.UsageError("give --views DIR or --sim N (one of them)");
  return std::nullopt;
}

void Progress(const char* what, int done, int total) {
  const int width = 40, filled = total ? done * width / total : width;
  std::fprintf(stderr, "\r%-10s [%s%s] %d/%d", what, std::string(static_cast<std::size_t>(filled), '#').c_str(),
               std::string(static_cast<std::size_t>(width - filled), '.').c_str(), done, total);
  if (done == total) std::fprintf(stderr, "\n");
}

// Simulated single-object views: every object class, `frames` views a revolution, starting at
// `phase` of a step (held-out views sit between the training ones).
std::vector<TrainingSample> SimulatedSamples(int frames, double phase, std::uint64_t seed,
                                             pointcull::FrameFilter& filter,
                                             const pointcull::service::FramePipeline& pipeline,
                                             const char* what, std::vector<std::vector<pointcull::PointXYZRGB>>& objects) {
  std::vector<TrainingSample> samples;
  const auto classes = pointcull::sim::AllClasses();
  const int total = frames * static_cast<int>(classes.size());
  int done = 0;
  pointcull::sim::Renderer renderer;
  pointcull::sim::SimFrame frame;
  for (std::size_t c = 0; c < classes.size(); ++c) {
    pointcull::sim::Capture capture;
    capture.name = pointcull::sim::ClassName(classes[c]);
    capture.scene = pointcull::sim::MakeSingleObjectScene(classes[c]);
    auto orbit = pointcull::sim::TrainingOrbit(frames);
    orbit.start_angle_rad = static_cast<float>(phase * 2 * 3.14159265358979 / frames);
    capture.poses = pointcull::sim::Orbit(0, 0, orbit);
    for (std::size_t k = 0; k < capture.poses.size(); ++k) {
      pointcull::sim::RenderCaptureFrame(renderer, capture, k, seed, frame);
      std::vector<pointcull::PointXYZRGB> object;
      if (auto s = pointcull::service::SampleFromView(frame.cloud, filter, pipeline,
                                                      static_cast<int>(c), capture.name, &object)) {
        samples.push_back(*s);
        objects.push_back(std::move(object));
      }
      Progress(what, ++done, total);
    }
  }
  return samples;
}

// `count` fragments and `count` merges (pairs of different labels) of the samples' objects, as
// samples of `unknown_label`; deterministic for `seed`.
std::vector<TrainingSample> ClutterSamples(const std::vector<TrainingSample>& known,
                                           const std::vector<std::vector<pointcull::PointXYZRGB>>& objects,
                                           int count, int unknown_label, std::uint64_t seed) {
  std::vector<TrainingSample> clutter;
  if (known.size() < 2) return clutter;
  std::mt19937_64 rng(seed);
  const pointcull::service::DescriptorSettings settings;
  for (int k = 0; k < count; ++k) {
    const std::size_t i = static_cast<std::size_t>(k) * known.size() / static_cast<std::size_t>(count);
    if (auto x = pointcull::service::FragmentDescriptor(objects[i], rng, settings)) {
      clutter.push_back(TrainingSample{*x, unknown_label, "fragment of " + known[i].group});
    }
    std::size_t j = (i + 1 + rng() % (known.size() - 1)) % known.size();
    for (std::size_t tries = 0; known[j].label == known[i].label && tries < known.size(); ++tries) {
      j = (j + 1) % known.size();
    }
    if (known[j].label == known[i].label) continue;
    clutter.push_back(TrainingSample{pointcull::service::MergeDescriptor(objects[i], objects[j], settings),
                                     unknown_label, "merge of " + known[i].group + " and " + known[j].group});
  }
  return clutter;
}

}  // namespace

int main(int argc, char** argv) {
  Args a;
  if (auto exit_code = Parse(argc, argv, a)) return *exit_code;

  pointcull::FilterOptions filter_options;
  filter_options.min_range_m = a.min_range;
  pointcull::FrameFilter filter(filter_options);
  const pointcull::service::FramePipeline pipeline(pointcull::service::PipelineOptions{}, nullptr);

  std::vector<std::string> labels;
  std::vector<TrainingSample> samples;
  std::vector<std::vector<pointcull::PointXYZRGB>> objects;
  if (a.sim > 0) {
    for (auto c : pointcull::sim::AllClasses()) labels.emplace_back(pointcull::sim::ClassName(c));
    samples = SimulatedSamples(a.sim, 0.0, a.seed, filter, pipeline, "views", objects);
  } else {
    std::vector<std::filesystem::path> dirs;
    for (const auto& e : std::filesystem::directory_iterator(a.views)) {
      if (e.is_directory()) dirs.push_back(e.path());
    }
    std::sort(dirs.begin(), dirs.end());
    std::vector<std::pair<int, std::filesystem::path>> files;
    for (const auto& d : dirs) {
      labels.push_back(d.filename().string());
      std::vector<std::filesystem::path> pcds;
      for (const auto& e : std::filesystem::directory_iterator(d)) {
        if (e.path().extension() == ".pcd") pcds.push_back(e.path());
      }
      std::sort(pcds.begin(), pcds.end());
      for (const auto& p : pcds) files.emplace_back(static_cast<int>(labels.size()) - 1, p);
    }
    int done = 0;
    for (const auto& [label, path] : files) {
      auto cloud = pointcull::LoadPcd(path.string());
      if (!cloud.ok()) {
        std::fprintf(stderr, "\npointcull-train: %s\n", cloud.status().ToString().c_str());
        return 1;
      }
      std::vector<pointcull::PointXYZRGB> object;
      if (auto s = pointcull::service::SampleFromView(*cloud, filter, pipeline, label, path.string(), &object)) {
        samples.push_back(*s);
        objects.push_back(std::move(object));
      }
      Progress("views", ++done, static_cast<int>(files.size()));
    }
  }
  if (labels.size() < 2 || samples.size() < labels.size() * 2) {
    std::fprintf(stderr, "pointcull-train: need at least two labels with views (have %zu labels, %zu samples)\n",
                 labels.size(), samples.size());
    return 1;
  }

  // The class "unknown": fragments and merges of the training objects (clutter_samples.h).
  const int clutter = std::max(0, a.clutter);
  const bool scenes = a.sim > 0 && a.scenes > 0;
  const int unknown_label = clutter > 0 || (scenes && a.scene_unknown) ? static_cast<int>(labels.size()) : -1;
  if (unknown_label >= 0) labels.emplace_back(pointcull::service::kUnknownLabel);
  if (scenes) {
    pointcull::train::ClutterSceneOptions options;
    options.layouts = a.scenes;
    options.views_per_layout = a.scene_views;
    pointcull::train::ClutterSampleCounts counts;
    const auto extra = pointcull::train::ClutterSceneSamples(options, a.seed + 31, filter, pipeline, unknown_label, &counts);
    samples.insert(samples.end(), extra.begin(), extra.end());
    std::printf("%d cluttered tables x %d views: %d objects, %d fragments, %d merges, %d floor remnants%s"
                " (%d ambiguous clusters left out)\n", a.scenes, a.scene_views, counts.objects, counts.fragments,
                counts.merges, counts.floor, unknown_label >= 0 ? "" : " (the last three left out)",
                counts.ambiguous);
  }
  if (clutter > 0) {
    const auto extra = ClutterSamples(samples, objects, clutter, unknown_label, a.seed + 7);
    samples.insert(samples.end(), extra.begin(), extra.end());
    std::printf("%zu fragments and merges of the views' objects as \"%s\"\n", extra.size(),
                pointcull::service::kUnknownLabel);
  }

  pointcull::service::GridSearchOptions grid;
  grid.folds = a.folds;
  grid.seed = a.seed;
  grid.progress = [](int done, int total) { Progress("grid", done, total); };
  // C and gamma on the known classes alone: the fragments and merges, close to their objects in
  // descriptor space, would otherwise pull the kernel narrow, and a narrow kernel calls every
  // view unlike the training ones unknown.
  std::vector<TrainingSample> known;
  for (const auto& s : samples) {
    if (s.label != unknown_label) known.push_back(s);
  }
  const auto best = pointcull::service::GridSearch(known, grid);
  std::printf("%zu samples, %zu labels; best C = 2^%.0f, gamma = 2^%.0f, %d-fold accuracy %.2f%%\n",
              samples.size(), labels.size(), std::log2(best.c), std::log2(best.gamma), a.folds,
              100 * best.cv_accuracy);
  const auto cv = pointcull::service::CrossValidate(samples, best.c, best.gamma, a.folds, a.seed);
  std::vector<int> truth;
  for (const auto& s : samples) truth.push_back(s.label);
  std::printf("cross-validated confusion matrix:\n%s",
              pointcull::service::FormatEvaluation(pointcull::service::Evaluate(truth, cv, labels.size()),
                                                   labels)
                  .c_str());

  auto model = pointcull::service::TrainClassifier(samples, best.c, best.gamma,
                                                   {a.model_id, a.version, labels},
                                                   pointcull::service::DescriptorSettings{}, a.seed);
  if (!model.ok()) {
    std::fprintf(stderr, "pointcull-train: %s\n", model.status().ToString().c_str());
    return 1;
  }
  // Unknown also below a probability: chosen on out-of-fold predictions of probability models.
  {
    const auto oof = pointcull::service::CrossValidateProbabilities(samples, best.c, best.gamma, a.folds, a.seed);
    const std::vector<double> candidates{0, 0.3, 0.35, 0.4, 0.45, 0.5, 0.55, 0.6, 0.65, 0.7, 0.75, 0.8};
    const double t = pointcull::service::ChooseUnknownThreshold(samples, oof, unknown_label, candidates);
    std::printf("unknown below probability %.2f: %d-fold open-set accuracy %.2f%% (%.2f%% with none)\n", t, a.folds,
                100 * pointcull::service::OpenSetAccuracy(samples, oof, unknown_label, t),
                100 * pointcull::service::OpenSetAccuracy(samples, oof, unknown_label, 0));
    (*model)->set_unknown_below(t);
  }
  std::ofstream(a.out) << (*model)->Serialize();
  std::printf("model written to %s\n", a.out.c_str());

  // The model's confusion matrix on samples it was not trained on.
  const auto evaluate = [&](const std::vector<TrainingSample>& held) {
    std::vector<int> t, p;
    for (const auto& s : held) {
      t.push_back(s.label);
      const int predicted = (*model)->Predict(s.x).label_id;  // -1: unknown
      p.push_back(predicted < 0 && unknown_label >= 0 ? unknown_label : predicted);
    }
    return pointcull::service::FormatEvaluation(pointcull::service::Evaluate(t, p, labels.size()), labels);
  };
  if (a.holdout_sim > 0 && a.sim > 0) {
    std::vector<std::vector<pointcull::PointXYZRGB>> held_objects;
    auto held = SimulatedSamples(a.holdout_sim, 0.5, a.seed + 1000, filter, pipeline, "held-out", held_objects);
    if (clutter > 0) {
      const auto extra = ClutterSamples(held, held_objects, a.holdout_sim, unknown_label, a.seed + 1007);
      held.insert(held.end(), extra.begin(), extra.end());
    }
    std::printf("held-out simulated views:\n%s", evaluate(held).c_str());
  }
  if (a.holdout_scenes > 0 && a.sim > 0) {
    // Other random tables (another seed), so the figure says how the clutter samples generalize.
    pointcull::train::ClutterSceneOptions options;
    options.layouts = a.holdout_scenes;
    options.views_per_layout = a.scene_views;
    pointcull::train::ClutterSampleCounts counts;
    const auto held = pointcull::train::ClutterSceneSamples(options, a.seed + 1031, filter, pipeline, unknown_label, &counts);
    std::printf("held-out cluttered tables (%d x %d views, %d object clusters):\n%s", a.holdout_scenes,
                a.scene_views, counts.objects, evaluate(held).c_str());
  }
  return 0;
}
