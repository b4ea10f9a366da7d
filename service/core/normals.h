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
/// sensor. With `curvature`, also each point's surface variation (smallest eigenvalue over their
/// sum: 0 on a plane, 1/3 at most; 1 for points without neighbours), which is high where two
/// surfaces meet in a crease. Thread-safety: pure function.
std::vector<Normal> EstimateNormals(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours,
                                    std::vector<float>* curvature = nullptr);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_NORMALS_H_
