// RAW: the points' 16-byte in-memory layout, little endian. Only x86-64/aarch64 little-endian
// hosts are supported, which is every robot and cloud target we build for.
#include <bit>
#include <cstring>
#include <string>

#include "codec_bodies.h"

namespace pointcull::detail {

static_assert(std::endian::native == std::endian::little, "RAW codec assumes a little-endian host");

Status AppendRawBody(const PointCloud& cloud, std::vector<std::uint8_t>& out) {
  const std::size_t offset = out.size();
  out.resize(offset + cloud.points.size() * sizeof(PointXYZRGB));
  if (!cloud.points.empty()) {
    std::memcpy(out.data() + offset, cloud.points.data(), cloud.points.size() * sizeof(PointXYZRGB));
  }
  return Status();
}

Status DecodeRawBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                     PointCloud& out) {
  const std::uint64_t expected = static_cast<std::uint64_t>(header.point_count) * sizeof(PointXYZRGB);
  if (body.size() != expected) {
    return Status(body.size() < expected ? ErrorCode::kTruncated : ErrorCode::kCorrupt,
                  "raw body holds " + std::to_string(body.size()) + " bytes, " +
                      std::to_string(header.point_count) + " points need " +
                      std::to_string(expected));
  }
  out.points.resize(header.point_count);
  std::memcpy(out.points.data(), body.data(), body.size());
  if (header.width != 0) {
    out.width = header.width;
    out.height = header.height;
  } else {
    out.width = header.point_count;
    out.height = 1;
  }
  return Status();
}

}  // namespace pointcull::detail
