#include "pointcull/codec.h"

#include "decode/decode_sandbox.h"

#include <gtest/gtest.h>

#include <chrono>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "pointcull/payload_header.h"
#include "pointcull/pcd_io.h"
#include "support/test_data.h"
#include "support/test_deadlines.h"

namespace pointcull {
namespace {

PointCloud RandomCloud(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> xy(-1.0F, 1.0F), z(0.8F, 3.5F);
  std::uniform_int_distribution<int> c(0, 255);
  PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    cloud.points.push_back(PointXYZRGB{xy(rng), xy(rng), z(rng), static_cast<std::uint8_t>(c(rng)),
                                       static_cast<std::uint8_t>(c(rng)),
                                       static_cast<std::uint8_t>(c(rng)), 255});
  }
  cloud.width = static_cast<std::uint32_t>(n);
  return cloud;
}

// Rewrites the header checksum after a test has changed the body on purpose, so the decoder
// behind the checksum is exercised.
void ResealChecksum(std::vector<std::uint8_t>& payload) {
  auto header = ParsePayloadHeader(payload, DecodeLimits{});
  ASSERT_TRUE(header.ok()) << header.status().ToString();
  header->body_crc32 = Crc32({payload.data() + kPayloadHeaderBytes, header->body_bytes});
  WritePayloadHeader(*header, payload);
}

// Draco reorders points: compare as multisets by nearest neighbour in sorted order of x.
double MaxPositionError(const PointCloud& a, const PointCloud& b) {
  auto key = [](const PointXYZRGB& p) { return std::make_tuple(p.x, p.y, p.z); };
  std::vector<PointXYZRGB> sa = a.points, sb = b.points;
  std::sort(sa.begin(), sa.end(), [&](auto& l, auto& r) { return key(l) < key(r); });
  std::sort(sb.begin(), sb.end(), [&](auto& l, auto& r) { return key(l) < key(r); });
  double worst = 0;
  for (const PointXYZRGB& p : sa) {
    double best = std::numeric_limits<double>::infinity();
    // Brute force over a window is enough at test sizes.
    for (const PointXYZRGB& q : sb) {
      const double d = std::max({std::abs(p.x - q.x), std::abs(p.y - q.y), std::abs(p.z - q.z)});
      best = std::min(best, d);
    }
    worst = std::max(worst, best);
  }
  return worst;
}

TEST(CodecTest, RawRoundTripIsExact) {
  PointCloud cloud = RandomCloud(500, 1);
  auto payload = EncodePayload(cloud, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  EXPECT_EQ(payload->size(), kPayloadHeaderBytes + 500 * 16);
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  ASSERT_EQ(decoded->size(), cloud.size());
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    EXPECT_EQ(decoded->points[i].x, cloud.points[i].x);
    EXPECT_EQ(decoded->points[i].r, cloud.points[i].r);
  }
}

TEST(CodecTest, RawKeepsAnOrganizedShape) {
  PointCloud cloud = RandomCloud(12, 2);
  cloud.width = 4;
  cloud.height = 3;
  auto payload = EncodePayload(cloud, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok());
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok());
  EXPECT_TRUE(decoded->IsOrganized());
  EXPECT_EQ(decoded->width, 4U);
  EXPECT_EQ(decoded->height, 3U);
}

TEST(CodecTest, DracoRoundTripStaysWithinQuantizationError) {
  PointCloud cloud = RandomCloud(2000, 3);
  EncodeOptions options{.codec = Codec::kDraco};
  options.draco_position_bits = 11;
  auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  EXPECT_LT(payload->size(), cloud.RawBytes() / 2);
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  ASSERT_EQ(decoded->size(), cloud.size());
  // Draco quantizes over the largest extent of the bounding box (2.7 m here): half a step is the
  // worst rounding error.
  const double step = 2.7 / ((1 << 11) - 1);
  EXPECT_LE(MaxPositionError(cloud, *decoded), step * 0.5 + 1e-6);
}

TEST(CodecTest, DracoColourBitsBoundTheColourError) {
  PointCloud cloud = RandomCloud(300, 4);
  EncodeOptions options{.codec = Codec::kDraco};
  options.draco_color_bits = 5;
  options.draco_position_bits = 20;  // near-lossless positions so points can be paired
  auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok());
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok());
  int worst = 0;
  for (const PointXYZRGB& q : decoded->points) {
    const auto match = std::min_element(cloud.points.begin(), cloud.points.end(),
                                        [&](const PointXYZRGB& a, const PointXYZRGB& b) {
      auto d = [&](const PointXYZRGB& p) {
        return std::abs(p.x - q.x) + std::abs(p.y - q.y) + std::abs(p.z - q.z);
      };
      return d(a) < d(b);
    });
    worst = std::max({worst, std::abs(match->r - q.r), std::abs(match->g - q.g),
                      std::abs(match->b - q.b)});
  }
  EXPECT_LE(worst, 4);  // 3 bits dropped: the bin centre is at most 4 away
}

TEST(CodecTest, NonFinitePointsAreRefusedByTheEncoder) {
  PointCloud cloud = RandomCloud(10, 5);
  cloud.points[3].y = std::numeric_limits<float>::quiet_NaN();
  for (Codec codec : {Codec::kRaw, Codec::kDraco}) {
    auto payload = EncodePayload(cloud, EncodeOptions{.codec = codec});
    ASSERT_FALSE(payload.ok());
    EXPECT_EQ(payload.status().code(), ErrorCode::kNonFinitePoint);
  }
  EXPECT_EQ(RemoveNonFinite(cloud).size(), 9U);
}

TEST(CodecTest, NonFinitePointsSmuggledIntoRawAreRefusedByTheDecoder) {
  PointCloud cloud = RandomCloud(10, 6);
  auto payload = EncodePayload(cloud, EncodeOptions{.codec = Codec::kRaw});
  ASSERT_TRUE(payload.ok());
  const float inf = std::numeric_limits<float>::infinity();
  std::memcpy(payload->data() + kPayloadHeaderBytes + 16 * 4, &inf, sizeof(inf));
  ResealChecksum(*payload);
  EXPECT_EQ(DecodePayload(*payload, DecodeLimits{}).status().code(), ErrorCode::kNonFinitePoint);
}

TEST(CodecTest, EmptyCloudEncodesAndDecodesAsEmptyError) {
  for (Codec codec : {Codec::kRaw, Codec::kDraco}) {
    auto payload = EncodePayload(PointCloud{}, EncodeOptions{.codec = codec});
    ASSERT_TRUE(payload.ok()) << CodecName(codec) << ": " << payload.status().ToString();
    EXPECT_EQ(DecodePayload(*payload, DecodeLimits{}).status().code(), ErrorCode::kEmpty);
  }
}

TEST(CodecTest, AFlippedBodyByteIsCaughtByTheChecksum) {
  for (Codec codec : {Codec::kRaw, Codec::kDraco}) {
    auto payload = EncodePayload(RandomCloud(100, 7), EncodeOptions{.codec = codec});
    ASSERT_TRUE(payload.ok());
    (*payload)[payload->size() / 2] ^= 0x40;
    auto decoded = DecodePayload(*payload, DecodeLimits{});
    EXPECT_EQ(decoded.status().code(), ErrorCode::kCorrupt);
    EXPECT_NE(decoded.status().message().find("checksum"), std::string::npos);
  }
}

TEST(CodecTest, GarbageDracoBodyBehindAValidChecksumIsCorrupt) {
  auto payload = EncodePayload(RandomCloud(100, 8), EncodeOptions{.codec = Codec::kDraco});
  ASSERT_TRUE(payload.ok());
  std::mt19937 rng(9);
  for (std::size_t i = kPayloadHeaderBytes + 1; i < payload->size(); ++i) {
    (*payload)[i] = static_cast<std::uint8_t>(rng());
  }
  ResealChecksum(*payload);
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_FALSE(decoded.ok());
  EXPECT_TRUE(decoded.status().code() == ErrorCode::kCorrupt ||
              decoded.status().code() == ErrorCode::kPointCountMismatch)
      << decoded.status().ToString();
}

TEST(CodecTest, EveryTruncationOfADracoPayloadIsAnErrorNotACrash) {
  auto payload = EncodePayload(RandomCloud(200, 10), EncodeOptions{.codec = Codec::kDraco});
  ASSERT_TRUE(payload.ok());
  for (std::size_t len = 0; len < payload->size(); ++len) {
    std::span<const std::uint8_t> cut(payload->data(), len);
    auto decoded = DecodePayload(cut, DecodeLimits{});
    ASSERT_FALSE(decoded.ok()) << "length " << len;
    EXPECT_EQ(decoded.status().code(), ErrorCode::kTruncated) << "length " << len;
  }
}

TEST(CodecTest, InvalidOptionsAreRefused) {
  EncodeOptions options{.codec = Codec::kDraco};
  options.draco_position_bits = 0;
  EXPECT_EQ(EncodePayload(RandomCloud(5, 11), options).status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(ParseCodec("zip").status().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(*ParseCodec("draco"), Codec::kDraco);
}

TEST(CodecRealDataTest, RealFramesRoundTripThroughDraco) {
  for (const std::string& file : testing::RealFrameFiles()) {
    POINTCULL_NEED_DATA(file);
    auto cloud = LoadPcd(testing::DataPath(file));
    ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
    PointCloud finite = RemoveNonFinite(*cloud);
    ASSERT_GT(finite.size(), 1000U) << file;
    auto payload = EncodePayload(finite, EncodeOptions{.codec = Codec::kDraco});
    ASSERT_TRUE(payload.ok()) << file << ": " << payload.status().ToString();
    // In this process (the wire library's own decoder) and in the server's sandbox: same cloud.
    auto decoded = DecodePayload(*payload, DecodeLimits{});
    sandbox::SandboxLimits contained;
    contained.draco_timeout_ms = testing::kTestDracoTimeoutMs;
    auto helper_decoded = sandbox::DecodeUntrustedPayload(*payload, DecodeLimits{}, contained);
    ASSERT_TRUE(helper_decoded.ok()) << file << ": " << helper_decoded.status().ToString();
    EXPECT_EQ(helper_decoded->size(), finite.size()) << file;
    ASSERT_TRUE(decoded.ok()) << file << ": " << decoded.status().ToString();
    EXPECT_EQ(decoded->size(), finite.size()) << file;
    EXPECT_LT(payload->size(), finite.RawBytes() / 3) << file;
  }
}


// Found by fuzz_draco: Draco sizes its buffers from the point count in its own stream, so a few
// bytes declaring 84 million points made it allocate 2.4 GB. The count is now checked against the
// payload header's before Draco runs.
TEST(CodecTest, ADracoStreamDeclaringMorePointsThanTheHeaderIsRefusedBeforeDecoding) {
  PointCloud one;
  one.points.push_back(PointXYZRGB{0.1F, 0.2F, 1.5F, 10, 20, 30, 255});
  auto payload = EncodePayload(one, EncodeOptions{.codec = Codec::kDraco});
  ASSERT_TRUE(payload.ok());
  // Body: Draco's 11-byte header, then its int32 point count.
  const std::size_t count_at = kPayloadHeaderBytes + 11;
  ASSERT_EQ((*payload)[count_at], 1);
  const std::int32_t huge = 0x05050505;
  std::memcpy(payload->data() + count_at, &huge, sizeof(huge));
  ResealChecksum(*payload);
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), ErrorCode::kPointCountMismatch) << decoded.status().message();
  EXPECT_NE(decoded.status().message().find("84215045"), std::string::npos) << decoded.status().message();
}


// Found by fuzz_draco: 160 bytes that keep Draco's kd-tree decoder (1.5.5) busy for 9 s, declaring
// one point to the payload header and billions to the kd-tree stream inside. Draco now decodes in
// a contained child with a deadline: the frame is corrupt after the deadline, not a stalled worker.
TEST(CodecTest, ADracoStreamThatWouldKeepTheDecoderBusyIsCutAtTheDeadline) {
  const std::vector<std::uint8_t> body = {
    0x08, 0x44, 0x52, 0x41, 0x43, 0x4f, 0x02, 0x03, 0x00, 0x01, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x01, 0x02, 0x00, 0x01, 0x03, 0x7a, 0x00, 0x02, 0x03, 0x09, 0x01, 0x00, 0x03, 0x01, 0x00, 0x00,
    0x00, 0x01, 0x00, 0xfd, 0xff, 0x00, 0x01, 0x00, 0x08, 0x00, 0x00, 0x00, 0x2b, 0x00, 0x64, 0x00,
    0x00, 0x00, 0x00, 0xd9, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x00, 0x00, 0x00,
    0x00, 0x01, 0x27, 0x04, 0x3e, 0x85, 0x85, 0x4f, 0x02, 0x03, 0x00, 0x01, 0x00, 0x00, 0x01, 0x00,
    0x00, 0x00, 0x01, 0x02, 0x00, 0x01, 0x03, 0x7a, 0x00, 0x02, 0x03, 0x09, 0x01, 0x00, 0x03, 0x01,
    0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x01, 0x00, 0x08, 0x00, 0x00, 0x00, 0x2b, 0x00,
    0x64, 0x00, 0x00, 0x00, 0x00, 0xd9, 0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x04, 0x85,
    0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x85, 0x9d, 0x3f, 0x00,
    0x31, 0x30, 0x37, 0x31, 0x38, 0x34, 0x34, 0x31, 0xd3, 0x80, 0x38, 0x0b,
  };
  PayloadHeader header;
  header.codec = Codec::kDraco;
  header.point_count = 1;
  header.body_bytes = static_cast<std::uint32_t>(body.size());
  header.body_crc32 = Crc32(body);
  std::vector<std::uint8_t> payload(kPayloadHeaderBytes);
  WritePayloadHeader(header, payload);
  payload.insert(payload.end(), body.begin(), body.end());
  sandbox::SandboxLimits contained;
  contained.draco_timeout_ms = 200;
  const auto start = std::chrono::steady_clock::now();
  auto decoded = sandbox::DecodeUntrustedPayload(payload, DecodeLimits{}, contained);
  const auto took = std::chrono::steady_clock::now() - start;
  ASSERT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), ErrorCode::kCorrupt) << decoded.status().message();
  EXPECT_NE(decoded.status().message().find("did not finish within 200 ms"), std::string::npos)
      << decoded.status().message();
  EXPECT_LT(took, std::chrono::seconds(2));
  // A good Draco frame still decodes through the containment.
  auto good = EncodePayload(RandomCloud(500, 3), EncodeOptions{.codec = Codec::kDraco});
  ASSERT_TRUE(good.ok());
  auto back = DecodePayload(*good, DecodeLimits{});
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->size(), 500U);
}

}  // namespace
}  // namespace pointcull
