#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <random>
#include <tuple>

#include "decode/decode_sandbox.h"
#include "pointcull/codec.h"
#include "pointcull/frame_filter.h"
#include "pointcull/payload_header.h"

namespace pointcull {
namespace {

PointCloud Surface(std::size_t n, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.5F, 0.5F);
  std::uniform_int_distribution<int> c(0, 255);
  PointCloud cloud;
  for (std::size_t i = 0; i < n; ++i) {
    const float x = u(rng), y = u(rng);
    cloud.points.push_back(PointXYZRGB{x, y, 1.5F + 0.2F * x * y, static_cast<std::uint8_t>(c(rng)),
                                       static_cast<std::uint8_t>(c(rng)),
                                       static_cast<std::uint8_t>(c(rng)), 255});
  }
  return cloud;
}

// Rewrites the body size and checksum of a payload without re-validating it (for truncations).
void SetBody(std::vector<std::uint8_t>& payload, PayloadHeader header) {
  header.body_bytes = static_cast<std::uint32_t>(payload.size() - kPayloadHeaderBytes);
  header.body_crc32 = Crc32({payload.data() + kPayloadHeaderBytes, header.body_bytes});
  WritePayloadHeader(header, payload);
}

void Reseal(std::vector<std::uint8_t>& payload) {
  auto header = ParsePayloadHeader(payload, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  header->body_crc32 = Crc32({payload.data() + kPayloadHeaderBytes, header->body_bytes});
  WritePayloadHeader(*header, payload);
}

using Key = std::tuple<long, long, long>;
Key VoxelOf(const PointXYZRGB& p, double voxel) {
  return {std::lround(std::floor(p.x / voxel)), std::lround(std::floor(p.y / voxel)),
          std::lround(std::floor(p.z / voxel))};
}

TEST(VoxelCodecTest, RoundTripKeepsEveryPointInItsVoxelWithinTheOffsetStep) {
  // One point per voxel, as the filter produces.
  FilterOptions no_filtering;
  no_filtering.outlier_enabled = false;
  no_filtering.plane_enabled = false;
  FrameFilter filter(no_filtering);
  FilteredFrame filtered;
  filter.Apply(Surface(50000, 1), filtered);
  const PointCloud& cloud = filtered.cloud;
  EncodeOptions options;  // voxel codec, 1 cm, 1 offset bit, 4 colour bits
  auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  EXPECT_LT(payload->size() * 8.0 / cloud.size(), 16.0) << "bits per point";
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  ASSERT_EQ(decoded->size(), cloud.size());

  // Pair each point with the closest decoded point in its voxel or a neighbour (a centroid that
  // float rounding put on a voxel boundary may be coded in the neighbouring voxel).
  std::multimap<Key, PointXYZRGB> by_voxel;
  for (const PointXYZRGB& p : decoded->points) by_voxel.emplace(VoxelOf(p, 0.01), p);
  for (const PointXYZRGB& p : cloud.points) {
    const auto [vx, vy, vz] = VoxelOf(p, 0.01);
    const PointXYZRGB* best = nullptr;
    float best_d = 1;
    for (long dx = -1; dx <= 1; ++dx) {
      for (long dy = -1; dy <= 1; ++dy) {
        for (long dz = -1; dz <= 1; ++dz) {
          auto range = by_voxel.equal_range(Key{vx + dx, vy + dy, vz + dz});
          for (auto it = range.first; it != range.second; ++it) {
            const PointXYZRGB& q = it->second;
            const float d = std::max({std::abs(p.x - q.x), std::abs(p.y - q.y), std::abs(p.z - q.z)});
            if (d < best_d) best_d = d, best = &q;
          }
        }
      }
    }
    ASSERT_NE(best, nullptr);
    const PointXYZRGB& q = *best;
    EXPECT_LE(std::abs(p.x - q.x), 0.0025F + 1e-5F);
    EXPECT_LE(std::abs(p.y - q.y), 0.0025F + 1e-5F);
    EXPECT_LE(std::abs(p.z - q.z), 0.0025F + 1e-5F);
    EXPECT_LE(std::abs(p.r - q.r), 8);
    EXPECT_LE(std::abs(p.g - q.g), 8);
    EXPECT_LE(std::abs(p.b - q.b), 8);
  }
}

// Found writing docs/wire-format.md: a cloud spanning exactly 2^depth - 1 voxels whose farthest
// point lies a rounding step below a voxel boundary put that point in cell 2^depth, which wrapped
// into the Morton code of another place: it decoded without an error, 27 m away.
TEST(VoxelCodecTest, APointARoundingStepBelowABoundaryAtTheGridsEdgeStaysWhereItIs) {
  const float xmax = 0.3499999940395355F;
  const double voxel = static_cast<double>(xmax) / 13;
  const double lo = 13 - (1 << 10);  // a 1023-voxel span: depth 10 exactly full
  const auto xmin = static_cast<float>((lo + 0.5) * voxel);
  PointCloud cloud;
  cloud.points = {PointXYZRGB{xmin, 0, 0, 10, 20, 30, 255}, PointXYZRGB{xmax, 0, 0, 200, 100, 50, 255}};
  EncodeOptions options{.codec = Codec::kVoxel};
  options.voxel_size_m = voxel;
  options.voxel_offset_bits = 0;
  options.voxel_color_bits = 8;
  auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  ASSERT_EQ(decoded->size(), 2U);
  for (const PointXYZRGB& q : decoded->points) {
    const PointXYZRGB& p = q.r == 10 ? cloud.points[0] : cloud.points[1];
    EXPECT_NEAR(q.x, p.x, 1.01 * voxel) << "colour " << int{q.r};
  }
}

TEST(VoxelCodecTest, SeveralPointsInOneVoxelAreAllKept) {
  PointCloud cloud;
  for (int i = 0; i < 10; ++i) cloud.points.push_back(PointXYZRGB{0.001F * i, 0.002F, 1.0F});
  cloud.points.push_back(PointXYZRGB{-3.0F, 2.0F, 0.5F});  // a far corner: deep octree
  auto payload = EncodePayload(cloud, EncodeOptions{});
  ASSERT_TRUE(payload.ok());
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->size(), 11U);
}

TEST(VoxelCodecTest, MoreOffsetAndColourBitsMeanSmallerErrors) {
  PointCloud cloud = Surface(3000, 2);
  EncodeOptions fine;
  fine.voxel_offset_bits = 4;
  fine.voxel_color_bits = 8;
  auto decoded = DecodePayload(*EncodePayload(cloud, fine), DecodeLimits{});
  ASSERT_TRUE(decoded.ok());
  // Sorted by position both clouds pair up (offsets stay within the same voxel).
  auto order = [](std::vector<PointXYZRGB> v) {
    std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) {
      return std::tie(a.x, a.y, a.z) < std::tie(b.x, b.y, b.z);
    });
    return v;
  };
  (void)order;
  double worst = 0;
  for (const PointXYZRGB& q : decoded->points) {
    double best = 1;
    for (const PointXYZRGB& p : cloud.points) {
      best = std::min(best, static_cast<double>(std::max(
                                {std::abs(p.x - q.x), std::abs(p.y - q.y), std::abs(p.z - q.z)})));
    }
    worst = std::max(worst, best);
  }
  EXPECT_LE(worst, 0.01 / 32 + 1e-5);
}

TEST(VoxelCodecTest, OptionsAreValidated) {
  EncodeOptions o;
  o.voxel_offset_bits = 5;
  EXPECT_EQ(EncodePayload(Surface(10, 3), o).status().code(), ErrorCode::kInvalidArgument);
  o = EncodeOptions{};
  o.voxel_size_m = 0;
  EXPECT_EQ(EncodePayload(Surface(10, 3), o).status().code(), ErrorCode::kInvalidArgument);
  PointCloud far;
  far.points = {PointXYZRGB{0, 0, 1}, PointXYZRGB{30000.0F, 0, 1}};
  EXPECT_EQ(EncodePayload(far, EncodeOptions{}).status().code(), ErrorCode::kInvalidArgument);
}

TEST(VoxelCodecTest, HostileBodiesBehindAValidChecksumAreErrorsNotCrashes) {
  auto good = EncodePayload(Surface(2000, 4), EncodeOptions{});
  ASSERT_TRUE(good.ok());
  std::mt19937 rng(7);
  int rejected = 0;
  for (int trial = 0; trial < 300; ++trial) {
    std::vector<std::uint8_t> p = *good;
    const int flips = 1 + trial % 8;
    for (int f = 0; f < flips; ++f) {
      const std::size_t at = kPayloadHeaderBytes + rng() % (p.size() - kPayloadHeaderBytes);
      p[at] ^= static_cast<std::uint8_t>(1U << (rng() % 8));
    }
    Reseal(p);
    auto decoded = DecodePayload(p, DecodeLimits{});
    if (!decoded.ok()) {
      ++rejected;
      continue;
    }
    // A flip that still decodes must still honour the declared point count and finiteness.
    EXPECT_EQ(decoded->size(), 2000U);
    for (const auto& q : decoded->points) ASSERT_TRUE(q.IsFinite());
  }
  EXPECT_GT(rejected, 0);
}

TEST(VoxelCodecTest, RandomBytesAfterValidParametersAreErrorsNotCrashes) {
  // Keeps the 20 parameter bytes of a real body (so the decoder gets past them) and replaces the
  // tables, extra-point list and streams with noise of every length up to the real one.
  auto good = EncodePayload(Surface(800, 9), EncodeOptions{});
  ASSERT_TRUE(good.ok());
  const auto header = ParsePayloadHeader(*good, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  std::mt19937 rng(11);
  int decoded_cleanly = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> p(good->begin(), good->begin() + kPayloadHeaderBytes + 20);
    const std::size_t noise = rng() % (good->size() - p.size() + 1);
    for (std::size_t i = 0; i < noise; ++i) p.push_back(static_cast<std::uint8_t>(rng()));
    if (trial % 2 == 0 && noise > 0) p[kPayloadHeaderBytes + 20] = 1 + rng() % 2;  // a valid table kind
    SetBody(p, *header);
    auto decoded = DecodePayload(p, DecodeLimits{});
    if (decoded.ok()) {
      ++decoded_cleanly;
      EXPECT_EQ(decoded->size(), 800U);
    }
  }
  EXPECT_LT(decoded_cleanly, 20);
}

TEST(VoxelCodecTest, EveryTruncationIsRejected) {
  auto good = EncodePayload(Surface(500, 5), EncodeOptions{});
  ASSERT_TRUE(good.ok());
  const auto header = ParsePayloadHeader(*good, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  for (std::size_t keep = kPayloadHeaderBytes; keep < good->size(); ++keep) {
    std::vector<std::uint8_t> p(good->begin(), good->begin() + static_cast<std::ptrdiff_t>(keep));
    SetBody(p, *header);
    EXPECT_FALSE(DecodePayload(p, DecodeLimits{}).ok()) << keep;
  }
}

// PCL's low-resolution profile keeps one point per occupied voxel: the payload header declares
// those (it declared the input's count, and the SDK's own decoder refused the payload).
TEST(PclOctreeCodecTest, TheLowResolutionProfileDeclaresThePointsItKeeps) {
  PointCloud cloud;
  for (int i = 0; i < 30; ++i) cloud.points.push_back(PointXYZRGB{0.001F * i, 0.0F, 1.0F, 10, 20, 30, 255});
  EncodeOptions options{.codec = Codec::kPclOctree};
  options.pcl_octree_profile = PclOctreeProfile::kLowRes;
  auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  const auto header = ParsePayloadHeader(*payload, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  EXPECT_LT(header->point_count, 30U);
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->size(), header->point_count);
}

TEST(PclOctreeCodecTest, RoundTripsThroughTheIsolatedDecoder) {
  PointCloud cloud = Surface(3000, 6);
  EncodeOptions options{.codec = Codec::kPclOctree};
  auto payload = EncodePayload(cloud, options);
  ASSERT_TRUE(payload.ok()) << payload.status().ToString();
  auto decoded = DecodePayload(*payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->size(), cloud.size());
}

TEST(PclOctreeCodecTest, ACraftedStreamThatWouldHangOrCrashPclIsContained) {
  auto good = EncodePayload(Surface(3000, 7), EncodeOptions{.codec = Codec::kPclOctree});
  ASSERT_TRUE(good.ok());
  // As the server decodes it: PCL runs in a helper.
  sandbox::SandboxLimits limits;
  limits.pcl_octree_timeout_ms = 500;
  auto decode = [&](const std::vector<std::uint8_t>& p) {
    return sandbox::DecodeUntrustedPayload(p, DecodeLimits{}, limits);
  };
  // Cut after the frame identifier: PCL's own reader would spin at EOF forever; ours throws there.
  std::vector<std::uint8_t> cut(good->begin(), good->begin() + kPayloadHeaderBytes + 400);
  auto header = ParsePayloadHeader(*good, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  SetBody(cut, *header);
  const auto start = std::chrono::steady_clock::now();
  auto decoded = decode(cut);
  EXPECT_FALSE(decoded.ok());
  EXPECT_EQ(decoded.status().code(), ErrorCode::kTruncated) << decoded.status().ToString();
  EXPECT_NE(decoded.status().message().find("ends inside its frame"), std::string::npos) << decoded.status().ToString();
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(5));

  // Garbage after the identifier: huge vector sizes and zero frequencies.
  std::vector<std::uint8_t> junk = *good;
  std::mt19937 rng(8);
  for (std::size_t i = kPayloadHeaderBytes + 20; i < junk.size(); ++i) {
    junk[i] = static_cast<std::uint8_t>(rng());
  }
  Reseal(junk);
  EXPECT_FALSE(decode(junk).ok());

  std::vector<std::uint8_t> no_identifier = *good;
  no_identifier[kPayloadHeaderBytes] = 'X';
  Reseal(no_identifier);
  EXPECT_EQ(decode(no_identifier).status().code(), ErrorCode::kCorrupt);
}

// What PCL would trust in its frame header is checked before a helper sees the frame: each damage
// gets its own error, and the frame never reaches PCL.
TEST(PclOctreeCodecTest, ItsFrameHeaderIsCheckedBeforePclSeesIt) {
  auto good = EncodePayload(Surface(3000, 7), EncodeOptions{.codec = Codec::kPclOctree});
  ASSERT_TRUE(good.ok());
  ASSERT_TRUE(DecodePayload(*good, DecodeLimits{}).ok());
  const std::size_t at = kPayloadHeaderBytes + 20;  // past "<PCL-OCT-COMPRESSED>"
  struct Damage {
    const char* what;
    std::size_t offset;
    std::vector<std::uint8_t> bytes;
    ErrorCode code;
    const char* message;
  };
  auto f64 = [](double v) {
    std::vector<std::uint8_t> b(8);
    std::memcpy(b.data(), &v, 8);
    return b;
  };
  auto u64 = [](std::uint64_t v) {
    std::vector<std::uint8_t> b(8);
    std::memcpy(b.data(), &v, 8);
    return b;
  };
  const Damage damages[] = {
      {"P-frame", at + 4, {0}, ErrorCode::kCorrupt, "not an I-frame"},
      {"point count", at + 7, u64(1ull << 40), ErrorCode::kPointCountMismatch, "declares 1099511627776 points"},
      {"NaN resolution", at + 15, f64(std::nan("")), ErrorCode::kCorrupt, "invalid resolution"},
      {"zero resolution", at + 15, f64(0.0), ErrorCode::kCorrupt, "invalid resolution"},
      {"colour bits", at + 23, {0}, ErrorCode::kCorrupt, "invalid coder flags"},
      {"inverted box", at + 32, f64(1e9), ErrorCode::kCorrupt, "invalid bounding box"},
      {"infinite box", at + 56, f64(INFINITY), ErrorCode::kCorrupt, "invalid bounding box"},
      {"octree bytes", at + 80, u64(1ull << 33), ErrorCode::kCorrupt, "octree bytes for 3000 points"},
  };
  for (const Damage& d : damages) {
    std::vector<std::uint8_t> bad = *good;
    std::copy(d.bytes.begin(), d.bytes.end(), bad.begin() + static_cast<std::ptrdiff_t>(d.offset));
    Reseal(bad);
    auto decoded = DecodePayload(bad, DecodeLimits{});
    ASSERT_FALSE(decoded.ok()) << d.what;
    EXPECT_EQ(decoded.status().code(), d.code) << d.what << ": " << decoded.status().ToString();
    EXPECT_NE(decoded.status().message().find(d.message), std::string::npos) << d.what << ": " << decoded.status().ToString();
  }
  std::vector<std::uint8_t> short_header(good->begin(), good->begin() + static_cast<std::ptrdiff_t>(at + 50));
  auto header = ParsePayloadHeader(*good, DecodeLimits{});
  ASSERT_TRUE(header.ok());
  SetBody(short_header, *header);
  DecodeLimits no_ratio;
  no_ratio.max_expansion_ratio = 1u << 20;  // so the cut reaches the codec instead of the bomb check
  auto cut = DecodePayload(short_header, no_ratio);
  EXPECT_EQ(cut.status().code(), ErrorCode::kTruncated) << cut.status().ToString();
}

}  // namespace
}  // namespace pointcull
