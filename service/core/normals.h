#ifndef POINTCULL_SERVICE_CORE_NORMALS_H_
#define POINTCULL_SERVICE_CORE_NORMALS_H_

// Surface normals by PCA of each point's neighbourhood (the smallest-eigenvalue direction of the
// neighbours' covariance), oriented toward the sensor at the origin of the camera frame.

#include <span>
#include <vector>

#include "core/covariance_descriptor.h"
#include "core/voxel_neighbourhood.h"

namespace pointcull::service {

/// One unit normal per point. Points with fewer than two neighbours get the direction to the
/// sensor. Thread-safety: pure function.
std::vector<Normal> EstimateNormals(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_NORMALS_H_
