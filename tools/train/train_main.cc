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
#include <string>
#include <vector>

#include "pointcull/pcd_io.h"
#include "core/frame_pipeline.h"
#include "core/svm_training.h"
#include "core/training_data.h"
#include "flags/flag_table.h"
#include "sim/simulation.h"

namespace {

using pointcull::service::TrainingSample;

struct Args {
  std::string views, out, model_id = "custom", version = "1";
  int sim = 0, holdout_sim = 0, folds = 5;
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
                                             const char* what) {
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
      if (auto s = pointcull::service::SampleFromView(frame.cloud, filter, pipeline,
                                                      static_cast<int>(c), capture.name)) {
        samples.push_back(*s);
      }
      Progress(what, ++done, total);
    }
  }
  return samples;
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
  if (a.sim > 0) {
    for (auto c : pointcull::sim::AllClasses()) labels.emplace_back(pointcull::sim::ClassName(c));
    samples = SimulatedSamples(a.sim, 0.0, a.seed, filter, pipeline, "views");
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
      if (auto s = pointcull::service::SampleFromView(*cloud, filter, pipeline, label, path.string())) {
        samples.push_back(*s);
      }
      Progress("views", ++done, static_cast<int>(files.size()));
    }
  }
  if (labels.size() < 2 || samples.size() < labels.size() * 2) {
    std::fprintf(stderr, "pointcull-train: need at least two labels with views (have %zu labels, %zu samples)\n",
                 labels.size(), samples.size());
    return 1;
  }

  pointcull::service::GridSearchOptions grid;
  grid.folds = a.folds;
  grid.seed = a.seed;
  grid.progress = [](int done, int total) { Progress("grid", done, total); };
  const auto best = pointcull::service::GridSearch(samples, grid);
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
  std::ofstream(a.out) << (*model)->Serialize();
  std::printf("model written to %s\n", a.out.c_str());

  if (a.holdout_sim > 0 && a.sim > 0) {
    const auto held = SimulatedSamples(a.holdout_sim, 0.5, a.seed + 1000, filter, pipeline, "held-out");
    std::vector<int> t, p;
    for (const auto& s : held) {
      t.push_back(s.label);
      p.push_back((*model)->Predict(s.x).label_id);
    }
    std::printf("held-out simulated views:\n%s",
                pointcull::service::FormatEvaluation(pointcull::service::Evaluate(t, p, labels.size()),
                                                     labels)
                    .c_str());
  }
  return 0;
}
