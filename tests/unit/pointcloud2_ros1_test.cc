// The PointCloud2 adapter on Debian's real ROS 1 message type (libsensor-msgs-dev). ROS 1's
// generated messages need C++17 (std::allocator<void>::rebind is gone in C++20): this file is
// compiled as C++17, as a ROS 1 node would include the adapter.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstring>

#include "pointcull/pointcloud2_adapter.h"

#ifdef POINTCULL_HAVE_ROS1_MSGS
#include <sensor_msgs/PointCloud2.h>
#endif

namespace pointcull {
namespace {

#ifdef POINTCULL_HAVE_ROS1_MSGS
TEST(PointCloud2Ros1Test, DebiansRos1MessageType) {
  // A 4 x 3 organized frame in PCL's layout (x y z, padding, rgb float at 16, 32 bytes a point),
  // one NaN pixel, as pcl_conversions and the openni2/realsense ROS 1 drivers publish it.
  sensor_msgs::PointCloud2 msg;
  msg.header.stamp.sec = 1'700'000'000;
  msg.header.stamp.nsec = 5;
  msg.header.frame_id = "xtion_rgb_optical_frame";
  msg.height = 3;
  msg.width = 4;
  const char* names[] = {"x", "y", "z", "rgb"};
  const std::uint32_t offsets[] = {0, 4, 8, 16};
  for (int k = 0; k < 4; ++k) {
    sensor_msgs::PointField field;
    field.name = names[k];
    field.offset = offsets[k];
    field.datatype = sensor_msgs::PointField::FLOAT32;
    field.count = 1;
    msg.fields.push_back(field);
  }
  msg.is_bigendian = false;
  msg.point_step = 32;
  msg.row_step = 32 * 4;
  msg.data.assign(32 * 12, 0);
  for (std::uint32_t i = 0; i < 12; ++i) {
    const float xyz[3] = {0.1F * static_cast<float>(i), -0.05F, 1.0F + 0.01F * static_cast<float>(i)};
    std::memcpy(msg.data.data() + i * 32, xyz, sizeof xyz);
    const std::uint32_t bits = (i << 16) | (2 * i << 8) | (3 * i);
    std::memcpy(msg.data.data() + i * 32 + 16, &bits, 4);
  }
  const float nan = std::nanf("");
  for (int k = 0; k < 3; ++k) std::memcpy(msg.data.data() + 5 * 32 + 4 * k, &nan, 4);
  msg.is_dense = false;

  const Result<PointCloud> cloud = FromPointCloud2(msg);
  ASSERT_TRUE(cloud.ok()) << cloud.status().ToString();
  ASSERT_EQ(cloud->size(), 12U);
  EXPECT_TRUE(cloud->IsOrganized());
  EXPECT_EQ(cloud->width, 4U);
  EXPECT_EQ(cloud->height, 3U);
  EXPECT_FALSE(cloud->points[5].IsFinite()) << "the NaN pixel stays in place";
  EXPECT_FLOAT_EQ(cloud->points[7].x, 0.7F);
  EXPECT_FLOAT_EQ(cloud->points[7].z, 1.07F);
  EXPECT_EQ(cloud->points[7].r, 7);
  EXPECT_EQ(cloud->points[7].g, 14);
  EXPECT_EQ(cloud->points[7].b, 21);
  const FrameStamp stamp = StampOf(msg);
  EXPECT_EQ(stamp.frame_id, "xtion_rgb_optical_frame");
  EXPECT_EQ(std::chrono::duration_cast<std::chrono::nanoseconds>(stamp.capture_time.time_since_epoch()).count(),
            1'700'000'000'000'000'005LL);
  EXPECT_EQ(static_cast<int>(sensor_msgs::PointField::FLOAT64), static_cast<int>(PointFieldType::kFloat64))
      << "the adapter's datatype numbers are ROS's";
}
#else
TEST(PointCloud2Ros1Test, DebiansRos1MessageType) {
  GTEST_SKIP() << "SKIPPED: sensor_msgs/PointCloud2.h (Debian's libsensor-msgs-dev) was not found at configure time";
}
#endif

}  // namespace
}  // namespace pointcull
