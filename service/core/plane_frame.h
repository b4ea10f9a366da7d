#ifndef POINTCULL_SERVICE_CORE_PLANE_FRAME_H_
#define POINTCULL_SERVICE_CORE_PLANE_FRAME_H_

// 2D coordinates in a support plane and heights above it, for the joins that look at objects from
// above the table (rim_merge.h, base_band_merge.h).

#include <array>
#include <cmath>

#include "pointcull/point_cloud.h"

namespace pointcull::service {

struct PlaneFrame {
  std::array<float, 4> plane;  // a x + b y + c z + d = 0, unit normal
  std::array<float, 3> u, v;   // orthonormal axes in the plane
  float toward_sensor;         // +-1: heights grow toward the sensor at the origin

  float Height(const PointXYZRGB& p) const {
    return toward_sensor * (plane[0] * p.x + plane[1] * p.y + plane[2] * p.z + plane[3]);
  }
  std::array<double, 2> InPlane(const PointXYZRGB& p) const {
    return {p.x * u[0] + p.y * u[1] + p.z * u[2], p.x * v[0] + p.y * v[1] + p.z * v[2]};
  }
};

inline PlaneFrame MakePlaneFrame(const std::array<float, 4>& plane) {
  const std::array<float, 3> n{plane[0], plane[1], plane[2]};
  const std::array<float, 3> e = std::abs(n[0]) < 0.6F ? std::array<float, 3>{1, 0, 0} : std::array<float, 3>{0, 1, 0};
  std::array<float, 3> u{n[1] * e[2] - n[2] * e[1], n[2] * e[0] - n[0] * e[2], n[0] * e[1] - n[1] * e[0]};
  const float length = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
  for (float& c : u) c /= length;
  const std::array<float, 3> v{n[1] * u[2] - n[2] * u[1], n[2] * u[0] - n[0] * u[2], n[0] * u[1] - n[1] * u[0]};
  return PlaneFrame{plane, u, v, plane[3] >= 0 ? 1.0F : -1.0F};
}

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_PLANE_FRAME_H_
