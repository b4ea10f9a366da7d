// The wire-format conformance vectors (tests/vectors, described in its README.md and in
// docs/wire-format.md) decode exactly as their .expect files say. The vectors are what outside
// implementations test against, so a change to the SDK's decoders that moves one of them is a
// change to the wire format, not a refactoring.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "pointcull/codec.h"
#include "pointcull/payload_header.h"

#ifndef POINTCULL_VECTORS_DIR
#error "POINTCULL_VECTORS_DIR must name the vectors directory (a string literal)"
#endif

namespace pointcull {
namespace {

namespace fs = std::filesystem;

// As many vectors of each group as make_vectors writes today: a vector that goes missing (or a
// generator run that wrote fewer) fails here rather than passing by testing less.
const std::map<std::string, int> kMinimumPerGroup = {
    {"header", 13}, {"raw", 14}, {"voxel", 24}, {"draco", 21}, {"pcl_octree", 14}};

struct ExpectedPoint {
  float x, y, z;
  int r, g, b;
};

struct Expectation {
  std::string error;  // an ErrorCodeName(), or empty when points are expected
  std::size_t count = 0;
  bool any_order = false;
  bool organized = false;
  std::uint32_t width = 0, height = 0;
  std::vector<ExpectedPoint> points;
};

std::string ReadText(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::vector<std::uint8_t> ReadBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::vector<std::uint8_t>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// strtof of the %.9g text gives back the generator's float exactly; "nan" stands for any NaN.
bool ParseCoordinate(const std::string& text, float& out) {
  if (text == "nan") {
    out = std::numeric_limits<float>::quiet_NaN();
    return true;
  }
  char* end = nullptr;
  out = std::strtof(text.c_str(), &end);
  return end != text.c_str() && *end == '\0';
}

// The format is README.md's: '#' lines are comments; then either "error NAME", or "points N",
// "order significant|any", an optional "organized W H", and N lines "x y z r g b".
::testing::AssertionResult ParseExpectation(const std::string& text, Expectation& e) {
  std::istringstream lines(text);
  std::string line;
  bool have_count = false, have_order = false;
  while (std::getline(lines, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string word;
    words >> word;
    if (word == "error") {
      words >> e.error;
      if (e.error.empty()) return ::testing::AssertionFailure() << "'error' without a name";
    } else if (word == "points") {
      if (!(words >> e.count)) return ::testing::AssertionFailure() << "bad 'points' line: " << line;
      have_count = true;
    } else if (word == "order") {
      words >> word;
      if (word != "significant" && word != "any") return ::testing::AssertionFailure() << "bad 'order': " << line;
      e.any_order = word == "any";
      have_order = true;
    } else if (word == "organized") {
      if (!(words >> e.width >> e.height)) return ::testing::AssertionFailure() << "bad 'organized': " << line;
      e.organized = true;
    } else {
      std::istringstream fields(line);
      std::string xs, ys, zs;
      ExpectedPoint p{};
      if (!(fields >> xs >> ys >> zs >> p.r >> p.g >> p.b) || !ParseCoordinate(xs, p.x) || !ParseCoordinate(ys, p.y) ||
          !ParseCoordinate(zs, p.z)) {
        return ::testing::AssertionFailure() << "bad point line: " << line;
      }
      e.points.push_back(p);
    }
  }
  if (!e.error.empty()) {
    if (have_count || !e.points.empty()) return ::testing::AssertionFailure() << "both an error and points";
    return ::testing::AssertionSuccess();
  }
  if (!have_count || !have_order) return ::testing::AssertionFailure() << "no 'points' or 'order' line";
  if (e.points.size() != e.count) {
    return ::testing::AssertionFailure() << "'points " << e.count << "' but " << e.points.size() << " point lines";
  }
  return ::testing::AssertionSuccess();
}

// Exact equality: the same bits (so -0 is not 0), except that NaN matches any NaN.
bool SameCoordinate(float expected, float actual) {
  if (std::isnan(expected)) return std::isnan(actual);
  std::uint32_t a = 0, b = 0;
  std::memcpy(&a, &expected, 4);
  std::memcpy(&b, &actual, 4);
  return a == b;
}

ExpectedPoint FromDecoded(const PointXYZRGB& p) { return ExpectedPoint{p.x, p.y, p.z, p.r, p.g, p.b}; }

std::string Describe(const ExpectedPoint& p) {
  std::ostringstream s;
  s.precision(9);
  s << p.x << " " << p.y << " " << p.z << " " << p.r << " " << p.g << " " << p.b;
  return s.str();
}

// A total order on bit patterns, for comparing Draco's reordered points as multisets.
auto SortKey(const ExpectedPoint& p) {
  auto bits = [](float v) {
    std::uint32_t u = 0;
    std::memcpy(&u, &v, 4);
    return u;
  };
  return std::make_tuple(bits(p.x), bits(p.y), bits(p.z), p.r, p.g, p.b);
}

std::string GroupOf(const std::string& name) {
  for (const char* group : {"pcl_octree", "header", "raw", "voxel", "draco"}) {
    if (name.rfind(std::string(group) + "_", 0) == 0) return group;
  }
  return "";
}

std::vector<std::string> VectorNames(const fs::path& dir, std::vector<std::string>& problems) {
  std::set<std::string> payloads, expects;
  for (const fs::directory_entry& entry : fs::directory_iterator(dir)) {
    const fs::path& p = entry.path();
    if (p.extension() == ".pcul") payloads.insert(p.stem().string());
    if (p.extension() == ".expect") expects.insert(p.stem().string());
  }
  for (const std::string& n : payloads) {
    if (expects.count(n) == 0) problems.push_back(n + ".pcul has no " + n + ".expect");
  }
  for (const std::string& n : expects) {
    if (payloads.count(n) == 0) problems.push_back(n + ".expect has no " + n + ".pcul");
  }
  return std::vector<std::string>(payloads.begin(), payloads.end());
}

// One vector; ASSERTs end this vector's check only, so one run reports every vector that fails.
// `absent_codec` is set when this build lacks the vector's codec and says so.
void CheckVector(const fs::path& dir, const std::string& name, bool& absent_codec) {
  Expectation want;
  ASSERT_TRUE(ParseExpectation(ReadText(dir / (name + ".expect")), want));
  const std::vector<std::uint8_t> payload = ReadBytes(dir / (name + ".pcul"));
  Result<PointCloud> got = DecodePayload(payload, DecodeLimits{});

  // A lean SDK build (no Draco or PCL) answers their payloads kCodecMismatch; that is its
  // documented behaviour, not a conformance failure, and header-level refusals still apply.
  if (payload.size() >= 6 && (payload[5] == static_cast<std::uint8_t>(Codec::kDraco) ||
                              payload[5] == static_cast<std::uint8_t>(Codec::kPclOctree))) {
    const Codec codec = static_cast<Codec>(payload[5]);
    if (!CodecInThisBuild(codec) && !got.ok() && got.status().code() == ErrorCode::kCodecMismatch) {
      absent_codec = true;
      return;
    }
  }

  if (!want.error.empty()) {
    ASSERT_FALSE(got.ok()) << "decoded " << got->size() << " points, expected error " << want.error;
    EXPECT_EQ(ErrorCodeName(got.status().code()), want.error) << got.status().ToString();
    return;
  }
  ASSERT_TRUE(got.ok()) << got.status().ToString();
  const PointCloud& cloud = *got;
  ASSERT_EQ(cloud.size(), want.count);
  if (want.organized) {
    EXPECT_EQ(cloud.width, want.width);
    EXPECT_EQ(cloud.height, want.height);
  } else {
    EXPECT_EQ(cloud.width, cloud.size());
    EXPECT_EQ(cloud.height, 1U);
  }
  std::vector<ExpectedPoint> actual;
  for (const PointXYZRGB& p : cloud.points) actual.push_back(FromDecoded(p));
  std::vector<ExpectedPoint> expected = want.points;
  if (want.any_order) {
    auto by_key = [](const ExpectedPoint& a, const ExpectedPoint& b) { return SortKey(a) < SortKey(b); };
    std::sort(actual.begin(), actual.end(), by_key);
    std::sort(expected.begin(), expected.end(), by_key);
  }
  int mismatches = 0;
  for (std::size_t i = 0; i < expected.size() && mismatches < 5; ++i) {
    const ExpectedPoint& e = expected[i];
    const ExpectedPoint& a = actual[i];
    const bool same = SameCoordinate(e.x, a.x) && SameCoordinate(e.y, a.y) && SameCoordinate(e.z, a.z) &&
                      e.r == a.r && e.g == a.g && e.b == a.b;
    if (!same) {
      ++mismatches;
      ADD_FAILURE() << (want.any_order ? "sorted point " : "point ") << i << ": expected " << Describe(e)
                    << ", decoded " << Describe(a);
    }
  }
}

TEST(WireVectorsTest, EveryVectorDecodesAsSpecified) {
  const fs::path dir(POINTCULL_VECTORS_DIR);
  ASSERT_TRUE(fs::is_directory(dir)) << dir << " is not a directory";
  std::vector<std::string> problems;
  const std::vector<std::string> names = VectorNames(dir, problems);
  for (const std::string& p : problems) ADD_FAILURE() << p;

  std::map<std::string, int> per_group;
  int absent_codec = 0;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    const std::string group = GroupOf(name);
    EXPECT_FALSE(group.empty()) << "vector name has no known group prefix";
    ++per_group[group];
    bool absent = false;
    CheckVector(dir, name, absent);
    absent_codec += absent ? 1 : 0;
  }

  int total = 0;
  for (const auto& [group, minimum] : kMinimumPerGroup) {
    const auto found = per_group.find(group);
    const int count = found == per_group.end() ? 0 : found->second;
    total += count;
    EXPECT_GE(count, minimum) << "too few " << group << " vectors in " << dir;
  }
  ASSERT_GT(total, 0) << "no vectors in " << dir;
  if (absent_codec > 0) std::printf("[ NOTE     ] %d vectors of codecs absent from this build\n", absent_codec);
}

}  // namespace
}  // namespace pointcull
