// PCL octree compression behind the payload header; encoder and decoder are PCL's own. PCL's
// decoder resizes vectors to sizes read from the stream and divides by frequencies read from it:
// a process that decodes network bytes runs it through a BodyDecoderRunner (the server's
// helpers).
//
// PCL's templates are instantiated here rather than taken from libpcl_io, which links VTK (29 of
// its 67 shared libraries): the robot's wire library then needs only libpcl_common and
// libpcl_octree. Same PCL code, same bytes.
#define PCL_NO_PRECOMPILE
#include <pcl/compression/octree_pointcloud_compression.h>
#include <pcl/io/impl/entropy_range_coder.hpp>
#include <pcl/io/impl/octree_pointcloud_compression.hpp>
#include <pcl/point_types.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <string>

#include "codec_bodies.h"
#include "pointcull/pcl_adapter.h"

namespace pointcull::detail {
namespace {

using PclCloud = pcl::PointCloud<pcl::PointXYZRGB>;

pcl::io::compression_Profiles_e ToPcl(PclOctreeProfile profile) {
  switch (profile) {
    case PclOctreeProfile::kLowRes: return pcl::io::LOW_RES_ONLINE_COMPRESSION_WITH_COLOR;
    case PclOctreeProfile::kMedRes: return pcl::io::MED_RES_ONLINE_COMPRESSION_WITH_COLOR;
    case PclOctreeProfile::kHighRes: return pcl::io::HIGH_RES_ONLINE_COMPRESSION_WITH_COLOR;
  }
  return pcl::io::MED_RES_ONLINE_COMPRESSION_WITH_COLOR;
}

// PCL's frame header, as OctreePointCloudCompression writes it (each field raw, in this order).
#pragma pack(push, 1)
struct PclFrameHeader {
  char identifier[20];  // "<PCL-OCT-COMPRESSED>"
  std::uint32_t frame_id;
  std::uint8_t i_frame, voxel_grid_only, with_colour;
  std::uint64_t point_count;
  double octree_resolution;
  std::uint8_t colour_bits;
  double point_resolution;
  double min[3], max[3];
  std::uint64_t tree_bytes;  // the first entropy-coded vector's length
};
#pragma pack(pop)
static_assert(sizeof(PclFrameHeader) == 108);

bool Positive(double v) { return std::isfinite(v) && v > 0.0; }

// What PCL would trust blindly in the frame header, checked here: its point count (PCL reserves
// that many points), its box and resolutions (a degenerate box fails an assertion in the octree),
// and the octree's byte count (PCL resizes to it). Anything past this is the helper's to survive.
// Frames must be I-frames: a P-frame refers to a frame the helper may never have seen.
Status CheckPclOctreeFrameHeader(std::span<const std::uint8_t> body, std::uint32_t point_count) {
  static constexpr char kIdentifier[] = "<PCL-OCT-COMPRESSED>";
  PclFrameHeader h{};
  if (body.size() < sizeof(kIdentifier) - 1 || std::memcmp(body.data(), kIdentifier, sizeof(kIdentifier) - 1) != 0) {
    return Status(ErrorCode::kCorrupt, "PCL octree body does not start with its frame identifier");
  }
  if (body.size() < sizeof(h)) return Status(ErrorCode::kTruncated, "PCL octree frame header is cut short");
  std::memcpy(&h, body.data(), sizeof(h));
  if (h.i_frame != 1) return Status(ErrorCode::kCorrupt, "PCL octree frame is not an I-frame (each frame must decode alone)");
  if (h.voxel_grid_only > 1 || h.with_colour > 1 || h.colour_bits < 1 || h.colour_bits > 8) {
    return Status(ErrorCode::kCorrupt, "PCL octree frame header has invalid coder flags");
  }
  if (h.point_count != point_count) {
    return Status(ErrorCode::kPointCountMismatch, "PCL octree frame declares " + std::to_string(h.point_count) +
                                                      " points, header " + std::to_string(point_count));
  }
  double extent = 0.0;
  for (int a = 0; a < 3; ++a) {
    if (!std::isfinite(h.min[a]) || !std::isfinite(h.max[a]) || h.max[a] < h.min[a]) {
      return Status(ErrorCode::kCorrupt, "PCL octree frame has an invalid bounding box");
    }
    extent = std::max(extent, h.max[a] - h.min[a]);
  }
  if (!Positive(h.octree_resolution) || !Positive(h.point_resolution) || !std::isfinite(extent / h.octree_resolution) ||
      extent / h.octree_resolution > double{1 << 20}) {
    return Status(ErrorCode::kCorrupt, "PCL octree frame has an invalid resolution for its box");
  }
  // Each point adds at most one branch byte per level on its way down.
  const std::uint64_t depth = 2 + static_cast<std::uint64_t>(std::ceil(std::log2(extent / h.octree_resolution + 1.0)));
  if (h.tree_bytes > depth * std::uint64_t{point_count} + 1) {
    return Status(ErrorCode::kCorrupt, "PCL octree frame declares " + std::to_string(h.tree_bytes) +
                                           " octree bytes for " + std::to_string(point_count) + " points");
  }
  return Status();
}

// PCL itself (in a helper process on the server). Its reads past the end of the stream would loop forever
// (syncToHeader reads one byte at a time until it sees an identifier, and ignores EOF): the stream
// throws at EOF instead, and the helper answers that as a corrupt frame.
Status DecodePclOctreeStream(std::span<const std::uint8_t> body, std::uint32_t /*point_count*/, PointCloud& out) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(body.data()), body.size()));
  in.exceptions(std::ios::eofbit | std::ios::failbit | std::ios::badbit);
  pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> decoder;
  PclCloud::Ptr decoded(new PclCloud);
  try {
    decoder.decodePointCloud(in, decoded);
  } catch (const std::ios::failure&) {
    return Status(ErrorCode::kTruncated, "PCL octree stream ends inside its frame");
  }
  out = FromPcl(*decoded);
  return Status();
}

}  // namespace

Status AppendPclOctreeBody(const PointCloud& cloud, const EncodeOptions& options,
                           std::vector<std::uint8_t>& out, std::uint32_t& points_written) {
  points_written = 0;
  if (cloud.points.empty()) return Status();  // PCL cannot encode nothing; the header says 0
  PclCloud::Ptr input(new PclCloud(ToPcl<pcl::PointXYZRGB>(cloud)));
  input->width = static_cast<std::uint32_t>(input->size());
  input->height = 1;
  pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> encoder(ToPcl(options.pcl_octree_profile),
                                                                 false);
  std::ostringstream stream;
  encoder.encodePointCloud(input, stream);
  const std::string bytes = stream.str();
  // The count PCL wrote in its frame header is what its decoder gives back: the cloud's, or one
  // point per occupied voxel with the low-resolution profile.
  PclFrameHeader written{};
  if (bytes.size() < sizeof(written)) return Status(ErrorCode::kInternal, "PCL wrote no frame header");
  std::memcpy(&written, bytes.data(), sizeof(written));
  if (written.point_count == 0 || written.point_count > cloud.points.size()) {
    return Status(ErrorCode::kInternal, "PCL's frame header declares " + std::to_string(written.point_count) +
                                            " points for a cloud of " + std::to_string(cloud.points.size()));
  }
  points_written = static_cast<std::uint32_t>(written.point_count);
  out.insert(out.end(), bytes.begin(), bytes.end());
  return Status();
}

Status DecodePclOctreeBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                           const BodyDecoderRunner* runner, PointCloud& out) {
  if (Status s = CheckPclOctreeFrameHeader(body, header.point_count); !s.ok()) return s;
  if (runner != nullptr) return runner->Run(Codec::kPclOctree, DecodePclOctreeStream, body, header.point_count, out);
  return DecodePclOctreeStream(body, header.point_count, out);
}

}  // namespace pointcull::detail
