#include "pointcull/culler.h"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <thread>

namespace pointcull {
namespace {

using Clock = std::chrono::steady_clock;

// A cluster of points whose spread (and so entropy) grows with `spread`.
PointCloud Blob(float spread, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> n(0.0F, spread);
  PointCloud cloud;
  for (int i = 0; i < 5000; ++i) {
    cloud.points.push_back(PointXYZRGB{n(rng), n(rng), 2.0F + n(rng), 100, 150, 200, 255});
  }
  return cloud;
}

CullerOptions NoPlaneOptions() {
  CullerOptions o;
  o.filter.plane_enabled = false;
  o.policy.initial_threshold = 0.2;
  return o;
}

TEST(CullerTest, SendsEncodesCullsAndAccountsForEveryFrame) {
  auto culler = Culler::Create(NoPlaneOptions());
  ASSERT_TRUE(culler.ok());
  Clock::time_point t{};
  const CullResult first = (*culler)->Process(Blob(0.05F, 1), t);
  ASSERT_EQ(first.outcome, CullOutcome::kEncoded) << first.error.ToString();
  EXPECT_GT(first.entropy, 0.0);
  auto decoded = DecodePayload(first.payload, DecodeLimits{});
  ASSERT_TRUE(decoded.ok()) << decoded.status().ToString();
  EXPECT_EQ(decoded->size(), first.point_count);

  const CullResult same = (*culler)->Process(Blob(0.05F, 2), t);  // same scene, new noise
  EXPECT_EQ(same.outcome, CullOutcome::kCulled);
  EXPECT_NEAR(same.entropy, first.entropy, 0.2);

  const CullResult changed = (*culler)->Process(Blob(0.15F, 3), t);
  ASSERT_EQ(changed.outcome, CullOutcome::kEncoded);
  EXPECT_EQ(changed.culled_frames_since_last, 1U);
  EXPECT_EQ(changed.culled_raw_bytes_since_last, same.raw_bytes);

  const CullerCounters c = (*culler)->counters();
  EXPECT_EQ(c.captured, 3U);
  EXPECT_EQ(c.sent, 2U);
  EXPECT_EQ(c.culled, 1U);
  EXPECT_EQ(c.captured, c.sent + c.culled + c.errors);
  EXPECT_EQ(c.wire_bytes, first.payload.size() + changed.payload.size());
  EXPECT_EQ(c.raw_bytes, first.raw_bytes + same.raw_bytes + changed.raw_bytes);
}

// A box of points on a 1 cm grid, `n` per side, from `corner`.
PointCloud Box(std::array<float, 3> corner, int n) {
  PointCloud cloud;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      for (int k = 0; k < n; ++k) {
        cloud.points.push_back(PointXYZRGB{corner[0] + 0.01F * static_cast<float>(i), corner[1] + 0.01F * static_cast<float>(j),
                                           corner[2] + 0.01F * static_cast<float>(k), 200, 80, 40, 255});
      }
    }
  }
  return cloud;
}

PointCloud Join(PointCloud a, const PointCloud& b) {
  a.points.insert(a.points.end(), b.points.begin(), b.points.end());
  return a;
}

// The entropy test alone would cull a small object coming into view next to a big one (the
// threshold here is far above what it adds); the object guard sends that frame, once.
TEST(CullerTest, AnObjectComingIntoViewIsSentWhateverItsEntropy) {
  CullerOptions o = NoPlaneOptions();
  o.filter.outlier_enabled = false;
  o.policy.initial_threshold = 5.0;  // nats: no entropy change reaches it
  const PointCloud big = Box({0.0F, 0.0F, 1.5F}, 20);
  const PointCloud with_small = Join(big, Box({0.5F, 0.0F, 1.5F}, 6));
  Clock::time_point t{};
  for (const bool guard : {true, false}) {
    o.object_guard.enabled = guard;
    auto culler = Culler::Create(o);
    ASSERT_TRUE(culler.ok());
    const CullResult first = (*culler)->Process(big, t);
    ASSERT_EQ(first.outcome, CullOutcome::kEncoded);
    const CullResult entered = (*culler)->Process(with_small, t);
    const CullResult again = (*culler)->Process(with_small, t);
    if (guard) {
      EXPECT_EQ(first.objects, 1U);
      EXPECT_EQ(entered.objects, 2U);
      ASSERT_EQ(entered.outcome, CullOutcome::kEncoded);
      EXPECT_TRUE(entered.objects_changed);
      EXPECT_EQ(again.outcome, CullOutcome::kCulled) << "the count is what the last sent frame had";
      EXPECT_EQ((*culler)->counters().sent_for_objects, 1U);
    } else {
      EXPECT_EQ(entered.outcome, CullOutcome::kCulled) << "the paper's test alone misses it";
      EXPECT_EQ(again.outcome, CullOutcome::kCulled);
      EXPECT_EQ((*culler)->counters().sent_for_objects, 0U);
    }
  }
}

// Past max_voxels (a room, not a workspace) the guard does not count and the entropy test decides.
TEST(CullerTest, TheObjectGuardLeavesFramesOverItsVoxelLimitToTheEntropyTest) {
  CullerOptions o = NoPlaneOptions();
  o.filter.outlier_enabled = false;
  o.policy.initial_threshold = 5.0;
  const PointCloud big = Box({0.0F, 0.0F, 1.5F}, 20);
  const PointCloud both = Join(big, Box({0.5F, 0.0F, 1.5F}, 6));
  Clock::time_point t{};
  auto probe = Culler::Create(o);
  ASSERT_TRUE(probe.ok());
  const std::uint32_t big_voxels = (*probe)->Process(big, t).filter.kept_voxels;
  const std::uint32_t both_voxels = (*probe)->Process(both, t).filter.kept_voxels;
  ASSERT_GT(both_voxels, big_voxels);
  o.object_guard.max_voxels = both_voxels - 1;  // the big box alone is counted, both are not
  auto culler = Culler::Create(o);
  ASSERT_TRUE(culler.ok());
  const CullResult first = (*culler)->Process(big, t);
  ASSERT_EQ(first.outcome, CullOutcome::kEncoded);
  EXPECT_EQ(first.objects, 1U);
  const CullResult entered = (*culler)->Process(both, t);
  EXPECT_EQ(entered.objects, 0U) << "not counted";
  EXPECT_EQ(entered.outcome, CullOutcome::kCulled);
}

TEST(CullerTest, AFrameWithNothingLeftIsCulledWithoutTouchingThePolicy) {
  auto culler = Culler::Create(NoPlaneOptions());
  ASSERT_TRUE(culler.ok());
  PointCloud far;
  for (int i = 0; i < 100; ++i) far.points.push_back(PointXYZRGB{0, 0, 10.0F});
  const CullResult r = (*culler)->Process(far, Clock::time_point{});
  EXPECT_EQ(r.outcome, CullOutcome::kCulled);
  EXPECT_TRUE(r.empty);
  // The next real frame is still the first the policy sees: it is sent.
  EXPECT_EQ((*culler)->Process(Blob(0.05F, 4), Clock::time_point{}).outcome, CullOutcome::kEncoded);
}

TEST(CullerTest, ThresholdUpdateFromAnotherThreadAppliesToTheNextFrame) {
  auto culler = Culler::Create(NoPlaneOptions());
  ASSERT_TRUE(culler.ok());
  Clock::time_point t{};
  ASSERT_EQ((*culler)->Process(Blob(0.05F, 5), t).outcome, CullOutcome::kEncoded);
  std::thread server([&] { ASSERT_TRUE((*culler)->SetThreshold(0.0).ok()); });
  server.join();
  const CullResult r = (*culler)->Process(Blob(0.05F, 6), t);
  EXPECT_DOUBLE_EQ(r.threshold, 0.0);
  EXPECT_EQ(r.outcome, CullOutcome::kEncoded);
}

TEST(CullerTest, InvalidOptionsAreRefusedAndEncoderErrorsAreReported) {
  CullerOptions bad = NoPlaneOptions();
  bad.filter.voxel_size_m = -1;
  EXPECT_EQ(Culler::Create(bad).status().code(), ErrorCode::kInvalidArgument);
  CullerOptions no_link = NoPlaneOptions();
  no_link.object_guard.link_m = 0;
  EXPECT_EQ(Culler::Create(no_link).status().code(), ErrorCode::kInvalidArgument);

  CullerOptions broken_codec = NoPlaneOptions();
  broken_codec.encode.voxel_color_bits = 0;
  auto culler = Culler::Create(broken_codec);
  ASSERT_TRUE(culler.ok());
  const CullResult r = (*culler)->Process(Blob(0.05F, 7), Clock::time_point{});
  EXPECT_EQ(r.outcome, CullOutcome::kError);
  EXPECT_EQ(r.error.code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ((*culler)->counters().errors, 1U);
}

}  // namespace
}  // namespace pointcull
