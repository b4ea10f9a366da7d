#include "reference/pcl_reference.h"

#include <pcl/common/common.h>
#include <pcl/compression/octree_pointcloud_compression.h>
#include <pcl/filters/extract_indices.h>
#include <pcl/filters/passthrough.h>
#include <pcl/filters/statistical_outlier_removal.h>
#include <pcl/filters/voxel_grid.h>
#include <pcl/octree/octree_pointcloud_pointvector.h>
#include <pcl/point_types.h>
#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>

#include "pointcull/pcl_adapter.h"
#include "pointcull/scene_entropy.h"

namespace pointcull::reference {
namespace {

using Cloud = pcl::PointCloud<pcl::PointXYZRGB>;

double Ms(std::chrono::steady_clock::time_point a, std::chrono::steady_clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

double EntropyOfOctree(pcl::octree::OctreePointCloudPointVector<pcl::PointXYZRGB>& octree,
                       std::uint32_t* leaf_count) {
  std::vector<std::uint32_t> counts;
  for (auto it = octree.leaf_depth_begin(); it != octree.leaf_depth_end(); ++it) {
    counts.push_back(static_cast<std::uint32_t>(it.getLeafContainer().getSize()));
  }
  if (leaf_count != nullptr) *leaf_count = static_cast<std::uint32_t>(counts.size());
  return SceneEntropy(counts);
}

}  // namespace

double OctreeEntropy(const PointCloud& cloud, double resolution, std::uint32_t* leaf_count) {
  Cloud::Ptr pcl_cloud(new Cloud(ToPcl<pcl::PointXYZRGB>(RemoveNonFinite(cloud))));
  if (pcl_cloud->empty()) return 0.0;
  pcl::PointXYZRGB lo, hi;
  pcl::getMinMax3D(*pcl_cloud, lo, hi);
  pcl::octree::OctreePointCloudPointVector<pcl::PointXYZRGB> octree(resolution);
  // Start the box on multiples of the resolution, so leaf k spans [k r, (k+1) r), and make it a cube
  // of exactly 2^depth leaves: PCL pads any other box equally on both sides, which would move the
  // origin off the grid again.
  auto down = [&](float v) { return std::floor(v / resolution) * resolution; };
  const double x0 = down(lo.x), y0 = down(lo.y), z0 = down(lo.z);
  const double extent = std::max({hi.x - x0, hi.y - y0, hi.z - z0}) / resolution + 1.0;
  const double side = std::exp2(std::ceil(std::log2(extent))) * resolution;
  octree.defineBoundingBox(x0, y0, z0, x0 + side, y0 + side, z0 + side);
  octree.setInputCloud(pcl_cloud);
  octree.addPointsFromInputCloud();
  return EntropyOfOctree(octree, leaf_count);
}

double OctreeEntropyDataAligned(const PointCloud& cloud, double resolution) {
  Cloud::Ptr pcl_cloud(new Cloud(ToPcl<pcl::PointXYZRGB>(RemoveNonFinite(cloud))));
  if (pcl_cloud->empty()) return 0.0;
  pcl::octree::OctreePointCloudPointVector<pcl::PointXYZRGB> octree(resolution);
  octree.setInputCloud(pcl_cloud);
  octree.addPointsFromInputCloud();
  return EntropyOfOctree(octree, nullptr);
}

ReferenceTimes RunStockPipeline(const PointCloud& frame, float min_z, float max_z) {
  ReferenceTimes t;
  Cloud::Ptr input(new Cloud(ToPcl<pcl::PointXYZRGB>(frame)));
  const auto t0 = std::chrono::steady_clock::now();
  Cloud::Ptr ranged(new Cloud);
  pcl::PassThrough<pcl::PointXYZRGB> pass;
  pass.setInputCloud(input);
  pass.setFilterFieldName("z");
  pass.setFilterLimits(min_z, max_z);
  pass.filter(*ranged);
  const auto t1 = std::chrono::steady_clock::now();
  Cloud::Ptr clean(new Cloud);
  pcl::StatisticalOutlierRemoval<pcl::PointXYZRGB> sor;
  sor.setInputCloud(ranged);
  sor.setMeanK(50);
  sor.setStddevMulThresh(1.0);
  sor.filter(*clean);
  const auto t2 = std::chrono::steady_clock::now();
  pcl::ModelCoefficients coefficients;
  pcl::PointIndices::Ptr inliers(new pcl::PointIndices);
  pcl::SACSegmentation<pcl::PointXYZRGB> seg;
  seg.setOptimizeCoefficients(true);
  seg.setModelType(pcl::SACMODEL_PLANE);
  seg.setMethodType(pcl::SAC_RANSAC);
  seg.setDistanceThreshold(0.015);
  seg.setMaxIterations(150);
  seg.setInputCloud(clean);
  seg.segment(*inliers, coefficients);
  Cloud::Ptr objects(new Cloud);
  pcl::ExtractIndices<pcl::PointXYZRGB> extract;
  extract.setInputCloud(clean);
  extract.setIndices(inliers);
  extract.setNegative(true);
  extract.filter(*objects);
  const auto t3 = std::chrono::steady_clock::now();
  Cloud::Ptr voxels(new Cloud);
  pcl::VoxelGrid<pcl::PointXYZRGB> grid;
  grid.setInputCloud(objects);
  grid.setLeafSize(0.01F, 0.01F, 0.01F);
  grid.filter(*voxels);
  const auto t4 = std::chrono::steady_clock::now();
  pcl::octree::OctreePointCloudPointVector<pcl::PointXYZRGB> octree(0.01);
  octree.setInputCloud(objects);
  octree.addPointsFromInputCloud();
  t.entropy = EntropyOfOctree(octree, nullptr);
  const auto t5 = std::chrono::steady_clock::now();
  t.pass_ms = Ms(t0, t1);
  t.sor_ms = Ms(t1, t2);
  t.plane_ms = Ms(t2, t3);
  t.voxel_ms = Ms(t3, t4);
  t.entropy_ms = Ms(t4, t5);
  t.total_ms = Ms(t0, t5);
  t.output_points = static_cast<std::uint32_t>(voxels->size());
  return t;
}

StockVisionTimes RunStockSegmentationAndNormals(const PointCloud& frame, float tolerance,
                                                float normal_radius, int min_points, int max_points) {
  StockVisionTimes t;
  Cloud::Ptr cloud(new Cloud(ToPcl<pcl::PointXYZRGB>(frame)));
  const auto t0 = std::chrono::steady_clock::now();
  pcl::search::KdTree<pcl::PointXYZRGB>::Ptr tree(new pcl::search::KdTree<pcl::PointXYZRGB>);
  tree->setInputCloud(cloud);
  std::vector<pcl::PointIndices> clusters;
  pcl::EuclideanClusterExtraction<pcl::PointXYZRGB> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(min_points);
  ec.setMaxClusterSize(max_points);
  ec.setSearchMethod(tree);
  ec.setInputCloud(cloud);
  ec.extract(clusters);
  const auto t1 = std::chrono::steady_clock::now();
  pcl::NormalEstimation<pcl::PointXYZRGB, pcl::Normal> ne;
  ne.setInputCloud(cloud);
  ne.setSearchMethod(tree);
  ne.setRadiusSearch(normal_radius);
  ne.setViewPoint(0, 0, 0);
  pcl::PointCloud<pcl::Normal> normals;
  ne.compute(normals);
  const auto t2 = std::chrono::steady_clock::now();
  t.clusters_ms = Ms(t0, t1);
  t.normals_ms = Ms(t1, t2);
  t.total_ms = Ms(t0, t2);
  t.clusters = clusters.size();
  return t;
}

std::string PclOctreeCompress(const PointCloud& cloud, PointCloud* decoded) {
  Cloud::Ptr input(new Cloud(ToPcl<pcl::PointXYZRGB>(cloud)));
  pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> encoder(
      pcl::io::MED_RES_ONLINE_COMPRESSION_WITH_COLOR, false);
  std::stringstream stream;
  encoder.encodePointCloud(input, stream);
  std::string bytes = stream.str();
  if (decoded != nullptr) {
    pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> decoder;
    std::stringstream in(bytes);
    Cloud::Ptr out(new Cloud);
    decoder.decodePointCloud(in, out);
    *decoded = FromPcl(*out);
  }
  return bytes;
}

}  // namespace pointcull::reference
