#include "reference/pcl_segmentation_reference.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/common/io.h>
#include <pcl/filters/passthrough.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/lccp_segmentation.h>
#include <pcl/segmentation/sac_segmentation.h>
#include <pcl/segmentation/supervoxel_clustering.h>

#include <chrono>
#include <cstddef>
#include <map>
#include <unordered_map>

#include "pointcull/pcl_adapter.h"

namespace pointcull::reference {
namespace {

using Point = pcl::PointXYZRGBA;
using Cloud = pcl::PointCloud<Point>;
using Clock = std::chrono::steady_clock;

double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

struct Prepared {
  Cloud::Ptr rest{new Cloud};   ///< the points the segmentation runs on (unorganized)
  pcl::Indices rest_to_input;   ///< rest point k is input point rest_to_input[k]
  std::uint32_t plane_points = 0;
};

// Range cut and dominant plane, as both anchors do it.
Prepared Prepare(const Cloud::ConstPtr& input, const PclSegmentationPrep& o) {
  Prepared p;
  pcl::IndicesPtr in_range(new pcl::Indices);
  pcl::PassThrough<Point> pass;  // also drops the non-finite points
  pass.setInputCloud(input);
  pass.setFilterFieldName("z");
  pass.setFilterLimits(o.min_z, o.max_z);
  pass.filter(*in_range);

  pcl::PointIndices inliers;
  pcl::ModelCoefficients coefficients;
  if (in_range->size() >= 3) {
    pcl::SACSegmentation<Point> sac;
    sac.setOptimizeCoefficients(true);  // refit, then reselect the inliers of the refitted plane
    sac.setModelType(pcl::SACMODEL_PLANE);
    sac.setMethodType(pcl::SAC_RANSAC);
    sac.setDistanceThreshold(o.plane_distance_m);
    sac.setMaxIterations(o.plane_iterations);
    sac.setInputCloud(input);
    sac.setIndices(in_range);
    sac.segment(inliers, coefficients);
  }
  std::vector<std::uint8_t> on_plane(input->size(), 0);
  for (const auto i : inliers.indices) on_plane[static_cast<std::size_t>(i)] = 1;
  p.plane_points = static_cast<std::uint32_t>(inliers.indices.size());
  p.rest_to_input.reserve(in_range->size() - inliers.indices.size());
  for (const auto i : *in_range) {
    if (on_plane[static_cast<std::size_t>(i)] == 0) p.rest_to_input.push_back(i);
  }
  pcl::copyPointCloud(*input, p.rest_to_input, *p.rest);
  return p;
}

// Per input point, the dense cluster id of the rest point's label (label_of_rest[k] for rest
// point k; `none` means no cluster).
template <typename Label>
int Relabel(const std::vector<Label>& label_of_rest, Label none, const pcl::Indices& rest_to_input,
            std::vector<int>& cluster_of_point) {
  std::unordered_map<Label, int> dense;
  for (std::size_t k = 0; k < label_of_rest.size(); ++k) {
    if (label_of_rest[k] == none) continue;
    const int id = dense.emplace(label_of_rest[k], static_cast<int>(dense.size())).first->second;
    cluster_of_point[static_cast<std::size_t>(rest_to_input[k])] = id;
  }
  return static_cast<int>(dense.size());
}

// The common frame of both: the preparation, then `segment(p, out)` on what is left (if anything),
// each timed.
template <typename Segment>
PclSegmentation SegmentPrepared(const PointCloud& frame, const PclSegmentationPrep& prep, Segment segment) {
  PclSegmentation out;
  out.cluster_of_point.assign(frame.size(), -1);
  const Cloud::ConstPtr input(new Cloud(ToPcl<Point>(frame)));
  const auto t0 = Clock::now();
  const Prepared p = Prepare(input, prep);
  const auto t1 = Clock::now();
  out.plane_points = p.plane_points;
  out.segmented_points = static_cast<std::uint32_t>(p.rest->size());
  if (!p.rest->empty()) segment(p, out);
  const auto t2 = Clock::now();
  out.prep_ms = Ms(t0, t1);
  out.segment_ms = Ms(t1, t2);
  out.total_ms = Ms(t0, t2);
  return out;
}

}  // namespace

PclSegmentation PclLccpSegmentation(const PointCloud& frame, const PclLccpOptions& o) {
  return SegmentPrepared(frame, o.prep, [&](const Prepared& p, PclSegmentation& out) {
    pcl::SupervoxelClustering<Point> supervoxels(o.voxel_resolution_m, o.seed_resolution_m);
    supervoxels.setUseSingleCameraTransform(o.single_camera_transform);
    supervoxels.setInputCloud(p.rest);
    supervoxels.setColorImportance(o.color_importance);
    supervoxels.setSpatialImportance(o.spatial_importance);
    supervoxels.setNormalImportance(o.normal_importance);
    std::map<std::uint32_t, pcl::Supervoxel<Point>::Ptr> clusters;
    supervoxels.extract(clusters);
    std::multimap<std::uint32_t, std::uint32_t> adjacency;
    supervoxels.getSupervoxelAdjacency(adjacency);

    pcl::LCCPSegmentation<Point> lccp;
    lccp.setConcavityToleranceThreshold(o.concavity_tolerance_deg);
    lccp.setSanityCheck(o.sanity_criterion);
    lccp.setSmoothnessCheck(true, o.voxel_resolution_m, o.seed_resolution_m, o.smoothness_threshold);
    lccp.setKFactor(o.k_factor);
    lccp.setInputSupervoxels(clusters, adjacency);
    lccp.setMinSegmentSize(o.min_segment_size);
    lccp.segment();

    // Back to the points: getLabeledCloud() gives every rest point (same order as p.rest) the
    // label of the supervoxel that owns the adjacency-octree voxel it fell into (0: a voxel no
    // supervoxel grew into), an exact lookup rather than a nearest-voxel search; relabelCloud then
    // turns supervoxel labels into LCCP segment labels (segment labels are seed supervoxel labels,
    // >= 1, and label 0 stays 0).
    const pcl::PointCloud<pcl::PointXYZL>::Ptr labeled = supervoxels.getLabeledCloud();
    lccp.relabelCloud(*labeled);
    std::vector<std::uint32_t> label_of_rest(labeled->size());
    for (std::size_t k = 0; k < labeled->size(); ++k) label_of_rest[k] = (*labeled)[k].label;
    out.clusters = Relabel<std::uint32_t>(label_of_rest, 0U, p.rest_to_input, out.cluster_of_point);
  });
}

PclSegmentation PclEuclideanSegmentation(const PointCloud& frame, const PclEuclideanOptions& o) {
  return SegmentPrepared(frame, o.prep, [&](const Prepared& p, PclSegmentation& out) {
    pcl::search::KdTree<Point>::Ptr tree(new pcl::search::KdTree<Point>);
    tree->setInputCloud(p.rest);
    std::vector<pcl::PointIndices> clusters;
    pcl::EuclideanClusterExtraction<Point> ec;
    ec.setClusterTolerance(o.tolerance_m);
    ec.setMinClusterSize(o.min_points);
    ec.setMaxClusterSize(o.max_points);
    ec.setSearchMethod(tree);
    ec.setInputCloud(p.rest);
    ec.extract(clusters);
    for (std::size_t c = 0; c < clusters.size(); ++c) {
      for (const auto k : clusters[c].indices) {
        out.cluster_of_point[static_cast<std::size_t>(p.rest_to_input[static_cast<std::size_t>(k)])] =
            static_cast<int>(c);
      }
    }
    out.clusters = static_cast<int>(clusters.size());
  });
}

}  // namespace pointcull::reference
