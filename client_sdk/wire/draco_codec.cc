// Draco body: exactly a Draco point-cloud bitstream (2.x), as any Draco 1.5 encoder writes it, so a
// robot that already has one (draco3d, ROS point_cloud_transport's draco plugin) sends its bytes
// as they are. POSITION (3 components) is required; COLOR (3 or 4 components; uint8, uint16 or
// float in 0..1, its depth read from the stream) is optional. Our encoder writes float32 positions
// quantized by Draco and uint8 colours; with draco_color_bits < 8 each channel is reduced to its
// bin's centre value before Draco sees it (Draco only quantizes float attributes), so any decoder
// still reads full-range 8-bit colours. docs/wire-format.md is the byte-level description.
//
// Bodies of SDK 0.1 carried one byte of colour bits before the stream; they are still read (the
// stream's magic tells the two apart) so robots in the field keep working.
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

// The value a channel reduced to `bits` bits is sent as: its bin's centre on the 8-bit scale.
std::uint8_t ReduceChannel(std::uint8_t v, int bits) {
  if (bits >= 8) return v;
  const int shift = 8 - bits;
  return static_cast<std::uint8_t>(((v >> shift) << shift) | (1 << (shift - 1)));
}

// SDK 0.1's colour channels, pre-shifted to `shift` fewer bits: back to the bin's centre.
std::uint8_t ExpandLegacyChannel(std::uint8_t v, int shift) {
  if (shift == 0) return v;
  const int max_in = (1 << (8 - shift)) - 1;
  const int value = v > max_in ? max_in : v;
  return static_cast<std::uint8_t>((value << shift) | (1 << (shift - 1)));
}

constexpr char kDracoMagic[] = "DRACO";
constexpr std::size_t kDracoMagicBytes = 5;

bool StartsWithDracoMagic(std::span<const std::uint8_t> bytes) {
  return bytes.size() >= kDracoMagicBytes && std::memcmp(bytes.data(), kDracoMagic, kDracoMagicBytes) == 0;
}

}  // namespace

Status AppendDracoBody(const PointCloud& cloud, const EncodeOptions& options,
                       std::vector<std::uint8_t>& out) {
  if (Status s = CheckOptions(options); !s.ok()) return s;
  // Draco cannot encode an empty cloud: the body is empty and the header's zero point count says
  // all there is to say.
  if (cloud.points.empty()) return Status();
  const auto n = static_cast<draco::PointIndex::ValueType>(cloud.points.size());
  const int bits = options.draco_color_bits;
  std::vector<float> xyz(static_cast<std::size_t>(n) * 3);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(n) * 3);
  for (std::size_t i = 0; i < cloud.points.size(); ++i) {
    const PointXYZRGB& p = cloud.points[i];
    xyz[3 * i] = p.x;
    xyz[3 * i + 1] = p.y;
    xyz[3 * i + 2] = p.z;
    rgb[3 * i] = ReduceChannel(p.r, bits);
    rgb[3 * i + 1] = ReduceChannel(p.g, bits);
    rgb[3 * i + 2] = ReduceChannel(p.b, bits);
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
  if (!StartsWithDracoMagic(stream)) return Status(ErrorCode::kCorrupt, "draco body does not start with \"DRACO\"");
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

// One colour channel of any depth Draco carries, on the 8-bit scale.
bool ReadColour(const draco::PointAttribute& col, draco::AttributeValueIndex index, int legacy_shift,
                std::array<std::uint8_t, 3>& rgb) {
  switch (col.data_type()) {
    case draco::DT_FLOAT32:
    case draco::DT_FLOAT64: {
      std::array<float, 3> f{};
      if (!col.ConvertValue<float>(index, 3, f.data())) return false;
      for (int c = 0; c < 3; ++c) {
        const float v = std::isfinite(f[c]) ? std::clamp(f[c], 0.0F, 1.0F) : 0.0F;  // normalized
        rgb[c] = static_cast<std::uint8_t>(std::lround(v * 255.0F));
      }
      return true;
    }
    case draco::DT_UINT16:
    case draco::DT_INT16: {
      std::array<std::uint16_t, 3> w{};
      if (!col.ConvertValue<std::uint16_t>(index, 3, w.data())) return false;
      for (int c = 0; c < 3; ++c) rgb[c] = static_cast<std::uint8_t>(w[c] >> 8);
      return true;
    }
    default: {
      if (!col.ConvertValue<std::uint8_t>(index, 3, rgb.data())) return false;
      for (int c = 0; c < 3; ++c) rgb[c] = ExpandLegacyChannel(rgb[c], legacy_shift);
      return true;
    }
  }
}

// Draco itself, in a helper process. `body` is the Draco stream, or SDK 0.1's colour-bits byte
// followed by it.
Status DecodeDracoStream(std::span<const std::uint8_t> body, std::uint32_t point_count, PointCloud& out) {
  int legacy_shift = 0;
  if (!StartsWithDracoMagic(body)) {
    legacy_shift = 8 - body[0];
    body = body.subspan(1);
  }
  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(body.data()), body.size());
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
  if (col != nullptr && col->num_components() != 3 && col->num_components() != 4) {
    return Status(ErrorCode::kCorrupt, "draco COLOR attribute has " + std::to_string(col->num_components()) +
                                           " components (3 or 4)");
  }
  out.points.resize(pc->num_points());
  std::array<float, 3> xyz{};
  std::array<std::uint8_t, 3> rgb{0, 0, 0};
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
      if (col_index.value() >= col->size() || !ReadColour(*col, col_index, legacy_shift, rgb)) {
        return Status(ErrorCode::kCorrupt, "draco COLOR value unreadable");
      }
      p.r = rgb[0];
      p.g = rgb[1];
      p.b = rgb[2];
    }
  }
  out.width = static_cast<std::uint32_t>(out.points.size());
  out.height = 1;
  return Status();
}

}  // namespace

Status DecodeDracoBody(std::span<const std::uint8_t> body, const PayloadHeader& header,
                       const BodyDecoderRunner* runner, PointCloud& out) {
  std::span<const std::uint8_t> stream = body;
  if (!StartsWithDracoMagic(body)) {
    // SDK 0.1: one byte of colour bits (1..8), then the stream.
    if (body.size() < 1 + kDracoMagicBytes || body[0] < 1 || body[0] > 8 || !StartsWithDracoMagic(body.subspan(1))) {
      if (body.size() < kDracoMagicBytes) return Status(ErrorCode::kTruncated, "draco body shorter than Draco's magic");
      return Status(ErrorCode::kCorrupt, "draco body does not start with \"DRACO\"");
    }
    stream = body.subspan(1);
  }
  if (Status s = CheckDracoHeader(stream, header.point_count); !s.ok()) return s;
  // Past the header checks Draco still trusts its stream (BodyDecoderRunner).
  if (runner != nullptr) return runner->Run(Codec::kDraco, DecodeDracoStream, body, header.point_count, out);
  return DecodeDracoStream(body, header.point_count, out);
}

}  // namespace pointcull::detail
