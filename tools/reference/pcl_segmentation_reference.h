#ifndef POINTCULL_TOOLS_REFERENCE_PCL_SEGMENTATION_REFERENCE_H_
#define POINTCULL_TOOLS_REFERENCE_PCL_SEGMENTATION_REFERENCE_H_

// Stock-PCL segmentations of a raw organized frame, the anchors the server's segmentation is
// compared with (pointcull-vision-bench --only segmentation). Both share one preprocessing:
//   keep the finite points with min_z <= z <= max_z (pcl::PassThrough on z), remove the dominant
//   plane (pcl::SACSegmentation, SACMODEL_PLANE, SAC_RANSAC, plane_distance_m), and segment the rest
// with either
//   - LCCP: pcl::SupervoxelClustering<PointXYZRGBA> then pcl::LCCPSegmentation, or
//   - Euclidean: pcl::EuclideanClusterExtraction on a kd-tree.
// PCL types stay inside the .cc.

#include <cstdint>
#include <vector>

#include "pointcull/point_cloud.h"

namespace pointcull::reference {

struct PclSegmentationPrep {
  float min_z = 0.4F, max_z = 3.5F;
  float plane_distance_m = 0.01F;
  int plane_iterations = 1000;  ///< RANSAC's cap; it stops earlier at 99 % confidence
};

/// Parameters as PCL's example_lccp_segmentation leaves them by default.
struct PclLccpOptions {
  PclSegmentationPrep prep;
  float voxel_resolution_m = 0.0075F;
  float seed_resolution_m = 0.03F;
  float color_importance = 0.0F, spatial_importance = 1.0F, normal_importance = 4.0F;
  /// x/z, y/z, ln z voxel bins. The example leaves it off; the cloud handed to the supervoxels is
  /// unorganized (the plane is gone), where PCL's own default is off too.
  bool single_camera_transform = false;
  float concavity_tolerance_deg = 10.0F;
  float smoothness_threshold = 0.1F;
  std::uint32_t min_segment_size = 0;  ///< in supervoxels; smaller segments merge into a neighbour
  std::uint32_t k_factor = 0;          ///< 0: plain convexity, 1: extended convexity
  /// Off, as in PCL's example without -sc. (On mOSD's learn scenes it helps stacked boxes: 18/20
  /// objects recovered against 13/20, other groups alike.)
  bool sanity_criterion = false;
};

struct PclEuclideanOptions {
  PclSegmentationPrep prep;
  float tolerance_m = 0.015F;
  int min_points = 40;
  int max_points = 1 << 30;
};

struct PclSegmentation {
  /// Per input point: its cluster (0 .. clusters - 1), or -1 (dropped, on the plane, or in no
  /// cluster).
  std::vector<int> cluster_of_point;
  int clusters = 0;
  std::uint32_t plane_points = 0;      ///< the removed plane's inliers
  std::uint32_t segmented_points = 0;  ///< points the segmentation ran on
  /// Preprocessing (range cut + plane), segmentation (including mapping labels back), and both.
  /// The conversion of the frame to a PCL cloud is not timed.
  double prep_ms = 0, segment_ms = 0, total_ms = 0;
};

PclSegmentation PclLccpSegmentation(const PointCloud& frame, const PclLccpOptions& options = {});
PclSegmentation PclEuclideanSegmentation(const PointCloud& frame, const PclEuclideanOptions& options = {});

}  // namespace pointcull::reference

#endif  // POINTCULL_TOOLS_REFERENCE_PCL_SEGMENTATION_REFERENCE_H_
