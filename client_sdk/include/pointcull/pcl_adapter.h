#ifndef POINTCULL_PCL_ADAPTER_H_
#define POINTCULL_PCL_ADAPTER_H_

/// \file
/// Conversions between PCL clouds and pointcull::PointCloud, for robots that already hold PCL
/// clouds. This is the only public header that includes PCL: include it only where you need it.
/// Works with any PCL point type that has x, y, z and r, g, b (PointXYZRGB, PointXYZRGBA, ...).
/// Thread-safety: pure functions.

#include <pcl/point_cloud.h>

#include "pointcull/point_cloud.h"

namespace pointcull {

template <typename PclPoint>
PointCloud FromPcl(const pcl::PointCloud<PclPoint>& in) {
  PointCloud out;
  out.points.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const PclPoint& s = in[i];
    out.points[i] = PointXYZRGB{s.x, s.y, s.z, s.r, s.g, s.b, 255};
  }
  out.width = in.width;
  out.height = in.height;
  return out;
}

template <typename PclPoint>
pcl::PointCloud<PclPoint> ToPcl(const PointCloud& in) {
  pcl::PointCloud<PclPoint> out;
  out.resize(in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    const PointXYZRGB& s = in.points[i];
    PclPoint& d = out[i];
    d.x = s.x;
    d.y = s.y;
    d.z = s.z;
    d.r = s.r;
    d.g = s.g;
    d.b = s.b;
  }
  out.width = in.IsOrganized() ? in.width : static_cast<std::uint32_t>(in.size());
  out.height = in.IsOrganized() ? in.height : 1;
  out.is_dense = false;
  return out;
}

}  // namespace pointcull

#endif  // POINTCULL_PCL_ADAPTER_H_
