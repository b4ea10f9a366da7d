#ifndef POINTCULL_TOOLS_BENCH_MOSD_SCENES_H_
#define POINTCULL_TOOLS_BENCH_MOSD_SCENES_H_

// The labelled mOSD tabletop scenes as the benches read them (DATA/real/mosd/learn_index.csv and
// learnN.pcd), and the one scoring of a segmentation against their ground truth: each object's
// best IoU with any cluster over all of the object's labelled points.

#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "pointcull/frame_filter.h"
#include "pointcull/point_cloud.h"
#include "core/frame_pipeline.h"

namespace pointcull::bench {

struct Scene {
  int index;
  std::string group;  ///< any name learn_index.csv gives; none is special to the scoring
};

/// The scenes learn_index.csv lists, in its order.
std::vector<Scene> MosdScenes(const std::string& data);

/// The groups of `scenes` in their first-seen order.
std::vector<std::string> GroupsOf(const std::vector<Scene>& scenes);

struct MosdFrame {
  PointCloud raw;
  std::vector<std::uint32_t> labels;
  FilteredFrame filtered;
  std::vector<std::uint32_t> to_voxel;
  double filter_ms = 0;  ///< the client filter on `raw`
};

/// The SDK's filter as a robot at a table runs it (mOSD depths start at 0.46 m).
FilterOptions MosdFilter();
/// The server's pipeline options for mOSD frames (the client removed the table).
service::PipelineOptions MosdPipeline();

bool LoadMosd(const std::string& data, int index, FrameFilter& filter, MosdFrame& f);

/// Ground-truth objects (label / 10 >= 2) as sets of raw point indices.
std::map<std::uint32_t, std::vector<std::uint32_t>> GroundTruthObjects(const MosdFrame& f);

/// Voxel clusters (indices into f.filtered.cloud) as a cluster id per raw point (-1: dropped by
/// the filter or in no cluster).
std::vector<int> ClusterOfRawPoint(const MosdFrame& f, const std::vector<std::vector<std::uint32_t>>& clusters);

/// PointCull's clusters over the raw frame: the pipeline's Describe on the filtered frame.
/// `options.remove_leftover_plane` is forced off: removing a plane renumbers the voxels, and
/// to_voxel would no longer point at them. `describe_ms` receives Describe's time.
std::vector<int> PointCullClusters(const MosdFrame& f, const service::PipelineOptions& options,
                                   double* describe_ms = nullptr);

constexpr double kRecoveredIoU = 0.8;

/// One method on one scene.
struct SceneScore {
  std::string group;
  int index = 0;
  int objects = 0;
  int recovered = 0;   ///< objects whose best IoU >= kRecoveredIoU
  double iou_sum = 0;  ///< the best IoUs summed (a finer figure than `recovered`, for ties)
  double ms = 0;       ///< the segmentation (PointCull: Describe; PCL: supervoxels + LCCP, or EC)
  double prep_ms = 0;  ///< what ran before it (PointCull: the client filter; PCL: range + plane)
  std::vector<std::pair<std::uint32_t, double>> best_iou;  ///< (object id, best IoU), by id
};

/// Every ground-truth object's best IoU against any cluster of `cluster_of_point` (per raw point,
/// -1 = none). A cluster's size and an object's size count raw points. With `only`, both count just
/// the points with only[i] != 0 (the "server's input" figure: the points the client filter kept).
SceneScore Score(const Scene& scene, const MosdFrame& f, const std::vector<int>& cluster_of_point,
                 const std::vector<std::uint8_t>* only = nullptr);

}  // namespace pointcull::bench

#endif  // POINTCULL_TOOLS_BENCH_MOSD_SCENES_H_
