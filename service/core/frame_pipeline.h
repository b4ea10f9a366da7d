#ifndef POINTCULL_SERVICE_CORE_FRAME_PIPELINE_H_
#define POINTCULL_SERVICE_CORE_FRAME_PIPELINE_H_

// The paper's Section IV on one decoded frame of a session: (leftover plane removal), Euclidean
// clusters, normals, covariance descriptors, SVM labels, tracking, Algorithm 2.

#include <memory>
#include <vector>

#include "pointcull/frame_filter.h"
#include "pointcull/point_cloud.h"
#include "core/frame_processor.h"
#include "core/rim_merge.h"
#include "core/segmenter.h"
#include "core/svm_classifier.h"
#include "core/threshold_controller.h"
#include "core/tracker.h"

namespace pointcull::service {

struct PipelineOptions {
  /// The voxel edge frames arrive at (the SDK's default) and the neighbour search uses.
  float voxel_size_m = 0.01F;
  /// Neighbours for normals and clustering lie within this distance (see voxel_neighbourhood.h).
  float neighbour_radius_m = 0.02F;
  SegmenterOptions segmenter;
  /// Joins the pieces of bowls and pots split by their own occlusion; needs the support plane.
  RimMergeOptions rim_merge;
  /// A frame that still holds a dominant plane (>= 30 % and >= 2000 of its points) loses it.
  bool remove_leftover_plane = true;
  TrackerOptions tracker;
};

/// The plane a filter removed, as the pipeline takes it.
inline SupportPlane SupportPlaneOf(const FilterStats& stats) {
  return stats.plane_found ? SupportPlane(stats.plane) : std::nullopt;
}

/// What a session keeps between frames.
struct SessionVision {
  SessionVision(const TrackerOptions& tracker_options, const ThresholdPolicyConfig& policy, double start)
      : tracker(tracker_options), threshold(policy, start) {}
  Tracker tracker;
  ThresholdController threshold;
};

struct FrameAnalysis {
  std::vector<DetectedObjectOut> objects;
  ThresholdStep step;
};

/// Thread-safety: Analyze() is const and may run concurrently for different sessions.
class FramePipeline {
 public:
  /// `classifier` may be null (no labels; Algorithm 2 then never steps). It must outlive this.
  FramePipeline(const PipelineOptions& options, const SvmClassifier* classifier);

  FrameAnalysis Analyze(const PointCloud& cloud, const SupportPlane& support, SessionVision& session,
                        StageTimes& times) const;

  /// The clusters of a frame with their descriptors, before classification (also what training
  /// tools use). Cluster indices refer to points(input).
  struct Cluster {
    std::vector<std::uint32_t> indices;
    LogVector descriptor{};
  };
  struct DescribedFrame {
    bool plane_removed = false;
    PointCloud cleaned;  ///< the frame without its leftover plane, when one was removed
    std::vector<Cluster> clusters;
    const PointCloud& points(const PointCloud& input) const { return plane_removed ? cleaned : input; }
  };
  /// `support`: the plane the robot removed, if any; a leftover plane the server removes itself
  /// serves when it is absent.
  DescribedFrame Describe(const PointCloud& cloud, const SupportPlane& support = std::nullopt,
                          StageTimes* times = nullptr) const;

  const PipelineOptions& options() const { return options_; }
  const SvmClassifier* classifier() const { return classifier_; }

 private:
  PipelineOptions options_;
  const SvmClassifier* classifier_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_FRAME_PIPELINE_H_
