#ifndef POINTCULL_POINTCLOUD2_ADAPTER_H_
#define POINTCULL_POINTCLOUD2_ADAPTER_H_

/// \file
/// sensor_msgs/PointCloud2 in: what ROS drivers publish, converted to pointcull::PointCloud with
/// no ROS dependency in the SDK. Header-only and templated on the message type, so a ROS 1 message
/// (sensor_msgs::PointCloud2), a ROS 2 one (sensor_msgs::msg::PointCloud2) or any struct with the
/// same members fits: height, width, fields (name, offset, datatype, count), is_bigendian,
/// point_step, row_step, data, is_dense, and header.stamp / header.frame_id for the stamp.
///
/// What it takes: x, y, z as FLOAT32 or FLOAT64; colour as a packed `rgb` or `rgba` field
/// (FLOAT32 holding the bits, or UINT32/INT32: 0x00RRGGBB / 0xAARRGGBB, as PCL and the RealSense,
/// Azure Kinect and ZED drivers write it) or as separate UINT8 `r`, `g`, `b` fields; without
/// colour the points are black. Any other field (intensity, ring, padding) is ignored. Organized
/// clouds (height > 1) stay organized, invalid pixels as the NaN points they are (is_dense =
/// false); the SDK's filter drops them. Refused, with kInvalidArgument and the reason: big-endian
/// data on this little-endian host, a missing x/y/z, a datatype above for a field it needs in
/// another type, fields or rows that do not fit point_step / row_step / data.
///
/// C++17 (ROS 1's generated messages do not compile as C++20), so ROS 1 and ROS 2 nodes both include it.
/// Thread-safety: pure functions.

#include <chrono>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>

#include "pointcull/frame_stamp.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull {

/// sensor_msgs/PointField's datatype constants.
enum class PointFieldType : std::uint8_t {
  kInt8 = 1,
  kUInt8 = 2,
  kInt16 = 3,
  kUInt16 = 4,
  kInt32 = 5,
  kUInt32 = 6,
  kFloat32 = 7,
  kFloat64 = 8,
};

namespace pointcloud2_detail {

struct FieldSpec {
  std::uint32_t offset = 0;
  PointFieldType type{};
};

inline std::size_t SizeOf(PointFieldType t) {
  switch (t) {
    case PointFieldType::kInt8:
    case PointFieldType::kUInt8: return 1;
    case PointFieldType::kInt16:
    case PointFieldType::kUInt16: return 2;
    case PointFieldType::kInt32:
    case PointFieldType::kUInt32:
    case PointFieldType::kFloat32: return 4;
    case PointFieldType::kFloat64: return 8;
  }
  return 0;
}

inline const char* TypeName(std::uint8_t t) {
  switch (t) {
    case 1: return "INT8";
    case 2: return "UINT8";
    case 3: return "INT16";
    case 4: return "UINT16";
    case 5: return "INT32";
    case 6: return "UINT32";
    case 7: return "FLOAT32";
    case 8: return "FLOAT64";
    default: return "an unknown datatype";
  }
}

template <typename T>
T Load(const std::uint8_t* at) {
  T value;
  std::memcpy(&value, at, sizeof value);
  return value;
}

inline bool HostIsBigEndian() {
#if defined(__BYTE_ORDER__) && defined(__ORDER_BIG_ENDIAN__)
  return __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__;
#else
  const std::uint16_t one = 1;
  std::uint8_t first;
  std::memcpy(&first, &one, 1);
  return first == 0;
#endif
}

// ROS 2's builtin_interfaces/Time has nanosec; ROS 1's ros::Time has nsec.
template <typename Stamp, typename = void>
struct HasNanosec : std::false_type {};
template <typename Stamp>
struct HasNanosec<Stamp, std::void_t<decltype(std::declval<const Stamp&>().nanosec)>> : std::true_type {};

inline float LoadCoordinate(const std::uint8_t* point, const FieldSpec& f) {
  return f.type == PointFieldType::kFloat64 ? static_cast<float>(Load<double>(point + f.offset))
                                            : Load<float>(point + f.offset);
}

}  // namespace pointcloud2_detail

/// Converts `msg` into `out` (its buffer reused). On an error `out` is left empty.
template <typename Msg>
Status FromPointCloud2(const Msg& msg, PointCloud& out) {
  using namespace pointcloud2_detail;
  out.points.clear();
  out.width = 0;
  out.height = 1;
  if (static_cast<bool>(msg.is_bigendian) != HostIsBigEndian()) {
    return Status(ErrorCode::kInvalidArgument,
                  std::string("PointCloud2 data is ") + (msg.is_bigendian ? "big" : "little") +
                      "-endian, this host is not: convert it first");
  }
  const std::uint64_t point_step = msg.point_step, row_step = msg.row_step, width = msg.width,
                      height = msg.height;
  std::optional<FieldSpec> x, y, z, packed, r, g, b;
  bool packed_has_alpha = false;
  for (const auto& field : msg.fields) {
    const std::string& name = field.name;
    const bool coordinate = name == "x" || name == "y" || name == "z";
    const bool packed_colour = name == "rgb" || name == "rgba";
    const bool channel = name == "r" || name == "g" || name == "b";
    if (!coordinate && !packed_colour && !channel) continue;  // intensity, ring, padding, ...
    const auto type = static_cast<PointFieldType>(field.datatype);
    const bool type_ok = coordinate      ? type == PointFieldType::kFloat32 || type == PointFieldType::kFloat64
                         : packed_colour ? type == PointFieldType::kFloat32 || type == PointFieldType::kUInt32 ||
                                               type == PointFieldType::kInt32
                                         : type == PointFieldType::kUInt8;
    if (!type_ok) {
      return Status(ErrorCode::kInvalidArgument,
                    "PointCloud2 field '" + name + "' is " + TypeName(field.datatype) + ", expected " +
                        (coordinate ? "FLOAT32 or FLOAT64" : packed_colour ? "FLOAT32, UINT32 or INT32" : "UINT8"));
    }
    if (field.count > 1) {
      return Status(ErrorCode::kInvalidArgument,
                    "PointCloud2 field '" + name + "' has count " + std::to_string(field.count) + ", expected 1");
    }
    if (std::uint64_t{field.offset} + SizeOf(type) > point_step) {
      return Status(ErrorCode::kInvalidArgument, "PointCloud2 field '" + name + "' at offset " +
                                                     std::to_string(field.offset) + " does not fit point_step " +
                                                     std::to_string(point_step));
    }
    const FieldSpec spec{field.offset, type};
    if (name == "x") x = spec;
    if (name == "y") y = spec;
    if (name == "z") z = spec;
    if (name == "r") r = spec;
    if (name == "g") g = spec;
    if (name == "b") b = spec;
    if (packed_colour && (!packed || name == "rgba")) packed = spec, packed_has_alpha = name == "rgba";
  }
  if (!x || !y || !z) return Status(ErrorCode::kInvalidArgument, "PointCloud2 has no x, y and z fields");
  if (width * height == 0) return Status();
  if (row_step < width * point_step) {
    return Status(ErrorCode::kInvalidArgument, "PointCloud2 row_step " + std::to_string(row_step) +
                                                   " is shorter than width x point_step " +
                                                   std::to_string(width * point_step));
  }
  const std::uint64_t needed = (height - 1) * row_step + width * point_step;
  if (msg.data.size() < needed) {
    return Status(ErrorCode::kInvalidArgument, "PointCloud2 data holds " + std::to_string(msg.data.size()) +
                                                   " bytes, its layout needs " + std::to_string(needed));
  }
  if (width * height > std::numeric_limits<std::uint32_t>::max()) {
    return Status(ErrorCode::kInvalidArgument, "PointCloud2 holds more points than a PointCloud can");
  }
  const bool channels = r && g && b;
  out.points.resize(static_cast<std::size_t>(width * height));
  PointXYZRGB* dst = out.points.data();
  for (std::uint64_t row = 0; row < height; ++row) {
    const std::uint8_t* point = msg.data.data() + row * row_step;
    for (std::uint64_t col = 0; col < width; ++col, point += point_step, ++dst) {
      dst->x = LoadCoordinate(point, *x);
      dst->y = LoadCoordinate(point, *y);
      dst->z = LoadCoordinate(point, *z);
      if (packed) {
        const std::uint32_t bits = Load<std::uint32_t>(point + packed->offset);  // float or integer: same bits
        dst->r = static_cast<std::uint8_t>(bits >> 16);
        dst->g = static_cast<std::uint8_t>(bits >> 8);
        dst->b = static_cast<std::uint8_t>(bits);
        dst->a = packed_has_alpha ? static_cast<std::uint8_t>(bits >> 24) : 255;
      } else if (channels) {
        dst->r = point[r->offset];
        dst->g = point[g->offset];
        dst->b = point[b->offset];
        dst->a = 255;
      } else {
        dst->r = dst->g = dst->b = 0;
        dst->a = 255;
      }
    }
  }
  out.width = static_cast<std::uint32_t>(width);
  out.height = static_cast<std::uint32_t>(height);
  if (height == 1) out.width = static_cast<std::uint32_t>(out.points.size());
  return Status();
}

/// The same, returning the cloud.
template <typename Msg>
Result<PointCloud> FromPointCloud2(const Msg& msg) {
  PointCloud cloud;
  if (Status s = FromPointCloud2(msg, cloud); !s.ok()) return s;
  return cloud;
}

/// The message header's capture time and frame id, for Session::Submit (ROS 1's stamp has
/// sec/nsec, ROS 2's sec/nanosec; both are read).
template <typename Msg>
FrameStamp StampOf(const Msg& msg) {
  const auto& stamp = msg.header.stamp;
  std::int64_t nanoseconds = 0;
  if constexpr (pointcloud2_detail::HasNanosec<std::decay_t<decltype(stamp)>>::value) {  // ROS 2
    nanoseconds = static_cast<std::int64_t>(stamp.sec) * 1'000'000'000 + static_cast<std::int64_t>(stamp.nanosec);
  } else {  // ROS 1: ros::Time
    nanoseconds = static_cast<std::int64_t>(stamp.sec) * 1'000'000'000 + static_cast<std::int64_t>(stamp.nsec);
  }
  FrameStamp out;
  out.capture_time = std::chrono::system_clock::time_point(
      std::chrono::duration_cast<std::chrono::system_clock::duration>(std::chrono::nanoseconds(nanoseconds)));
  out.frame_id = msg.header.frame_id;
  return out;
}

}  // namespace pointcull

#endif  // POINTCULL_POINTCLOUD2_ADAPTER_H_
