#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>

#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/simulation.h"

namespace pointcull::sim {
namespace {

// The box model alone (30 x 25 x 20 cm, tape strip on top) at a known pose, seen from 1.6 m.
Scene BoxAt(float x, float z, float yaw) {
  Scene s;
  s.objects.push_back(SceneObject{1, MakeModel(ObjectClass::kBox), Placement{x, z, yaw}});
  return s;
}

CameraPose Looking(std::array<float, 3> from, std::array<float, 3> at) { return CameraPose{from, at}; }

TEST(SimulatorTest, ABoxOfKnownSizeAppearsWhereItMustWithTheRightExtent) {
  const Scene scene = BoxAt(0.2F, 0.5F, 0.0F);
  const CameraPose pose = Looking({0.2F, 0.6F, -1.1F}, {0.2F, 0.1F, 0.5F});
  const SimFrame frame = Render(scene, pose, SensorModel{}, 1);
  float lo[3] = {1e9F, 1e9F, 1e9F}, hi[3] = {-1e9F, -1e9F, -1e9F};
  int points = 0;
  for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
    const PointXYZRGB& p = frame.cloud.points[i];
    if (frame.object_id[i] != 1 || !p.IsFinite()) continue;
    const auto w = CameraToWorld(pose, {p.x, p.y, p.z});
    for (int k = 0; k < 3; ++k) lo[k] = std::min(lo[k], w[static_cast<std::size_t>(k)]), hi[k] = std::max(hi[k], w[static_cast<std::size_t>(k)]);
    ++points;
  }
  ASSERT_GT(points, 2000);
  // Seen from the front and above: the front face and the top. Depth noise at ~1.7 m is ~4 mm
  // (plus ~9 mm disparity steps along the ray), so allow 2.5 cm.
  const float tol = 0.025F;
  EXPECT_NEAR(lo[0], 0.2F - 0.15F, tol);
  EXPECT_NEAR(hi[0], 0.2F + 0.15F, tol);
  EXPECT_NEAR(hi[1], 0.253F, tol);  // top of the tape
  EXPECT_NEAR(lo[1], 0.0F, 0.04F);  // the bottom edge
  EXPECT_NEAR(lo[2], 0.5F - 0.10F, tol);
  EXPECT_NEAR(hi[2], 0.5F + 0.10F, tol);
}

TEST(SimulatorTest, RotatingTheBoxRotatesItsFootprint) {
  const CameraPose top = Looking({0.0F, 3.0F, -0.01F}, {0.0F, 0.0F, 0.0F});  // from above
  SensorModel sensor;
  sensor.noise = false;
  auto extent_x = [&](float yaw) {
    const SimFrame f = Render(BoxAt(0, 0, yaw), top, sensor, 1);
    float lo = 1e9F, hi = -1e9F;
    for (std::size_t i = 0; i < f.cloud.size(); ++i) {
      if (f.object_id[i] != 1 || !f.cloud.points[i].IsFinite()) continue;
      const auto& p = f.cloud.points[i];
      const float x = CameraToWorld(top, {p.x, p.y, p.z})[0];
      lo = std::min(lo, x), hi = std::max(hi, x);
    }
    return hi - lo;
  };
  EXPECT_NEAR(extent_x(0.0F), 0.30F, 0.01F);
  EXPECT_NEAR(extent_x(static_cast<float>(M_PI / 2)), 0.20F, 0.01F);
}

TEST(SimulatorTest, DepthIsNaNOutsideTheSensorRange) {
  const Capture run = TestRunCapture(ObjectSet::kB);
  const SimFrame frame = RenderCaptureFrame(run, 0, SensorModel{}, 3);
  ASSERT_EQ(frame.cloud.width, 640U);
  ASSERT_EQ(frame.cloud.height, 480U);
  int finite = 0, far_floor_pixels = 0;
  for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
    const PointXYZRGB& p = frame.cloud.points[i];
    if (p.IsFinite()) {
      ++finite;
      EXPECT_GE(p.z, 0.8F);
      EXPECT_LE(p.z, 3.5F);
    } else if (frame.object_id[i] == 0) {
      ++far_floor_pixels;  // floor beyond 3.5 m (or a dropout): no depth, as the driver gives
    }
  }
  EXPECT_GT(finite, 100000);
  EXPECT_GT(far_floor_pixels, 10000);
}

TEST(SimulatorTest, DepthNoiseGrowsWithTheSquareOfRange) {
  SensorModel sensor;
  sensor.disparity_step_px = 0;  // noise alone
  sensor.edge_dropout = 0;
  for (float distance : {1.0F, 2.0F, 3.0F}) {
    // A wall: the box's front face, filling the view's centre, seen head on.
    Scene wall;
    Primitive face;
    face.kind = Primitive::Kind::kBox;
    face.a = {-1.0F, 0.0F, 0.0F};
    face.b = {1.0F, 2.0F, 0.05F};
    face.colour = {100, 100, 100};
    ObjectModel m;
    m.parts = {face};
    m.lo = face.a;
    m.hi = face.b;
    m.centre = {0, 1, 0.025F};
    m.radius = 2;
    wall.objects.push_back(SceneObject{1, m, Placement{}});
    const CameraPose pose = Looking({0, 1.0F, -distance}, {0, 1.0F, 0});
    const SimFrame f = Render(wall, pose, sensor, 7);
    std::vector<double> residual;
    for (int v = 200; v < 280; ++v) {
      for (int u = 280; u < 360; ++u) {
        const PointXYZRGB& p = f.cloud.points[static_cast<std::size_t>(v) * 640 + static_cast<std::size_t>(u)];
        if (p.IsFinite()) residual.push_back(p.z - distance);
      }
    }
    ASSERT_GT(residual.size(), 5000U);
    const double mean = std::accumulate(residual.begin(), residual.end(), 0.0) / residual.size();
    double var = 0;
    for (double r : residual) var += (r - mean) * (r - mean);
    const double sigma = std::sqrt(var / residual.size());
    const double expected = 0.0014 * distance * distance;
    EXPECT_NEAR(sigma, expected, 0.1 * expected) << distance;
    EXPECT_NEAR(mean, 0.0, 3 * expected / std::sqrt(residual.size()) + 1e-4) << distance;
  }
}

TEST(SimulatorTest, DisparityQuantizationPutsDepthsOnDiscreteLevels) {
  const Capture run = TestRunCapture(ObjectSet::kA);
  const SimFrame f = RenderCaptureFrame(run, 0, SensorModel{}, 4);
  const SensorModel s;
  const double fx = 320.0 / std::tan(29.0 * M_PI / 180.0);
  int checked = 0;
  for (const PointXYZRGB& p : f.cloud.points) {
    if (!p.IsFinite()) continue;
    const double disparity = fx * s.baseline_m / p.z;
    const double steps = disparity / s.disparity_step_px;
    ASSERT_NEAR(steps, std::round(steps), 1e-2);
    ++checked;
  }
  EXPECT_GT(checked, 100000);
}

TEST(SimulatorTest, TheSameSeedGivesTheSameFrameAndAnotherSeedDoesNot) {
  const Capture run = TestRunCapture(ObjectSet::kA);
  const SimFrame a = RenderCaptureFrame(run, 5, SensorModel{}, 11);
  const SimFrame b = RenderCaptureFrame(run, 5, SensorModel{}, 11);
  const SimFrame c = RenderCaptureFrame(run, 5, SensorModel{}, 12);
  ASSERT_EQ(a.cloud.size(), b.cloud.size());
  EXPECT_EQ(0, std::memcmp(a.cloud.points.data(), b.cloud.points.data(), a.cloud.size() * sizeof(PointXYZRGB)));
  EXPECT_EQ(a.object_id, b.object_id);
  EXPECT_NE(0, std::memcmp(a.cloud.points.data(), c.cloud.points.data(), a.cloud.size() * sizeof(PointXYZRGB)));
  EXPECT_EQ(a.object_id, c.object_id) << "ground truth does not depend on the noise";
}

TEST(SimulatorTest, SetCOccludesObjectsAndSetsHoldThePapersObjects) {
  const Capture c = TestRunCapture(ObjectSet::kC);
  ASSERT_EQ(c.scene.objects.size(), 6U);
  int frames_with_occlusion = 0;
  for (std::size_t k = 0; k < c.poses.size(); k += 3) {
    const SimFrame f = RenderCaptureFrame(c, k, SensorModel{}, 5);
    bool occluded = false;
    for (const SceneObject& o : c.scene.objects) {
      const double seen = f.visible_pixels[o.id], could = f.unoccluded_pixels[o.id];
      // Sensor dropouts hide a few percent; occlusion hides far more.
      if (could > 200 && seen < 0.6 * could) occluded = true;
    }
    frames_with_occlusion += occluded ? 1 : 0;
  }
  EXPECT_GE(frames_with_occlusion, 8) << "of " << (c.poses.size() + 2) / 3;

  auto classes = [](ObjectSet s) {
    std::vector<ObjectClass> out;
    for (const SceneObject& o : MakeSetScene(s).objects) out.push_back(o.model.cls);
    std::sort(out.begin(), out.end());
    return out;
  };
  EXPECT_EQ(classes(ObjectSet::kA),
            (std::vector{ObjectClass::kBox, ObjectClass::kCoffeeCan, ObjectClass::kShoe}));
  EXPECT_EQ(classes(ObjectSet::kB), (std::vector{ObjectClass::kCoffeeCan, ObjectClass::kWaterHeater,
                                                 ObjectClass::kPaperRoll, ObjectClass::kShuttle}));
}

TEST(SimulatorTest, TrajectoriesHaveTheRequestedFramesPausesAndRevolutions) {
  const Capture run = TestRunCapture(ObjectSet::kA, 2, 31);
  // 62 moving frames plus 2 paused frames after every 12th.
  EXPECT_EQ(run.poses.size(), 62U + 2U * (62 / 12));
  int repeats = 0;
  for (std::size_t k = 1; k < run.poses.size(); ++k) {
    repeats += run.poses[k].position == run.poses[k - 1].position ? 1 : 0;
  }
  EXPECT_EQ(repeats, 2 * (62 / 12));
  const auto training = TrainingCaptures(24);
  ASSERT_EQ(training.size(), 6U);
  for (const Capture& c : training) {
    ASSERT_EQ(c.poses.size(), 24U);
    EXPECT_EQ(c.scene.objects.size(), 1U);
  }
}

}  // namespace
}  // namespace pointcull::sim
