#ifndef POINTCULL_TOOLS_TRAIN_CLUTTER_SCENES_H_
#define POINTCULL_TOOLS_TRAIN_CLUTTER_SCENES_H_

// Training samples from cluttered simulated tables, labelled by the simulator's own per-pixel
// truth: the server's clusters of random layouts of the six objects (never the test sets A, B, C),
// seen from a robot circling them. A cluster that is one object, most of it, is a sample of that
// object's class; a fragment (one object, a small part of it), a merge (two or more objects) or
// a floor remnant is a sample of "unknown" — the segmentation errors the classifier must not name.

#include <cstdint>
#include <vector>

#include "pointcull/frame_filter.h"
#include "core/frame_pipeline.h"
#include "core/svm_training.h"

namespace pointcull::train {

struct ClutterSceneOptions {
  int layouts = 12;           ///< random tables
  int views_per_layout = 12;  ///< poses on a lap around each
  int min_objects = 3, max_objects = 6;
  /// A cluster is an object's when at least `purity` of its voxels are that object's and it holds
  /// at least `whole` of the object's voxels; a fragment when pure but holding less than
  /// `fragment`; a merge when less than `merge_purity` of it is one object.
  double purity = 0.85, whole = 0.5, fragment = 0.35, merge_purity = 0.65;
};

struct ClutterSampleCounts {
  int objects = 0, fragments = 0, merges = 0, floor = 0, ambiguous = 0;
};

/// Samples of the six classes (labels 0..5, sim::AllClasses() order) and of `unknown_label`
/// (-1: none are made). Deterministic for `seed`.
std::vector<service::TrainingSample> ClutterSceneSamples(const ClutterSceneOptions& options, std::uint64_t seed,
                                                         FrameFilter& filter, const service::FramePipeline& pipeline,
                                                         int unknown_label, ClutterSampleCounts* counts = nullptr);

}  // namespace pointcull::train

#endif  // POINTCULL_TOOLS_TRAIN_CLUTTER_SCENES_H_
