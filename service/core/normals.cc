#include "core/normals.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>

namespace pointcull::service {

std::vector<Normal> EstimateNormals(std::span<const PointXYZRGB> points, const Neighbourhood& neighbours,
                                    std::vector<float>* curvature) {
  std::vector<Normal> normals(points.size());
  if (curvature != nullptr) curvature->assign(points.size(), 1.0F);
  for (std::size_t i = 0; i < points.size(); ++i) {
    const PointXYZRGB& p = points[i];
    const auto nb = neighbours.Of(i);
    Eigen::Vector3f n;
    if (nb.size() < 2) {
      n = -Eigen::Vector3f(p.x, p.y, p.z);
    } else {
      // Moments about the point itself: small numbers, no cancellation.
      Eigen::Vector3f s1 = Eigen::Vector3f::Zero();
      Eigen::Matrix3f s2 = Eigen::Matrix3f::Zero();
      const float count = static_cast<float>(nb.size() + 1);
      for (std::uint32_t j : nb) {
        const Eigen::Vector3f d(points[j].x - p.x, points[j].y - p.y, points[j].z - p.z);
        s1 += d;
        s2 += d * d.transpose();
      }
      const Eigen::Vector3f mean = s1 / count;
      const Eigen::Matrix3f cov = s2 / count - mean * mean.transpose();
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3f> solver;
      solver.computeDirect(cov);
      n = solver.eigenvectors().col(0);
      if (curvature != nullptr) {
        const float sum = solver.eigenvalues().sum();
        (*curvature)[i] = sum > 0 ? std::max(0.0F, solver.eigenvalues()[0]) / sum : 0.0F;
      }
    }
    // Toward the sensor: the normal and the vector to the origin agree in sign.
    if (n.dot(Eigen::Vector3f(p.x, p.y, p.z)) > 0) n = -n;
    const float len = n.norm();
    normals[i] = len > 0 ? Normal{n.x() / len, n.y() / len, n.z() / len} : Normal{0, 0, -1};
  }
  return normals;
}

}  // namespace pointcull::service
