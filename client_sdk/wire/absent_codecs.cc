// The codecs a lean SDK build leaves out (POINTCULL_WITH_PCL=OFF, POINTCULL_WITH_DRACO=OFF): their
// encoder and decoder say so, with the option that brings them back, instead of the library
// failing to link. CodecInThisBuild() tells a program beforehand.
#include "codec_bodies.h"

#include <string>

namespace pointcull::detail {
namespace {

[[maybe_unused]] Status Absent(const char* codec, const char* option) {
  return Status(ErrorCode::kCodecMismatch, std::string("codec ") + codec + " is not in this build of the SDK (" +
                                               option + "=OFF): use voxel or raw, or rebuild with it");
}

}  // namespace

#ifndef POINTCULL_HAVE_PCL
Status AppendPclOctreeBody(const PointCloud&, const EncodeOptions&, std::vector<std::uint8_t>&, std::uint32_t&) {
  return Absent("pcl_octree", "POINTCULL_WITH_PCL");
}
Status DecodePclOctreeBody(std::span<const std::uint8_t>, const PayloadHeader&, const BodyDecoderRunner*,
                           PointCloud&) {
  return Absent("pcl_octree", "POINTCULL_WITH_PCL");
}
#endif

#ifndef POINTCULL_HAVE_DRACO
Status AppendDracoBody(const PointCloud&, const EncodeOptions&, std::vector<std::uint8_t>&) {
  return Absent("draco", "POINTCULL_WITH_DRACO");
}
Status DecodeDracoBody(std::span<const std::uint8_t>, const PayloadHeader&, const BodyDecoderRunner*,
                       PointCloud&) {
  return Absent("draco", "POINTCULL_WITH_DRACO");
}
#endif

}  // namespace pointcull::detail

namespace pointcull {

bool CodecInThisBuild(Codec codec) {
  switch (codec) {
    case Codec::kRaw:
    case Codec::kVoxel: return true;
#ifdef POINTCULL_HAVE_DRACO
    case Codec::kDraco: return true;
#endif
#ifdef POINTCULL_HAVE_PCL
    case Codec::kPclOctree: return true;
#endif
    default: return false;
  }
}

}  // namespace pointcull
