#include "pointcull/point_cloud.h"

namespace pointcull {

PointCloud RemoveNonFinite(const PointCloud& cloud) {
  PointCloud out;
  out.points.reserve(cloud.points.size());
  for (const PointXYZRGB& p : cloud.points) {
    if (p.IsFinite()) out.points.push_back(p);
  }
  out.width = static_cast<std::uint32_t>(out.points.size());
  out.height = 1;
  return out;
}

}  // namespace pointcull
