// PCL octree compression behind the payload header. Encoding is PCL's own. Decoding is contained
// (contained_decode.h): PCL's decoder resizes vectors to sizes read from the stream and divides by
// frequencies read from the stream.
#include <pcl/compression/octree_pointcloud_compression.h>
#include <pcl/point_types.h>

#include <cstring>
#include <sstream>
#include <string>

#include "codec_bodies.h"
#include "contained_decode.h"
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

// PCL itself, in a helper process. Its reads past the end of the stream would loop forever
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
                           std::vector<std::uint8_t>& out) {
  if (cloud.points.empty()) return Status();  // PCL cannot encode nothing; the header says 0
  PclCloud::Ptr input(new PclCloud(ToPcl<pcl::PointXYZRGB>(cloud)));
  input->width = static_cast<std::uint32_t>(input->size());
  input->height = 1;
  pcl::io::OctreePointCloudCompression<pcl::PointXYZRGB> encoder(ToPcl(options.pcl_octree_profile),
                                                                 false);
  std::ostringstream stream;
  encoder.encodePointCloud(input, stream);
  const std::string bytes = stream.str();
  out.insert(out.end(), bytes.begin(), bytes.end());
  return Status();
}

Status DecodePclOctreeBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                           const DecodeLimits& limits, std::uint64_t isolation_key, PointCloud& out) {
  static constexpr char kIdentifier[] = "<PCL-OCT-COMPRESSED>";
  if (body.size() < sizeof(kIdentifier) - 1 ||
      std::memcmp(body.data(), kIdentifier, sizeof(kIdentifier) - 1) != 0) {
    return Status(ErrorCode::kCorrupt, "PCL octree body does not start with its frame identifier");
  }
  const ContainmentLimits containment{limits.pcl_octree_timeout_ms, limits.pcl_octree_memory_mb,
                                      limits.idle_decoder_helpers};
  return DecodeContained("PCL octree", DecodePclOctreeStream, body, header.point_count, containment, isolation_key,
                         out);
}

}  // namespace pointcull::detail
