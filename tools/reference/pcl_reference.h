#ifndef POINTCULL_TOOLS_REFERENCE_PCL_REFERENCE_H_
#define POINTCULL_TOOLS_REFERENCE_PCL_REFERENCE_H_

// The same work done with stock PCL, as the yardstick for benchmarks and parity tests:
// PassThrough -> StatisticalOutlierRemoval -> SACSegmentation plane -> VoxelGrid -> octree entropy,
// and PCL's octree point cloud compression.

#include <cstdint>
#include <string>
#include <vector>

#include "pointcull/point_cloud.h"

namespace pointcull::reference {

/// Scene entropy from a pcl::octree::OctreePointCloudPointVector with leaf `resolution` whose
/// bounding box starts on a multiple of the resolution (a world-aligned grid, like the SDK's).
double OctreeEntropy(const PointCloud& cloud, double resolution, std::uint32_t* leaf_count = nullptr);

/// The same with PCL's default bounding box (origin where the data starts), to show the shift.
double OctreeEntropyDataAligned(const PointCloud& cloud, double resolution);

struct ReferenceTimes {
  double pass_ms = 0, sor_ms = 0, plane_ms = 0, voxel_ms = 0, entropy_ms = 0, total_ms = 0;
  std::uint32_t output_points = 0;
  double entropy = 0;
};

/// The stock pipeline on `frame`, timed stage by stage.
ReferenceTimes RunStockPipeline(const PointCloud& frame, float min_z, float max_z);

struct StockVisionTimes {
  double clusters_ms = 0, normals_ms = 0, total_ms = 0;
  std::size_t clusters = 0;
};

/// kd-tree EuclideanClusterExtraction + NormalEstimation (radius search) on `cloud`, timed.
StockVisionTimes RunStockSegmentationAndNormals(const PointCloud& cloud, float tolerance,
                                                float normal_radius, int min_points, int max_points);

/// PCL octree compression (MED_RES_ONLINE_COMPRESSION_WITH_COLOR) of `cloud`: encoded bytes, and
/// the decoded cloud when `decoded` is given.
std::string PclOctreeCompress(const PointCloud& cloud, PointCloud* decoded = nullptr);

}  // namespace pointcull::reference

#endif  // POINTCULL_TOOLS_REFERENCE_PCL_REFERENCE_H_
