// Organized frames as sensors make them: NaN pixels kept in place in a RAW payload whose header
// says so (kPayloadFlagInvalidPoints), and everything else still refused.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

namespace pointcull {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

PointCloud OrganizedWithHoles(std::uint32_t width, std::uint32_t height) {
  PointCloud cloud;
  cloud.width = width;
  cloud.height = height;
  for (std::uint32_t v = 0; v < height; ++v) {
    for (std::uint32_t u = 0; u < width; ++u) {
      const bool hole = (u + 3 * v) % 7 == 0;  // a driver's no-depth pixels
      cloud.points.push_back(hole ? PointXYZRGB{kNaN, kNaN, kNaN, 0, 0, 0, 255}
                                  : PointXYZRGB{0.001F * u, 0.001F * v, 1.0F, 10, 20, 30, 255});
    }
  }
  return cloud;
}

void Reseal(std::vector<std::uint8_t>& payload, std::uint16_t flags) {
  auto header = ParsePayloadHeader(payload, DecodeLimits{});
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  header->flags = flags;
  header->body_crc32 = Crc32({payload.data() + kPayloadHeaderBytes, header->body_bytes});
  WritePayloadHeader(*header, payload);
}

TEST(InvalidPixelsTest, AnOrganizedRawFrameKeepsItsNaNPixelsInPlaceAndSaysSo) {
  const PointCloud frame = OrganizedWithHoles(64, 48);
  auto payload = EncodePayload(frame, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  auto header = ParsePayloadHeader(*payload, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  EXPECT_EQ(header->flags, kPayloadFlagInvalidPoints);
  EXPECT_EQ(header->width, 64);
  EXPECT_EQ(header->height, 48);
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  ASSERT_EQ(decoded->size(), frame.size());
  EXPECT_EQ(decoded->width, 64U);
  for (std::size_t i = 0; i < frame.size(); ++i) {
    EXPECT_EQ(std::isnan(decoded->points[i].z), std::isnan(frame.points[i].z)) << i;
  }
}

TEST(InvalidPixelsTest, AFrameWithoutNaNPixelsDoesNotSetTheFlag) {
  PointCloud frame = OrganizedWithHoles(8, 8);
  frame = RemoveNonFinite(frame);
  frame.width = static_cast<std::uint32_t>(frame.size());
  frame.height = 1;
  auto payload = EncodePayload(frame, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok());
  EXPECT_EQ(ParsePayloadHeader(*payload, DecodeLimits{})->flags, 0);
}

TEST(InvalidPixelsTest, NaNPixelsWithoutTheFlagAreRefusedWithAMessageThatNamesIt) {
  auto payload = EncodePayload(OrganizedWithHoles(16, 16), EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok());
  Reseal(*payload, 0);  // an outside client that did not read the spec
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), ErrorCode::kNonFinitePoint);
  EXPECT_NE(decoded.status().message().find("invalid-points flag"), std::string::npos) << decoded.status().message();
}

TEST(InvalidPixelsTest, InfinityIsNeverAnInvalidPixel) {
  PointCloud frame = OrganizedWithHoles(16, 16);
  frame.points[5].x = std::numeric_limits<float>::infinity();
  auto refused = EncodePayload(frame, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), ErrorCode::kNonFinitePoint);
  // ...and smuggled into a flagged payload, the decoder refuses it too.
  frame.points[5].x = 0.5F;
  auto payload = EncodePayload(frame, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok());
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(payload->data() + kPayloadHeaderBytes + 16 * 5, &inf, sizeof inf);
  Reseal(*payload, kPayloadFlagInvalidPoints);
  EXPECT_EQ(DecodePayload(*payload, DecodeLimits{}).status().code(), ErrorCode::kNonFinitePoint);
}

TEST(InvalidPixelsTest, TheFlagIsOnlyForOrganizedRawFrames) {
  // Unorganized RAW: refused by the encoder (no place to keep a hole) and the flag by the parser.
  PointCloud loose = OrganizedWithHoles(16, 16);
  loose.width = static_cast<std::uint32_t>(loose.size());
  loose.height = 1;
  EXPECT_EQ(EncodePayload(loose, EncodeOptions{.codec = Codec::kRaw}).status().code(), ErrorCode::kNonFinitePoint);
  auto voxel = EncodePayload(RemoveNonFinite(loose), EncodeOptions{.codec = Codec::kVoxel});
  ASSERT_TRUE(voxel.ok());
  Reseal(*voxel, kPayloadFlagInvalidPoints);
  const auto parsed = ParsePayloadHeader(*voxel, DecodeLimits{});
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.status().code(), ErrorCode::kCorrupt);
  // And a bit this build does not know is refused as a newer format.
  auto raw = EncodePayload(OrganizedWithHoles(8, 8), EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(raw.ok());
  Reseal(*raw, kPayloadFlagInvalidPoints | 0x8000);
  EXPECT_EQ(ParsePayloadHeader(*raw, DecodeLimits{}).status().code(), ErrorCode::kUnsupportedVersion);
}

}  // namespace
}  // namespace pointcull
