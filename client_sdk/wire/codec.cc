#include "pointcull/codec.h"

#include <cmath>
#include <cstring>
#include <exception>
#include <string>

#include "codec_bodies.h"
#include "pointcull/payload_header.h"

namespace pointcull {

const char* CodecName(Codec codec) {
  switch (codec) {
    case Codec::kRaw: return "raw";
    case Codec::kDraco: return "draco";
    case Codec::kPclOctree: return "pcl_octree";
    case Codec::kVoxel: return "voxel";
  }
  return "unknown";
}

Result<Codec> ParseCodec(const char* name) {
  for (Codec c : {Codec::kRaw, Codec::kDraco, Codec::kPclOctree, Codec::kVoxel}) {
    if (std::strcmp(name, CodecName(c)) == 0) return c;
  }
  return Status(ErrorCode::kInvalidArgument,
                std::string("unknown codec '") + name + "' (raw, draco, pcl_octree, voxel)");
}

Result<std::vector<std::uint8_t>> EncodePayload(const PointCloud& cloud,
                                                const EncodeOptions& options) {
  if (cloud.points.size() > UINT32_MAX) {
    return Status(ErrorCode::kTooManyPoints, "a payload holds at most 2^32-1 points");
  }
  // An organized RAW frame may keep its invalid (NaN) pixels in place, flagged; anything else must
  // be finite.
  const bool organized_raw = options.codec == Codec::kRaw && cloud.IsOrganized() &&
                             cloud.width <= UINT16_MAX && cloud.height <= UINT16_MAX;
  bool invalid_pixels = false;
  for (const PointXYZRGB& p : cloud.points) {
    if (p.IsFinite()) continue;
    if (organized_raw && IsInvalidPixel(p.x, p.y, p.z)) {
      invalid_pixels = true;
      continue;
    }
    return Status(ErrorCode::kNonFinitePoint,
                  organized_raw ? "cloud holds an infinite coordinate (NaN pixels are fine, infinities are not)"
                                : "cloud holds non-finite points: filter them (RemoveNonFinite) before encoding, "
                                  "or send the organized frame as RAW");
  }
  PayloadHeader header;
  if (invalid_pixels) header.flags |= kPayloadFlagInvalidPoints;
  header.codec = options.codec;
  header.point_count = static_cast<std::uint32_t>(cloud.points.size());
  std::vector<std::uint8_t> out(kPayloadHeaderBytes);
  Status status;
  try {
    switch (options.codec) {
      case Codec::kRaw:
        if (organized_raw) {
          header.width = static_cast<std::uint16_t>(cloud.width);
          header.height = static_cast<std::uint16_t>(cloud.height);
        }
        status = detail::AppendRawBody(cloud, out);
        break;
      case Codec::kDraco:
        status = detail::AppendDracoBody(cloud, options, out);
        break;
      case Codec::kVoxel:
        status = detail::AppendVoxelBody(cloud, options, out);
        break;
      case Codec::kPclOctree: {
        std::uint32_t written = 0;
        status = detail::AppendPclOctreeBody(cloud, options, out, written);
        if (status.ok() && !cloud.points.empty()) header.point_count = written;
        break;
      }
      default:
        status = Status(ErrorCode::kCodecMismatch,
                        std::string("codec ") + CodecName(options.codec) + " is not available");
    }
  } catch (const std::exception& e) {
    status = Status(ErrorCode::kInternal, std::string("encoder threw: ") + e.what());
  }
  if (!status.ok()) return status;
  const std::span<const std::uint8_t> body(out.data() + kPayloadHeaderBytes,
                                           out.size() - kPayloadHeaderBytes);
  if (body.size() > UINT32_MAX) return Status(ErrorCode::kSizeLimit, "encoded body over 4 GiB");
  header.body_bytes = static_cast<std::uint32_t>(body.size());
  header.body_crc32 = Crc32(body);
  WritePayloadHeader(header, out);
  return out;
}

BodyDecoderRunner::~BodyDecoderRunner() = default;

Result<PointCloud> DecodePayload(std::span<const std::uint8_t> payload, const DecodeLimits& limits,
                                 const BodyDecoderRunner* untrusted_runner) {
  Result<PayloadHeader> header = ParsePayloadHeader(payload, limits);
  if (!header.ok()) return header.status();
  const std::span<const std::uint8_t> body = payload.subspan(kPayloadHeaderBytes);
  const std::uint32_t crc = Crc32(body);
  if (crc != header->body_crc32) {
    return Status(ErrorCode::kCorrupt, "payload checksum mismatch: body was altered in transit");
  }
  if (header->point_count == 0) return Status(ErrorCode::kEmpty, "payload holds no points");

  PointCloud cloud;
  Status status;
  try {
    switch (header->codec) {
      case Codec::kRaw: status = detail::DecodeRawBody(body, *header, cloud); break;
      case Codec::kDraco: status = detail::DecodeDracoBody(body, *header, untrusted_runner, cloud); break;
      case Codec::kVoxel: status = detail::DecodeVoxelBody(body, *header, cloud); break;
      case Codec::kPclOctree:
        status = detail::DecodePclOctreeBody(body, *header, untrusted_runner, cloud);
        break;
      default:
        status = Status(ErrorCode::kCodecMismatch,
                        std::string("codec ") + CodecName(header->codec) +
                            " is not enabled in this build");
    }
  } catch (const std::exception& e) {
    status = Status(ErrorCode::kCorrupt, std::string("decoder rejected the payload: ") + e.what());
  }
  if (!status.ok()) return status;
  if (cloud.points.size() != header->point_count) {
    return Status(ErrorCode::kPointCountMismatch,
                  "decoded " + std::to_string(cloud.points.size()) + " points, header declares " +
                      std::to_string(header->point_count));
  }
  const bool invalid_allowed = (header->flags & kPayloadFlagInvalidPoints) != 0;
  for (const PointXYZRGB& p : cloud.points) {
    if (p.IsFinite()) continue;
    if (invalid_allowed && IsInvalidPixel(p.x, p.y, p.z)) {
      continue;
    }
    return Status(ErrorCode::kNonFinitePoint,
                  invalid_allowed ? "payload holds an infinite coordinate (only NaN marks an invalid pixel)"
                                  : "payload holds a non-finite point (an organized RAW frame with NaN pixels "
                                    "sets the header's invalid-points flag, bit 0)");
  }
  return cloud;
}

}  // namespace pointcull
