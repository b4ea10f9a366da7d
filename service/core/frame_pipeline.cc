#include "core/frame_pipeline.h"

#include <algorithm>
#include <chrono>
#include <memory>
#include <vector>

#include "pointcull_internal/micros.h"
#include "core/normals.h"

namespace pointcull::service {
namespace {

using Clock = std::chrono::steady_clock;
using detail::MicrosSince;

FilterOptions ArrivalFilter(float voxel, bool plane, std::uint32_t max_voxels) {
  FilterOptions f;
  f.max_voxels = max_voxels;
  f.range_enabled = false;
  f.outlier_enabled = false;
  f.plane_enabled = plane;
  f.plane_min_fraction = 0.3F;
  f.plane_min_points = 2000;
  f.voxel_size_m = voxel;
  return f;
}

}  // namespace

PipelineOptions SessionPipelineOptions(const PipelineOptions& server, float voxel_size_m) {
  PipelineOptions o = server;
  if (!(voxel_size_m > 0) || voxel_size_m == server.voxel_size_m || !(server.voxel_size_m > 0)) return o;
  const float edges = voxel_size_m / server.voxel_size_m;  // the session's edge in server edges
  o.voxel_size_m = voxel_size_m;
  o.neighbour_radius_m = std::max(server.neighbour_radius_m, server.neighbour_radius_m * edges);
  auto& patches = o.segmenter.patches;
  patches.tolerance_m = std::max(server.segmenter.patches.tolerance_m, server.segmenter.patches.tolerance_m * edges);
  patches.patch_size_m = std::max(server.segmenter.patches.patch_size_m, server.segmenter.patches.patch_size_m * edges);
  return o;
}

FramePipeline::FramePipeline(const PipelineOptions& options, const SvmClassifier* classifier)
    : options_(options), classifier_(classifier) {}

FramePipeline::DescribedFrame FramePipeline::Describe(const PointCloud& input, const SupportPlane& support,
                                                     StageTimes* times, const PipelineOptions& options) const {
  return DescribeWith(input, support, times, options, classifier_ ? classifier_->descriptor() : DescriptorSettings{});
}

FramePipeline::DescribedFrame FramePipeline::DescribeWith(const PointCloud& input, const SupportPlane& support,
                                                         StageTimes* times, const PipelineOptions& options,
                                                         const DescriptorSettings& settings) const {
  StageTimes local;
  StageTimes& t = times ? *times : local;
  DescribedFrame out;
  SupportPlane plane = support;
  auto start = Clock::now();
  // Only when the robot removed no plane of its own: after its support plane is gone, the largest
  // plane left is mostly an object's face with slices of the objects beside it (a box's side and a
  // band of the water heater next to it: 43 % of a simulated set C frame), not a second floor.
  const bool plane_wanted = options.remove_leftover_plane && !support && input.size() >= 2000;
  if (plane_wanted || options.voxelize_dense_frames) {
    // One filter per worker thread and voxel edge (sessions may differ): its buffers are reused
    // frame after frame instead of being mapped and faulted in anew (which also serialises
    // threads on the kernel's mm lock). A few edges are kept; a further one replaces the oldest.
    struct CachedFilter {
      float voxel = 0;
      bool plane = false;
      std::uint32_t max_voxels = 0;
      std::unique_ptr<FrameFilter> filter;
    };
    constexpr std::size_t kCachedFilters = 4;
    // Voxelizing on arrival stops near max_frame_voxels (nearest first), so a room sent whole costs
    // what its nearest voxels do; with voxelization off a frame keeps its points as they came.
    const std::uint32_t arrival_budget = options.voxelize_dense_frames ? options.max_frame_voxels : 0;
    thread_local std::vector<CachedFilter> filters;
    auto it = std::find_if(filters.begin(), filters.end(), [&](const CachedFilter& c) {
      return c.voxel == options.voxel_size_m && c.plane == plane_wanted && c.max_voxels == arrival_budget;
    });
    if (it == filters.end()) {
      if (filters.size() == kCachedFilters) filters.erase(filters.begin());
      filters.push_back(CachedFilter{options.voxel_size_m, plane_wanted, arrival_budget,
                                     std::make_unique<FrameFilter>(
                                         ArrivalFilter(options.voxel_size_m, plane_wanted, arrival_budget))});
      it = filters.end() - 1;
    }
    FrameFilter* filter = it->filter.get();
    FilteredFrame cleaned;
    filter->Apply(input, cleaned);
    // Voxels holding several points: the frame is denser than the grid (kept plus plane points
    // are all of its points, the range and outlier stages being off). Not any shared voxel: the
    // SDK's own frames are voxel centroids, and float rounding puts a few of them a hair over an
    // edge beside another. Measured on the real frames at 1 cm: SDK-filtered 1.000-1.003 points
    // per occupied voxel (milk_cartoon 1435 in 1434, mOSD learn19 964 in 961), unfiltered 1.41
    // (office1, a room) to 19 (milk_color). Any bound between passes the first as they are and
    // voxelizes the second; 1.25 is not tuned on them (a sparser frame under it still goes on at
    // most max_frame_voxels voxels, below).
    const std::uint64_t kept = cleaned.stats.kept_points, voxels = cleaned.stats.kept_voxels;
    out.voxelized = options.voxelize_dense_frames && 4 * kept > 5 * voxels;
    out.plane_removed = cleaned.stats.plane_found;
    out.points_left_out = cleaned.stats.beyond_budget_points;
    if (out.points_left_out > 0) out.analysed_depth_m = std::max(cleaned.stats.budget_depth_m, 1e-3F);
    if (out.plane_removed || out.voxelized || out.points_left_out > 0) {
      out.cleaned = std::move(cleaned.cloud);
      out.replaced = true;
      if (out.plane_removed && !plane) plane = cleaned.stats.plane;
    }
  }
  std::uint32_t cap = options.max_frame_voxels;
  if (out.voxelized && options.max_unfiltered_voxels > 0 && (cap == 0 || options.max_unfiltered_voxels < cap)) {
    cap = options.max_unfiltered_voxels;
  }
  if (cap > 0 && out.points(input).size() > cap) {
    // Bounded work: the nearest voxels are the ones a robot acts on.
    if (!out.replaced) {
      out.cleaned = input;
      out.replaced = true;
    }
    std::vector<PointXYZRGB>& pts = out.cleaned.points;
    const auto keep = static_cast<std::ptrdiff_t>(cap);
    // Nearest by depth, as the voxelization's own budget and the SDK's range cut measure it.
    std::nth_element(pts.begin(), pts.begin() + keep, pts.end(),
                     [](const PointXYZRGB& a, const PointXYZRGB& b) { return a.z < b.z; });
    out.voxels_left_out = static_cast<std::uint32_t>(pts.size() - cap);
    // Never 0, which says the whole frame was analysed (a cut at or behind the sensor's plane).
    out.analysed_depth_m = std::max(pts[static_cast<std::size_t>(keep)].z, 1e-3F);
    pts.resize(cap);
    out.cleaned.width = cap;
    out.cleaned.height = 1;
  }
  const PointCloud& cloud = out.points(input);
  const Neighbourhood neighbours =
      FindNeighbours(cloud.points, options.voxel_size_m, options.neighbour_radius_m);
  t.segment_us = MicrosSince(start);

  // Normals first: the segmenter's patches and their convexity are made of them.
  start = Clock::now();
  std::vector<float> curvature;
  const std::vector<Normal> normals = EstimateNormals(cloud.points, neighbours, &curvature);
  t.normals_us = MicrosSince(start);

  start = Clock::now();
  auto clusters = SegmentByConvexity(cloud.points, neighbours, normals, curvature, options.segmenter);
  if (plane) {
    MergeClustersSharingARim(cloud.points, *plane, options.rim_merge, clusters);
    JoinBaseBands(cloud.points, *plane, options.base_bands, clusters);
  }
  t.segment_us += MicrosSince(start);

  start = Clock::now();
  out.clusters.reserve(clusters.size());
  for (auto& c : clusters) {
    Cluster cluster;
    cluster.descriptor = DescribeCluster(cloud.points, normals, c, settings);
    cluster.indices = std::move(c);
    out.clusters.push_back(std::move(cluster));
  }
  t.describe_us = MicrosSince(start);
  return out;
}

FrameAnalysis FramePipeline::Analyze(const PointCloud& input, const SupportPlane& support,
                                     SessionVision& session, StageTimes& times) const {
  FrameAnalysis analysis;
  const SvmClassifier* classifier = session.model ? session.model.get() : classifier_;
  const DescribedFrame frame = DescribeWith(input, support, &times, session.options,
                                            classifier ? classifier->descriptor() : DescriptorSettings{});
  const PointCloud& cloud = frame.points(input);
  analysis.analysed_depth_m = frame.analysed_depth_m;

  auto start = Clock::now();
  std::vector<Prediction> predictions(frame.clusters.size());
  if (classifier != nullptr) {
    for (std::size_t i = 0; i < frame.clusters.size(); ++i) {
      predictions[i] = classifier->Predict(frame.clusters[i].descriptor);
    }
  }
  times.classify_us = MicrosSince(start);

  start = Clock::now();
  std::vector<Observation> observations(frame.clusters.size());
  for (std::size_t i = 0; i < frame.clusters.size(); ++i) {
    observations[i] = Observation{frame.clusters[i].descriptor, predictions[i].label_id};
  }
  const std::vector<TrackResult> tracks = session.tracker.Update(observations);
  if (classifier != nullptr) {
    std::vector<ClusterVote> votes(tracks.size());
    for (std::size_t i = 0; i < tracks.size(); ++i) {
      votes[i] = ClusterVote{tracks[i].has_match, predictions[i].label_id, tracks[i].match_label_id};
    }
    analysis.step = session.threshold.Apply(votes);
  } else {
    analysis.step.before = analysis.step.after = session.threshold.threshold();
  }
  times.track_us = MicrosSince(start);

  for (std::size_t i = 0; i < frame.clusters.size(); ++i) {
    DetectedObjectOut o;
    o.track_id = tracks[i].track_id;
    o.label_id = predictions[i].label_id;
    o.confidence = predictions[i].confidence;
    if (classifier != nullptr && o.label_id >= 0 &&
        static_cast<std::size_t>(o.label_id) < classifier->labels().size()) {
      o.label = classifier->labels()[static_cast<std::size_t>(o.label_id)];
    } else if (classifier != nullptr) {
      o.label = kUnknownLabel;
    }
    const auto& idx = frame.clusters[i].indices;
    o.point_count = static_cast<std::uint32_t>(idx.size());
    o.bbox_min = {1e9F, 1e9F, 1e9F};
    o.bbox_max = {-1e9F, -1e9F, -1e9F};
    double sx = 0, sy = 0, sz = 0;
    for (std::uint32_t k : idx) {
      const PointXYZRGB& p = cloud.points[k];
      sx += p.x, sy += p.y, sz += p.z;
      o.bbox_min = {std::min(o.bbox_min[0], p.x), std::min(o.bbox_min[1], p.y), std::min(o.bbox_min[2], p.z)};
      o.bbox_max = {std::max(o.bbox_max[0], p.x), std::max(o.bbox_max[1], p.y), std::max(o.bbox_max[2], p.z)};
    }
    const double n = static_cast<double>(idx.size());
    o.centroid = {static_cast<float>(sx / n), static_cast<float>(sy / n), static_cast<float>(sz / n)};
    analysis.objects.push_back(std::move(o));
  }
  return analysis;
}

}  // namespace pointcull::service
