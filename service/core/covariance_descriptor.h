#ifndef POINTCULL_SERVICE_CORE_COVARIANCE_DESCRIPTOR_H_
#define POINTCULL_SERVICE_CORE_COVARIANCE_DESCRIPTOR_H_

// The region covariance descriptor of a cluster (the paper's Eq. 3-4): the 9x9 covariance of
// f = [x y z r g b nx ny nz] over its points.
//
// Feature normalization (fixed, part of the model's descriptor settings):
//   x y z   metres, centred on the cluster mean (the covariance is translation invariant anyway);
//   r g b   divided by 255, so in [0, 1];
//   n       unit normals oriented toward the sensor.
// C + epsilon I makes C positive definite before its logarithm (a flat or single-coloured cluster
// has zero-variance directions).

#include <cstdint>
#include <span>
#include <string>

#include "pointcull/point_cloud.h"
#include "core/spd_log.h"

namespace pointcull::service {

struct DescriptorSettings {
  double epsilon = 1e-4;
  /// Identifies the feature definition above; a model trained with another cannot be used.
  static constexpr const char* kName = "cov9-xyz_centred_m-rgb_unit-normal_to_sensor-logeuclid-v1";
};

struct Normal {
  float x, y, z;
};

/// Covariance of the features of points[indices] (normals[indices] alongside), unbiased (n - 1),
/// plus epsilon I. Precondition: indices.size() >= 2.
FeatureMatrix ClusterCovariance(std::span<const PointXYZRGB> points, std::span<const Normal> normals,
                                std::span<const std::uint32_t> indices, double epsilon);

/// Vectorize(SpdLog(ClusterCovariance(...))): what the SVM and the tracker compare.
LogVector DescribeCluster(std::span<const PointXYZRGB> points, std::span<const Normal> normals,
                          std::span<const std::uint32_t> indices, const DescriptorSettings& settings);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_COVARIANCE_DESCRIPTOR_H_
