#ifndef POINTCULL_POINT_CLOUD_H_
#define POINTCULL_POINT_CLOUD_H_

/// \file
/// The SDK's own point cloud: a plain vector of 16-byte XYZRGBA points, so PCL stays out of the
/// public headers (pointcull/pcl_adapter.h converts from and to PCL clouds).

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "pointcull/export.h"

namespace pointcull {

/// One point: metres in the sensor frame (z forward) and 8-bit colour.
struct PointXYZRGB {
  float x = 0.0F;
  float y = 0.0F;
  float z = 0.0F;
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  std::uint8_t a = 255;

  bool IsFinite() const { return std::isfinite(x) && std::isfinite(y) && std::isfinite(z); }
};
static_assert(sizeof(PointXYZRGB) == 16, "PointXYZRGB is the RAW wire layout: 16 bytes");

/// A cloud. Organized clouds (width * height == points.size(), height > 1) keep invalid pixels as
/// NaN points, as depth drivers deliver them; unorganized clouds have height == 1.
/// Thread-safety: a value type; no internal synchronisation.
struct PointCloud {
  std::vector<PointXYZRGB> points;
  std::uint32_t width = 0;
  std::uint32_t height = 1;

  std::size_t size() const { return points.size(); }
  bool empty() const { return points.empty(); }
  bool IsOrganized() const {
    return height > 1 && static_cast<std::size_t>(width) * height == points.size();
  }
  /// Bytes this cloud takes as a raw sensor frame (16 bytes a point), for savings accounting.
  std::uint64_t RawBytes() const { return points.size() * sizeof(PointXYZRGB); }
};

/// Makes an unorganized cloud of the finite points of `cloud`, in their order.
POINTCULL_EXPORT PointCloud RemoveNonFinite(const PointCloud& cloud);

}  // namespace pointcull

#endif  // POINTCULL_POINT_CLOUD_H_
