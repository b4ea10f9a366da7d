// sensor_msgs/PointCloud2 in: a ROS 2-shaped message (ROS 1 in pointcloud2_ros1_test.cc), and buffers in
// the layouts depth drivers publish (PCL's 32-byte points with padding, a packed 20-byte layout
// with an intensity field), organized with NaN pixels, VGA and 720p; and what it must refuse.
#include "pointcull/pointcloud2_adapter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "pointcull/culler.h"
#include "pointcull/pcd_io.h"
#include "support/test_data.h"


namespace pointcull {
namespace {

// A PointCloud2 of our own, shaped as ROS 2's (header.stamp.nanosec).
struct Field {
  std::string name;
  std::uint32_t offset = 0;
  std::uint8_t datatype = 0;
  std::uint32_t count = 1;
};
struct Ros2Like {
  struct {
    struct {
      std::int32_t sec = 0;
      std::uint32_t nanosec = 0;
    } stamp;
    std::string frame_id;
  } header;
  std::uint32_t height = 1, width = 0;
  std::vector<Field> fields;
  bool is_bigendian = false;
  std::uint32_t point_step = 0, row_step = 0;
  std::vector<std::uint8_t> data;
  bool is_dense = false;
};

constexpr std::uint8_t kU8 = 2, kI16 = 3, kU32 = 6, kF32 = 7, kF64 = 8;

template <typename T>
void Put(std::vector<std::uint8_t>& data, std::size_t at, T value) {
  std::memcpy(data.data() + at, &value, sizeof value);
}

std::uint32_t Packed(const PointXYZRGB& p) {
  return (std::uint32_t{p.r} << 16) | (std::uint32_t{p.g} << 8) | p.b;
}

// `cloud` in PCL's PointXYZRGB layout (x y z, 4 bytes padding, rgb as a float, 12 bytes padding).
Ros2Like PclLayout(const PointCloud& cloud) {
  Ros2Like m;
  m.width = cloud.IsOrganized() ? cloud.width : static_cast<std::uint32_t>(cloud.size());
  m.height = cloud.IsOrganized() ? cloud.height : 1;
  m.fields = {{"x", 0, kF32}, {"y", 4, kF32}, {"z", 8, kF32}, {"rgb", 16, kF32}};
  m.point_step = 32;
  m.row_step = m.point_step * m.width;
  m.data.assign(static_cast<std::size_t>(m.row_step) * m.height, 0xAB);  // padding is junk
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const PointXYZRGB& p = cloud.points[i];
    Put(m.data, i * 32 + 0, p.x);
    Put(m.data, i * 32 + 4, p.y);
    Put(m.data, i * 32 + 8, p.z);
    float rgb;
    const std::uint32_t bits = Packed(p);
    std::memcpy(&rgb, &bits, 4);
    Put(m.data, i * 32 + 16, rgb);
  }
  return m;
}

// A synthetic organized frame: a tilted plane with every seventh pixel invalid.
PointCloud OrganizedFrame(std::uint32_t width, std::uint32_t height) {
  PointCloud c;
  c.width = width;
  c.height = height;
  c.points.resize(static_cast<std::size_t>(width) * height);
  for (std::uint32_t v = 0; v < height; ++v) {
    for (std::uint32_t u = 0; u < width; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * width + u;
      const float z = 1.0F + 0.001F * static_cast<float>(v);
      c.points[i] = PointXYZRGB{(static_cast<float>(u) - width / 2.0F) * z / 525.0F,
                                (static_cast<float>(v) - height / 2.0F) * z / 525.0F, z,
                                static_cast<std::uint8_t>(u), static_cast<std::uint8_t>(v),
                                static_cast<std::uint8_t>(u + v), 255};
      if (i % 7 == 3) c.points[i].x = c.points[i].y = c.points[i].z = std::nanf("");
    }
  }
  return c;
}

void ExpectSameCloud(const PointCloud& got, const PointCloud& want) {
  ASSERT_EQ(got.size(), want.size());
  EXPECT_EQ(got.width, want.width);
  EXPECT_EQ(got.height, want.height);
  for (std::size_t i = 0; i < want.size(); ++i) {
    const PointXYZRGB &a = got.points[i], &b = want.points[i];
    ASSERT_EQ(a.IsFinite(), b.IsFinite()) << "point " << i;
    if (b.IsFinite()) {
      ASSERT_EQ(a.x, b.x) << i;
      ASSERT_EQ(a.y, b.y) << i;
      ASSERT_EQ(a.z, b.z) << i;
    }
    ASSERT_EQ(a.r, b.r) << i;
    ASSERT_EQ(a.g, b.g) << i;
    ASSERT_EQ(a.b, b.b) << i;
  }
}

TEST(PointCloud2AdapterTest, PclLayoutVgaFrameWithNanPixelsStaysOrganized) {
  const PointCloud frame = OrganizedFrame(640, 480);
  const auto cloud = FromPointCloud2(PclLayout(frame));
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ExpectSameCloud(*cloud, frame);
  EXPECT_TRUE(cloud->IsOrganized());
}

TEST(PointCloud2AdapterTest, PackedLayoutWithIntensityAndUint32Colour720p) {
  // x y z float, rgba as UINT32, then an intensity float: 20 bytes a point, rows padded to 64 bytes.
  const PointCloud frame = OrganizedFrame(1280, 720);
  Ros2Like m;
  m.width = 1280;
  m.height = 720;
  m.fields = {{"x", 0, kF32}, {"y", 4, kF32}, {"z", 8, kF32}, {"rgba", 12, kU32}, {"intensity", 16, kF32}};
  m.point_step = 20;
  m.row_step = 1280 * 20 + 64;
  m.data.assign(static_cast<std::size_t>(m.row_step) * 720, 0);
  for (std::uint32_t v = 0; v < 720; ++v) {
    for (std::uint32_t u = 0; u < 1280; ++u) {
      const PointXYZRGB& p = frame.points[static_cast<std::size_t>(v) * 1280 + u];
      const std::size_t at = static_cast<std::size_t>(v) * m.row_step + static_cast<std::size_t>(u) * 20;
      Put(m.data, at, p.x);
      Put(m.data, at + 4, p.y);
      Put(m.data, at + 8, p.z);
      Put(m.data, at + 12, (std::uint32_t{200} << 24) | Packed(p));
      Put(m.data, at + 16, 1234.5F);
    }
  }
  PointCloud cloud;
  ASSERT_TRUE(FromPointCloud2(m, cloud).ok());
  ExpectSameCloud(cloud, frame);
  EXPECT_EQ(cloud.points[1].a, 200) << "rgba's alpha is kept";
}

TEST(PointCloud2AdapterTest, DoubleCoordinatesSeparateChannelsAndNoColour) {
  Ros2Like m;
  m.width = 2;
  m.fields = {{"x", 0, kF64}, {"y", 8, kF64}, {"z", 16, kF64}, {"r", 24, kU8}, {"g", 25, kU8}, {"b", 26, kU8}};
  m.point_step = 28;
  m.row_step = 56;
  m.data.assign(56, 0);
  for (int i = 0; i < 2; ++i) {
    Put(m.data, static_cast<std::size_t>(i) * 28, 0.5 + i);
    Put(m.data, static_cast<std::size_t>(i) * 28 + 8, -0.25);
    Put(m.data, static_cast<std::size_t>(i) * 28 + 16, 2.0);
    m.data[static_cast<std::size_t>(i) * 28 + 24] = 10;
    m.data[static_cast<std::size_t>(i) * 28 + 25] = 20;
    m.data[static_cast<std::size_t>(i) * 28 + 26] = 30;
  }
  auto cloud = FromPointCloud2(m);
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ASSERT_EQ(cloud->size(), 2U);
  EXPECT_EQ(cloud->height, 1U) << "height 1: unorganized";
  EXPECT_FLOAT_EQ(cloud->points[1].x, 1.5F);
  EXPECT_FLOAT_EQ(cloud->points[1].y, -0.25F);
  EXPECT_EQ(cloud->points[0].g, 20);
  m.fields.resize(3);  // depth only
  cloud = FromPointCloud2(m);
  ASSERT_TRUE(cloud.ok());
  EXPECT_EQ(cloud->points[0].r, 0);
  EXPECT_FLOAT_EQ(cloud->points[0].z, 2.0F);
}

TEST(PointCloud2AdapterTest, WhatItCannotTakeIsRefusedWithTheReason) {
  const Ros2Like good = PclLayout(OrganizedFrame(4, 3));
  const auto refused = [](const Ros2Like& m, const std::string& words) {
    PointCloud cloud;
    cloud.points.resize(5);
    const Status s = FromPointCloud2(m, cloud);
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument) << words;
    EXPECT_NE(s.message().find(words), std::string::npos) << s.message();
    EXPECT_TRUE(cloud.empty()) << "no half-converted cloud on an error";
  };
  Ros2Like m = good;
  m.is_bigendian = true;
  refused(m, "big-endian");
  m = good;
  m.fields.erase(m.fields.begin() + 2);
  refused(m, "no x, y and z");
  m = good;
  m.fields[0].datatype = kI16;
  refused(m, "'x' is INT16");
  m = good;
  m.fields[3].datatype = kU8;
  refused(m, "'rgb' is UINT8");
  m = good;
  m.fields[3].offset = 30;
  refused(m, "does not fit point_step");
  m = good;
  m.row_step = 4 * 32 - 1;
  refused(m, "row_step");
  m = good;
  m.data.pop_back();
  refused(m, "data holds");
  m = good;
  m.fields[0].count = 3;
  refused(m, "count 3");
}

TEST(PointCloud2AdapterTest, StampAndFrameIdOfBothRosVersions) {
  Ros2Like m;
  m.header.stamp.sec = 1'700'000'000;
  m.header.stamp.nanosec = 123'456'789;
  m.header.frame_id = "camera_color_optical_frame";
  const FrameStamp stamp = StampOf(m);
  EXPECT_EQ(stamp.frame_id, "camera_color_optical_frame");
  EXPECT_EQ(std::chrono::duration_cast<std::chrono::nanoseconds>(stamp.capture_time.time_since_epoch()).count(),
            1'700'000'000'123'456'789LL);
}


TEST(PointCloud2AdapterTest, ARealKinectFrameThroughTheCuller) {
  // A real organized VGA frame with its NaN pixels, as a driver would publish it, then culled.
  POINTCULL_NEED_DATA("real/table_scene_mug_stereo_textured.pcd");
  auto frame = LoadPcd(testing::DataPath("real/table_scene_mug_stereo_textured.pcd"));
  ASSERT_TRUE(frame.ok()) << frame.status().ToString();
  ASSERT_TRUE(frame->IsOrganized());
  const auto cloud = FromPointCloud2(PclLayout(*frame));
  ASSERT_TRUE(cloud.ok());
  ExpectSameCloud(*cloud, *frame);
  auto culler = Culler::Create(CullerOptions{});
  ASSERT_TRUE(culler.ok());
  const CullResult result = (*culler)->Process(*cloud, std::chrono::steady_clock::now());
  EXPECT_EQ(result.outcome, CullOutcome::kEncoded) << result.error.ToString();
  EXPECT_GT(result.point_count, 1000U);
}

}  // namespace
}  // namespace pointcull
