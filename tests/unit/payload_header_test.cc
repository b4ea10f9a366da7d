#include "pointcull/payload_header.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace pointcull {
namespace {

std::vector<std::uint8_t> HeaderWithBody(const PayloadHeader& h, std::size_t body_bytes) {
  std::vector<std::uint8_t> bytes(kPayloadHeaderBytes + body_bytes, 0xAB);
  WritePayloadHeader(h, bytes);
  return bytes;
}

TEST(Crc32Test, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc32({reinterpret_cast<const std::uint8_t*>(check.data()), check.size()}),
            0xCBF43926U);
  EXPECT_EQ(Crc32({}), 0U);
}

TEST(Crc32Test, EightBytesAtATimeAgreesWithTheBitwiseDefinitionAtEveryLength) {
  auto bitwise = [](const std::vector<std::uint8_t>& bytes, std::size_t n) {
    std::uint32_t c = 0xFFFFFFFFU;
    for (std::size_t i = 0; i < n; ++i) {
      c ^= bytes[i];
      for (int k = 0; k < 8; ++k) c = (c & 1U) ? 0xEDB88320U ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xFFFFFFFFU;
  };
  std::vector<std::uint8_t> bytes(300);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 131 + 7);
  for (std::size_t n = 0; n <= bytes.size(); ++n) {
    ASSERT_EQ(Crc32({bytes.data(), n}), bitwise(bytes, n)) << n;
  }
}

TEST(PayloadHeaderTest, RoundTripsEveryField) {
  PayloadHeader h;
  h.codec = Codec::kDraco;
  h.point_count = 4;
  h.body_bytes = 10;
  h.body_crc32 = 0xDEADBEEF;
  h.width = 2;
  h.height = 2;
  auto bytes = HeaderWithBody(h, 10);
  auto parsed = ParsePayloadHeader(bytes, DecodeLimits{});
  ASSERT_TRUE(parsed.ok()) << parsed.status().ToString();
  EXPECT_EQ(parsed->codec, Codec::kDraco);
  EXPECT_EQ(parsed->point_count, 4U);
  EXPECT_EQ(parsed->body_bytes, 10U);
  EXPECT_EQ(parsed->body_crc32, 0xDEADBEEFU);
  EXPECT_EQ(parsed->width, 2U);
  EXPECT_EQ(parsed->height, 2U);
}

struct BadHeaderCase {
  const char* name;
  void (*mutate)(std::vector<std::uint8_t>&);
  ErrorCode expected;
};
// Names the case in test listings instead of dumping its bytes.
void PrintTo(const BadHeaderCase& c, std::ostream* os) { *os << c.name; }


class BadHeaderTest : public ::testing::TestWithParam<BadHeaderCase> {};

TEST_P(BadHeaderTest, IsRefusedWithTheSpecificCode) {
  PayloadHeader h;
  h.codec = Codec::kRaw;
  h.point_count = 2;
  h.body_bytes = 32;
  auto bytes = HeaderWithBody(h, 32);
  GetParam().mutate(bytes);
  auto parsed = ParsePayloadHeader(bytes, DecodeLimits{});
  ASSERT_FALSE(parsed.ok());
  EXPECT_EQ(parsed.status().code(), GetParam().expected) << parsed.status().ToString();
  EXPECT_FALSE(parsed.status().message().empty());
}

// Cuts erase instead of resize: GCC 12 at -O2 with ASan saw resize's (never taken) growth path
// as a memset of 2^64-2 bytes (-Wstringop-overflow, an error in the sanitized CI build).
INSTANTIATE_TEST_SUITE_P(
    Cases, BadHeaderTest,
    ::testing::Values(
        BadHeaderCase{"ShorterThanHeader", [](auto& b) { b.erase(b.begin() + 10, b.end()); }, ErrorCode::kTruncated},
        BadHeaderCase{"BadMagic", [](auto& b) { b[0] = 'X'; }, ErrorCode::kCorrupt},
        BadHeaderCase{"FutureVersion", [](auto& b) { b[4] = 9; }, ErrorCode::kUnsupportedVersion},
        BadHeaderCase{"UnknownCodec", [](auto& b) { b[5] = 77; }, ErrorCode::kCodecMismatch},
        BadHeaderCase{"UnknownFlag", [](auto& b) { b[6] = 2; }, ErrorCode::kUnsupportedVersion},
        BadHeaderCase{"UnknownHighFlag", [](auto& b) { b[7] = 0x80; }, ErrorCode::kUnsupportedVersion},
        // Bit 0 (invalid points) is for organized RAW frames: this one is unorganized.
        BadHeaderCase{"InvalidPointsFlagOnAnUnorganizedFrame", [](auto& b) { b[6] = 1; }, ErrorCode::kCorrupt},
        BadHeaderCase{"BodyCut", [](auto& b) { b.pop_back(); }, ErrorCode::kTruncated},
        BadHeaderCase{"TrailingBytes", [](auto& b) { b.push_back(0); }, ErrorCode::kCorrupt},
        BadHeaderCase{"HugePointCount",
                      [](auto& b) { b[8] = b[9] = b[10] = 0xFF; b[11] = 0x7F; },
                      ErrorCode::kTooManyPoints},
        BadHeaderCase{"ExpansionBomb", [](auto& b) { b[8] = 0x00; b[9] = 0x00; b[10] = 0x08; },
                      ErrorCode::kSizeLimit},
        BadHeaderCase{"OrganisationMismatch", [](auto& b) { b[20] = 3; b[22] = 3; },
                      ErrorCode::kCorrupt}),
    [](const auto& info) { return std::string(info.param.name); });

TEST(PayloadHeaderTest, PayloadOverTheByteLimitIsASizeError) {
  PayloadHeader h;
  h.point_count = 2;
  h.body_bytes = 32;
  auto bytes = HeaderWithBody(h, 32);
  DecodeLimits limits;
  limits.max_payload_bytes = 40;
  EXPECT_EQ(ParsePayloadHeader(bytes, limits).status().code(), ErrorCode::kSizeLimit);
}

}  // namespace
}  // namespace pointcull
