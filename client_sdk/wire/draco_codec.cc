// Draco body: one byte with the colour bits kept, then a Draco point cloud stream with a float32
// POSITION attribute (quantized by Draco) and a uint8 COLOR attribute pre-shifted to that many bits
// (Draco only quantizes float attributes, and colour dominates the bits of a filtered frame).
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <string>

#include "codec_bodies.h"

namespace pointcull::detail {
namespace {

// Bits that make the quantization step over the cloud's largest extent at most `step`.
int BitsForStep(const PointCloud& cloud, double step) {
  float lo[3] = {cloud.points[0].x, cloud.points[0].y, cloud.points[0].z};
  float hi[3] = {lo[0], lo[1], lo[2]};
  for (const PointXYZRGB& p : cloud.points) {
    lo[0] = std::min(lo[0], p.x), hi[0] = std::max(hi[0], p.x);
    lo[1] = std::min(lo[1], p.y), hi[1] = std::max(hi[1], p.y);
    lo[2] = std::min(lo[2], p.z), hi[2] = std::max(hi[2], p.z);
  }
  const double extent = std::max({hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]});
  const int bits = static_cast<int>(std::ceil(std::log2(extent / step + 1.0)));
  return std::clamp(bits, 1, 30);
}

Status CheckOptions(const EncodeOptions& o) {
  if (!(o.draco_position_step_m >= 0.0) || o.draco_position_step_m > 10.0) {
    return Status(ErrorCode::kInvalidArgument, "draco_position_step_m must be 0..10");
  }
  if (o.draco_position_bits < 1 || o.draco_position_bits > 30) {
    return Status(ErrorCode::kInvalidArgument, "draco_position_bits must be 1..30");
  }
  if (o.draco_color_bits < 1 || o.draco_color_bits > 8) {
    return Status(ErrorCode::kInvalidArgument, "draco_color_bits must be 1..8");
  }
  if (o.draco_encode_speed < 0 || o.draco_encode_speed > 10 || o.draco_decode_speed < 0 ||
      o.draco_decode_speed > 10) {
    return Status(ErrorCode::kInvalidArgument, "draco speeds must be 0..10");
  }
  return Status();
}

// Reconstructs a channel quantized to `bits` at the centre of its bin.
std::uint8_t ExpandChannel(std::uint8_t v, int shift) {
  if (shift == 0) return v;
  const int max_in = (1 << (8 - shift)) - 1;
  const int value = v > max_in ? max_in : v;
  return static_cast<std::uint8_t>((value << shift) | (1 << (shift - 1)));
}

}  // namespace

Status AppendDracoBody(const PointCloud& cloud, const EncodeOptions& options,
                       std::vector<std::uint8_t>& out) {
  if (Status s = CheckOptions(options); !s.ok()) return s;
  out.push_back(static_cast<std::uint8_t>(options.draco_color_bits));
  // Draco cannot encode an empty cloud; the header's zero point count says all there is to say.
  if (cloud.points.empty()) return Status();
  const auto n = static_cast<draco::PointIndex::ValueType>(cloud.points.size());
  const int shift = 8 - options.draco_color_bits;
  std::vector<float> xyz(static_cast<std::size_t>(n) * 3);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(n) * 3);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const PointXYZRGB& p = cloud.points[i];
    xyz[3 * i] = p.x;
    xyz[3 * i + 1] = p.y;
    xyz[3 * i + 2] = p.z;
    rgb[3 * i] = static_cast<std::uint8_t>(p.r >> shift);
    rgb[3 * i + 1] = static_cast<std::uint8_t>(p.g >> shift);
    rgb[3 * i + 2] = static_cast<std::uint8_t>(p.b >> shift);
  }
  draco::PointCloudBuilder builder;
  builder.Start(n);
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_UINT8);
  builder.SetAttributeValuesForAllPoints(pos, xyz.data(), 3 * sizeof(float));
  builder.SetAttributeValuesForAllPoints(col, rgb.data(), 3);
  std::unique_ptr<draco::PointCloud> pc = builder.Finalize(false);
  if (!pc) return Status(ErrorCode::kInternal, "draco could not build the point cloud");

  draco::Encoder encoder;
  const int position_bits = options.draco_position_step_m > 0
                                ? BitsForStep(cloud, options.draco_position_step_m)
                                : options.draco_position_bits;
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
  encoder.SetSpeedOptions(options.draco_encode_speed, options.draco_decode_speed);
  draco::EncoderBuffer buffer;
  const draco::Status status = encoder.EncodePointCloudToBuffer(*pc, &buffer);
  if (!status.ok()) {
    return Status(ErrorCode::kInternal, std::string("draco encode failed: ") + status.error_msg());
  }
  out.insert(out.end(), buffer.data(), buffer.data() + buffer.size());
  return Status();
}

namespace {

// Draco sizes its attribute buffers from the point count in its own stream, unchecked: a 30-byte
// body declaring 84 million points made it allocate 2.4 GB (found by fuzz_draco). Before Draco
// sees a byte: its header must be a point cloud (bitstream 2.x, sequential or kd-tree, no
// metadata), and the point count it declares must be the payload header's, which the limits and
// the expansion ratio have already bounded.
Status CheckDracoHeader(std::span<const std::uint8_t> stream, std::uint32_t points) {
  // "DRACO", version major, minor, encoder type, method, flags (u16), then the int32 point count.
  constexpr std::size_t kHeader = 11;
  if (stream.size() < kHeader + 4) return Status(ErrorCode::kTruncated, "draco stream shorter than its header");
  if (std::memcmp(stream.data(), "DRACO", 5) != 0) return Status(ErrorCode::kCorrupt, "draco stream lacks its magic");
  const std::uint8_t major = stream[5], type = stream[7], method = stream[8];
  const std::uint16_t flags = static_cast<std::uint16_t>(stream[9] | (stream[10] << 8));
  if (major != 2 || type != 0 /* POINT_CLOUD */ || method > 1 || flags != 0) {
    return Status(ErrorCode::kCorrupt, "draco stream is not a plain point cloud of bitstream 2.x");
  }
  std::int32_t declared = 0;
  std::memcpy(&declared, stream.data() + kHeader, sizeof(declared));  // little endian on the wire
  if (declared < 0 || static_cast<std::uint32_t>(declared) != points) {
    return Status(ErrorCode::kPointCountMismatch, "draco stream declares " + std::to_string(declared) +
                                                      " points, header " + std::to_string(points));
  }
  return Status();
}

// Draco itself, in a helper process.
Status DecodeDracoStream(std::span<const std::uint8_t> body, std::uint32_t point_count, PointCloud& out) {
  const int color_bits = body[0];
  const int shift = 8 - color_bits;
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(body.data() + 1), body.size() - 1);
  draco::Decoder decoder;
  auto decoded = decoder.DecodePointCloudFromBuffer(&buffer);
  if (!decoded.ok()) {
    return Status(ErrorCode::kCorrupt,
                  std::string("draco decode failed: ") + decoded.status().error_msg());
  }
  std::unique_ptr<draco::PointCloud> pc = std::move(decoded).value();
  if (!pc) return Status(ErrorCode::kCorrupt, "draco decoded no point cloud");
  if (pc->num_points() != point_count) {
    return Status(ErrorCode::kPointCountMismatch,
                  "draco stream holds " + std::to_string(pc->num_points()) +
                      " points, header declares " + std::to_string(point_count));
  }
  const draco::PointAttribute* pos = pc->GetNamedAttribute(draco::GeometryAttribute::POSITION);
  const draco::PointAttribute* col = pc->GetNamedAttribute(draco::GeometryAttribute::COLOR);
  if (pos == nullptr || pos->num_components() != 3) {
    return Status(ErrorCode::kCorrupt, "draco stream has no 3-component POSITION attribute");
  }
  if (col != nullptr && col->num_components() < 3) {
    return Status(ErrorCode::kCorrupt, "draco COLOR attribute has fewer than 3 components");
  }
  out.points.resize(pc->num_points());
  std::array<float, 3> xyz{};
  std::array<std::uint8_t, 4> rgb{0, 0, 0, 255};
  for (draco::PointIndex i(0); i < pc->num_points(); ++i) {
    PointXYZRGB& p = out.points[i.value()];
    // Draco does not bounds-check mapped indices; a hostile stream must not read past its buffer.
    const draco::AttributeValueIndex pos_index = pos->mapped_index(i);
    if (pos_index.value() >= pos->size() ||
        !pos->ConvertValue<float>(pos_index, 3, xyz.data())) {
      return Status(ErrorCode::kCorrupt, "draco POSITION value unreadable");
    }
    p.x = xyz[0];
    p.y = xyz[1];
    p.z = xyz[2];
    if (col != nullptr) {
      const draco::AttributeValueIndex col_index = col->mapped_index(i);
      if (col_index.value() >= col->size() ||
          !col->ConvertValue<std::uint8_t>(col_index, 3, rgb.data())) {
        return Status(ErrorCode::kCorrupt, "draco COLOR value unreadable");
      }
      p.r = ExpandChannel(rgb[0], shift);
      p.g = ExpandChannel(rgb[1], shift);
      p.b = ExpandChannel(rgb[2], shift);
    }
  }
  out.width = static_cast<std::uint32_t>(out.points.size());
  out.height = 1;
  return Status();
}

}  // namespace

Status DecodeDracoBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                       const BodyDecoderRunner* runner, PointCloud& out) {
  if (body.size() < 2) return Status(ErrorCode::kTruncated, "draco body too short");
  const int color_bits = body[0];
  if (color_bits < 1 || color_bits > 8) {
    return Status(ErrorCode::kCorrupt, "draco body declares " + std::to_string(color_bits) +
                                           " colour bits (1..8)");
  }
  if (Status s = CheckDracoHeader(body.subspan(1), header.point_count); !s.ok()) return s;
  // Past the header checks Draco still trusts its stream (BodyDecoderRunner).
  if (runner != nullptr) return runner->Run(Codec::kDraco, DecodeDracoStream, body, header.point_count, out);
  return DecodeDracoStream(body, header.point_count, out);
}

}  // namespace pointcull::detail
