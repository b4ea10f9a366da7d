#ifndef POINTCULL_TOOLS_BENCH_SEGMENTATION_CV_H_
#define POINTCULL_TOOLS_BENCH_SEGMENTATION_CV_H_

// How the segmentation's parameters are chosen: a grid over the convexity segmenter's and the rim
// merge's parameters, scored on the mOSD learn scenes, and leave-one-group-out cross-validation
// (choose on all groups but one, score the one left out). The all-in choice (chosen on every
// group) is what the server ships as its defaults; the held-out figures say how well that choice
// carries to scenes it was not chosen on.

#include <cstddef>
#include <string>
#include <vector>

#include "bench/mosd_scenes.h"
#include "core/frame_pipeline.h"

namespace pointcull::bench {

struct SegmentationCandidate {
  std::string name;
  service::PipelineOptions options;
  std::vector<int> coordinates;  ///< the index of each parameter's value in the grid
};

/// The grid, built on `base` (its voxel edge, neighbour radius and cluster limits stay).
std::vector<SegmentationCandidate> SegmentationGrid(const service::PipelineOptions& base);

struct CrossValidation {
  std::vector<SegmentationCandidate> candidates;
  std::vector<std::vector<SceneScore>> scores;  ///< [candidate][scene]
  struct Fold {
    std::string held_out;
    std::size_t chosen = 0;  ///< candidate chosen on the other groups
    int objects = 0, recovered = 0;  ///< of the held-out group, with that candidate
  };
  std::vector<Fold> folds;  ///< one per group
  std::size_t all_in = 0;   ///< candidate chosen on every group
};

/// Scores every candidate on every scene (frames[k] is scenes[k]) and runs the folds. A candidate
/// is chosen by objects recovered; ties by the mean of its grid neighbours' (one parameter one
/// step away), so a plateau's middle wins over its edge, where a new scene is likelier to fall
/// off; then by the sum of best IoUs, then by grid order.
CrossValidation LeaveOneGroupOut(const std::vector<Scene>& scenes, const std::vector<MosdFrame>& frames,
                                 const std::vector<SegmentationCandidate>& candidates);

/// Whether two option sets segment alike (the fields the grid varies are equal).
bool SameSegmentation(const service::PipelineOptions& a, const service::PipelineOptions& b);

}  // namespace pointcull::bench

#endif  // POINTCULL_TOOLS_BENCH_SEGMENTATION_CV_H_
