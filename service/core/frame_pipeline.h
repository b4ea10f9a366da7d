#ifndef POINTCULL_SERVICE_CORE_FRAME_PIPELINE_H_
#define POINTCULL_SERVICE_CORE_FRAME_PIPELINE_H_

// The paper's Section IV on one decoded frame of a session: (leftover plane removal), normals,
// objects (convexly connected surface patches, convexity_segmenter.h; the paper's Euclidean
// clusters cannot part objects that touch), covariance descriptors, SVM labels, tracking,
// Algorithm 2.

#include <memory>
#include <vector>

#include "pointcull/frame_filter.h"
#include "pointcull/point_cloud.h"
#include "core/frame_processor.h"
#include "core/base_band_merge.h"
#include "core/rim_merge.h"
#include "core/convexity_segmenter.h"
#include "core/svm_classifier.h"
#include "core/threshold_controller.h"
#include "core/tracker.h"

namespace pointcull::service {

struct PipelineOptions {
  /// The voxel edge frames arrive at (the SDK's default) and the neighbour search uses. A session
  /// whose robot sends another one runs at that one (SessionPipelineOptions).
  float voxel_size_m = 0.01F;
  /// Neighbours for normals and clustering lie within this distance (see voxel_neighbourhood.h).
  float neighbour_radius_m = 0.02F;
  ConvexitySegmenterOptions segmenter;
  /// Joins the pieces of bowls and pots split by their own occlusion; needs the support plane.
  RimMergeOptions rim_merge;
  /// Joins objects' bases, parted from them by the plane cut's edge, to the objects; needs the
  /// support plane.
  BaseBandOptions base_bands;
  /// A frame that still holds a dominant plane (>= 30 % and >= 2000 of its points) loses it, when
  /// the robot did not send the support plane it removed (Frame.support_plane): a robot that did
  /// not filter its floor still gets objects, and one that did keeps its objects' large faces.
  bool remove_leftover_plane = true;
  /// A frame denser than the session's voxel grid (a client that sent the sensor's frame as it
  /// was, not the SDK's filtered one) is voxelized at that grid on arrival, so the server's cost
  /// follows the scene's voxels and not the sensor's resolution. Dense: 1.25 points per occupied
  /// voxel or more (filtered real frames: <= 1.003; unfiltered: >= 1.41). A filtered frame (one
  /// point per voxel, bar a few rounded over an edge) passes unchanged.
  bool voxelize_dense_frames = true;
  /// Then at most this many voxels go on, the nearest to the sensor (ServerConfig::max_frame_voxels).
  /// An unfiltered frame is voxelized nearest first and stops there too, so its voxelization costs
  /// what a frame of this many voxels does, not what the whole room's would.
  std::uint32_t max_frame_voxels = 40000;
  /// A frame the server had to voxelize (it arrived unfiltered) goes on with at most this many
  /// voxels after its plane is removed, the nearest: what about 15 ms of one core analyses in all
  /// (pointcull-vision-bench, "Unfiltered frames"), whatever the scene. A robot wanting more of its
  /// scene analysed filters it with the SDK, whose range cut and plane removal leave the objects.
  /// 0: only max_frame_voxels bounds them (ServerConfig::max_unfiltered_voxels).
  std::uint32_t max_unfiltered_voxels = 5000;
  /// Each session's tracker (SessionVision) is built with these.
  TrackerOptions tracker;
};

/// The options of a session whose frames arrive voxelized at `voxel_size_m` (0: at the server's
/// own, `server` unchanged): the neighbour grid and the leftover-plane filter take that edge, and
/// the neighbour radius, the touching distance and the patch edge span at least as many voxel
/// edges as `server`'s do at its own edge (2, 1.5 and 4 at 1 cm), so the points of neighbouring
/// voxels stay neighbours of a coarse frame and a patch still holds enough of them; a finer frame
/// keeps `server`'s distances in metres. Everything else is `server`'s.
PipelineOptions SessionPipelineOptions(const PipelineOptions& server, float voxel_size_m);

/// The plane a filter removed, as the pipeline takes it.
inline SupportPlane SupportPlaneOf(const FilterStats& stats) {
  return stats.plane_found ? SupportPlane(stats.plane) : std::nullopt;
}

/// What a session keeps between frames, and how its frames are analysed: `options` are the
/// session's (SessionPipelineOptions of the pipeline's), its tracker is built with options.tracker.
/// `model`, when set, classifies the session's frames instead of the pipeline's classifier: the
/// model the session was accepted with, kept until it ends (model_store.h).
struct SessionVision {
  SessionVision(const PipelineOptions& session_options, const ThresholdPolicyConfig& policy, double start,
                std::shared_ptr<const SvmClassifier> session_model = nullptr)
      : options(session_options), model(std::move(session_model)), tracker(session_options.tracker),
        threshold(policy, start) {}
  PipelineOptions options;
  std::shared_ptr<const SvmClassifier> model;
  Tracker tracker;
  ThresholdController threshold;
};

struct FrameAnalysis {
  std::vector<DetectedObjectOut> objects;
  ThresholdStep step;
  float analysed_depth_m = 0;  ///< DescribedFrame::analysed_depth_m
};

/// Thread-safety: Analyze() is const and may run concurrently for different sessions.
class FramePipeline {
 public:
  /// `classifier` may be null (no labels; Algorithm 2 then never steps). It must outlive this.
  FramePipeline(const PipelineOptions& options, const SvmClassifier* classifier);

  /// Analyses one frame of `session` with the session's options (session.options).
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
    /// The frame held several points per voxel (a client sent it unfiltered) and was voxelized.
    bool voxelized = false;
    /// Voxels beyond max_frame_voxels (max_unfiltered_voxels for a voxelized frame), the farthest
    /// from the sensor, left out; and points the voxelization's budget did not bin.
    std::uint32_t voxels_left_out = 0;
    std::uint32_t points_left_out = 0;
    /// When anything was left out: the depth (z) the frame was analysed to.
    float analysed_depth_m = 0;
    /// The frame as the pipeline worked on it when it is not the input (`replaced`): voxelized,
    /// without its leftover plane, or cut to a voxel budget.
    PointCloud cleaned;
    bool replaced = false;
    std::vector<Cluster> clusters;
    const PointCloud& points(const PointCloud& input) const {
      return replaced ? cleaned : input;
    }
  };
  /// `support`: the plane the robot removed, if any; a leftover plane the server removes itself
  /// serves when it is absent. With this pipeline's options, or `options` (a session's).
  DescribedFrame Describe(const PointCloud& cloud, const SupportPlane& support = std::nullopt,
                          StageTimes* times = nullptr) const {
    return Describe(cloud, support, times, options_);
  }
  DescribedFrame Describe(const PointCloud& cloud, const SupportPlane& support, StageTimes* times,
                          const PipelineOptions& options) const;

  const PipelineOptions& options() const { return options_; }
  const SvmClassifier* classifier() const { return classifier_; }

 private:
  // Describe() with the descriptor settings of the classifier that will label the clusters.
  DescribedFrame DescribeWith(const PointCloud& cloud, const SupportPlane& support, StageTimes* times,
                              const PipelineOptions& options, const DescriptorSettings& settings) const;

  PipelineOptions options_;
  const SvmClassifier* classifier_;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_FRAME_PIPELINE_H_
