// The Draco body is a plain Draco point-cloud bitstream: what Draco's own encoder writes (as draco3d
// or ROS point_cloud_transport's plugin would, with their attribute layouts) decodes, and what the
// SDK writes decodes with Draco alone to full-range colours.
#include <draco/compression/decode.h>
#include <draco/compression/encode.h>
#include <draco/point_cloud/point_cloud_builder.h>
#include <gtest/gtest.h>

#include <cstring>
#include <random>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

namespace pointcull {
namespace {

PointCloud Cloud(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5F, 0.5F);
  std::uniform_int_distribution<int> c(0, 255);
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    cloud.points.push_back(PointXYZRGB{u(rng), u(rng), 1.5F + u(rng), static_cast<std::uint8_t>(c(rng)),
                                       static_cast<std::uint8_t>(c(rng)), static_cast<std::uint8_t>(c(rng)), 255});
  }
  return cloud;
}

// A PCUL payload around any body: what an outside client builds from docs/wire-format.md.
std::vector<std::uint8_t> Wrap(Codec codec, std::uint32_t points, const std::vector<std::uint8_t>& body) {
  std::vector<std::uint8_t> payload(kPayloadHeaderBytes + body.size());
  if (!body.empty()) std::memcpy(payload.data() + kPayloadHeaderBytes, body.data(), body.size());
  PayloadHeader header;
  header.codec = codec;
  header.point_count = points;
  header.body_bytes = static_cast<std::uint32_t>(body.size());
  header.body_crc32 = Crc32(body);
  WritePayloadHeader(header, payload);
  return payload;
}

enum class ColourLayout { kNone, kRgbUint8, kRgbaUint8, kRgbFloat };

// Draco's own encoder, configured as another program would: speeds and methods of its choosing.
std::vector<std::uint8_t> DracoStream(const PointCloud& cloud, ColourLayout colour, int speed, int position_bits) {
  const auto n = static_cast<draco::PointIndex::ValueType>(cloud.size());
  std::vector<float> xyz;
  std::vector<std::uint8_t> rgba;
  std::vector<float> rgbf;
  for (const PointXYZRGB& p : cloud.points) {
    xyz.insert(xyz.end(), {p.x, p.y, p.z});
    rgba.insert(rgba.end(), {p.r, p.g, p.b, 200});
    rgbf.insert(rgbf.end(), {p.r / 255.0F, p.g / 255.0F, p.b / 255.0F});
  }
  draco::PointCloudBuilder builder;
  builder.Start(n);
  const int pos = builder.AddAttribute(draco::GeometryAttribute::POSITION, 3, draco::DT_FLOAT32);
  builder.SetAttributeValuesForAllPoints(pos, xyz.data(), 3 * sizeof(float));
  if (colour == ColourLayout::kRgbUint8 || colour == ColourLayout::kRgbaUint8) {
    const int comps = colour == ColourLayout::kRgbaUint8 ? 4 : 3;
    std::vector<std::uint8_t> values;
    for (std::size_t i = 0; i < cloud.size(); ++i) values.insert(values.end(), &rgba[4 * i], &rgba[4 * i] + comps);
    const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, comps, draco::DT_UINT8);
    builder.SetAttributeValuesForAllPoints(col, values.data(), comps);
  } else if (colour == ColourLayout::kRgbFloat) {
    const int col = builder.AddAttribute(draco::GeometryAttribute::COLOR, 3, draco::DT_FLOAT32);
    builder.SetAttributeValuesForAllPoints(col, rgbf.data(), 3 * sizeof(float));
  }
  std::unique_ptr<draco::PointCloud> pc = builder.Finalize(false);
  draco::Encoder encoder;
  encoder.SetAttributeQuantization(draco::GeometryAttribute::POSITION, position_bits);
  encoder.SetSpeedOptions(speed, speed);
  draco::EncoderBuffer buffer;
  EXPECT_TRUE(encoder.EncodePointCloudToBuffer(*pc, &buffer).ok());
  return std::vector<std::uint8_t>(buffer.data(), buffer.data() + buffer.size());
}

// Draco reorders points: pair each decoded point with the nearest original.
const PointXYZRGB& Nearest(const PointCloud& cloud, const PointXYZRGB& q) {
  const PointXYZRGB* best = &cloud.points[0];
  float best_d = 1e30F;
  for (const PointXYZRGB& p : cloud.points) {
    const float d = (p.x - q.x) * (p.x - q.x) + (p.y - q.y) * (p.y - q.y) + (p.z - q.z) * (p.z - q.z);
    if (d < best_d) best_d = d, best = &p;
  }
  return *best;
}

int WorstColourError(const PointCloud& original, const PointCloud& decoded) {
  int worst = 0;
  for (const PointXYZRGB& q : decoded.points) {
    const PointXYZRGB& p = Nearest(original, q);
    worst = std::max({worst, std::abs(p.r - q.r), std::abs(p.g - q.g), std::abs(p.b - q.b)});
  }
  return worst;
}

TEST(DracoWireTest, StreamsAsDracosOwnEncoderWritesThemDecode) {
  const PointCloud cloud = Cloud(400, 1);
  struct Case {
    ColourLayout colour;
    int speed;
    const char* what;
  };
  for (const Case& c : {Case{ColourLayout::kRgbUint8, 5, "rgb uint8, kd-tree"},
                        Case{ColourLayout::kRgbaUint8, 7, "rgba uint8 (alpha ignored)"},
                        Case{ColourLayout::kRgbFloat, 5, "rgb float 0..1"},
                        Case{ColourLayout::kRgbUint8, 10, "rgb uint8, sequential (speed 10)"},
                        Case{ColourLayout::kNone, 5, "positions only"}}) {
    SCOPED_TRACE(c.what);
    const auto payload = Wrap(Codec::kDraco, 400, DracoStream(cloud, c.colour, c.speed, 20));
    const auto decoded = DecodePayload(payload, DecodeLimits{});
    ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
    ASSERT_EQ(decoded->size(), 400U);
    if (c.colour == ColourLayout::kNone) {
      for (const PointXYZRGB& p : decoded->points) EXPECT_EQ(p.r + p.g + p.b, 0);
    } else {
      // uint8 colours are exact; float ones round to the nearest of 256 levels.
      EXPECT_LE(WorstColourError(cloud, *decoded), c.colour == ColourLayout::kRgbFloat ? 1 : 0);
    }
  }
}

TEST(DracoWireTest, TheSdksBodyIsAPlainDracoStreamWithFullRangeColours) {
  const PointCloud cloud = Cloud(300, 2);
  EncodeOptions options{.codec = Codec::kDraco};
  options.draco_position_bits = 20;
  options.draco_color_bits = 5;
  const auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  const std::uint8_t* body = payload->data() + kPayloadHeaderBytes;
  ASSERT_EQ(std::memcmp(body, "DRACO", 5), 0) << "the body must be Draco's stream from its first byte";

  draco::DecoderBuffer buffer;
  buffer.Init(reinterpret_cast<const char*>(body), payload->size() - kPayloadHeaderBytes);
  draco::Decoder decoder;
  auto decoded = decoder.DecodePointCloudFromBuffer(&buffer);
  ASSERT_TRUE(decoded.ok()) << decoded.status().error_msg();
  const draco::PointAttribute* col = decoded.value()->GetNamedAttribute(draco::GeometryAttribute::COLOR);
  ASSERT_NE(col, nullptr);
  EXPECT_EQ(col->data_type(), draco::DT_UINT8);
  // 3 bits dropped: Draco alone gives each channel its bin's centre, at most 4 from the original.
  int worst = 0, top = 0;
  for (draco::PointIndex i(0); i < decoded.value()->num_points(); ++i) {
    std::uint8_t rgb[3];
    ASSERT_TRUE(col->ConvertValue<std::uint8_t>(col->mapped_index(i), 3, rgb));
    top = std::max<int>(top, rgb[0]);
    std::array<float, 3> xyz{};
    decoded.value()->GetNamedAttribute(draco::GeometryAttribute::POSITION)
        ->ConvertValue<float>(decoded.value()->GetNamedAttribute(draco::GeometryAttribute::POSITION)->mapped_index(i), 3,
                              xyz.data());
    const PointXYZRGB& p = Nearest(cloud, PointXYZRGB{xyz[0], xyz[1], xyz[2], 0, 0, 0, 255});
    worst = std::max(worst, std::abs(p.r - rgb[0]));
  }
  EXPECT_LE(worst, 4);
  EXPECT_GT(top, 200) << "colours must be on the 8-bit scale, not pre-shifted";
  // And through the SDK's own decoder the same.
  const auto ours = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(ours.ok()) << ours.status().ToString();
  EXPECT_LE(WorstColourError(cloud, *ours), 4);
}

TEST(DracoWireTest, Sdk01BodiesWithTheirColourBitsByteStillDecode) {
  // SDK 0.1 wrote one byte of colour bits, then a stream of channels shifted down to that many bits.
  PointCloud shifted = Cloud(200, 3);
  const PointCloud original = shifted;
  for (PointXYZRGB& p : shifted.points) p.r >>= 3, p.g >>= 3, p.b >>= 3;
  std::vector<std::uint8_t> body{5};
  const auto stream = DracoStream(shifted, ColourLayout::kRgbUint8, 5, 20);
  body.insert(body.end(), stream.begin(), stream.end());
  const auto decoded = DecodePayload(Wrap(Codec::kDraco, 200, body), DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_LE(WorstColourError(original, *decoded), 4);
}

TEST(DracoWireTest, ABodyThatIsNoDracoStreamSaysSo) {
  const std::vector<std::uint8_t> not_draco = {'P', 'L', 'Y', ' ', 'x', 'y', 'z', 0, 0, 0, 0, 0, 0, 0, 0, 0};
  const auto decoded = DecodePayload(Wrap(Codec::kDraco, 3, not_draco), DecodeLimits{});
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), ErrorCode::kCorrupt);
  EXPECT_NE(decoded.status().message().find("DRACO"), std::string::npos) << decoded.status().message();
}

}  // namespace
}  // namespace pointcull
