#ifndef POINTCULL_CLIENT_SDK_WIRE_CODEC_BODIES_H_
#define POINTCULL_CLIENT_SDK_WIRE_CODEC_BODIES_H_

// The per-codec halves behind EncodePayload/DecodePayload. Encoders append their body to `out`
// (which already holds the header's space); decoders get a body whose header has been checked
// (sizes, limits, checksum) and must still treat every byte as hostile.

#include <cstdint>
#include <span>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull::detail {

Status AppendRawBody(const PointCloud& cloud, std::vector<std::uint8_t>& out);
Status DecodeRawBody(std::span<const std::uint8_t> body, const PayloadHeader& header, PointCloud& out);

Status AppendDracoBody(const PointCloud& cloud, const EncodeOptions& options,
                       std::vector<std::uint8_t>& out);
// Draco and PCL octree check what they can of their stream, then run their decoder through
// `runner` when given (it trusts its stream: see BodyDecoderRunner), in this process otherwise.
Status DecodeDracoBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                       const BodyDecoderRunner* runner, PointCloud& out);

Status AppendVoxelBody(const PointCloud& cloud, const EncodeOptions& options,
                       std::vector<std::uint8_t>& out);
Status DecodeVoxelBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                       PointCloud& out);

/// `points_written`: the points the body holds, which PCL's low-resolution profile makes fewer
/// than the cloud's (one per voxel): the payload header must declare these.
Status AppendPclOctreeBody(const PointCloud& cloud, const EncodeOptions& options,
                           std::vector<std::uint8_t>& out, std::uint32_t& points_written);
Status DecodePclOctreeBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                           const BodyDecoderRunner* runner, PointCloud& out);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_WIRE_CODEC_BODIES_H_
