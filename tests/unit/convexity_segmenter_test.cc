// The server's segmentation on small scenes whose right answer is known, seen as a sensor sees
// them: the simulator's ray-cast Xtion (noise, quantisation, dropouts) for boxes and cylinders,
// a ray-cast bowl for the hollow shape the simulator cannot model; then the SDK's filter (floor
// removed, 1 cm voxels) and the pipeline's Describe, as a session runs it.
#include "core/convexity_segmenter.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "pointcull/frame_filter.h"
#include "core/frame_pipeline.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace pointcull::service {
namespace {

// Above and in front of the scene, looking down at it as a robot at a table does.
const sim::CameraPose kPose{{0.0F, 0.9F, -1.0F}, {0.0F, 0.08F, 0.0F}};

sim::Primitive Box(std::array<float, 3> lo, std::array<float, 3> hi, sim::Rgb colour) {
  sim::Primitive p;
  p.kind = sim::Primitive::Kind::kBox;
  p.a = lo;
  p.b = hi;
  p.colour = colour;
  return p;
}

sim::Primitive Cylinder(float x, float z, float radius, float height, sim::Rgb colour) {
  sim::Primitive p;
  p.kind = sim::Primitive::Kind::kCylinderY;
  p.a = {x, 0, z};
  p.b = {radius, 0, height};
  p.colour = colour;
  return p;
}

sim::Scene SceneOf(const std::vector<sim::Primitive>& objects) {
  sim::Scene scene;
  std::uint16_t id = 1;
  for (const sim::Primitive& part : objects) {
    sim::SceneObject o;
    o.id = id++;
    o.model.parts = {part};
    sim::ComputeBounds(o.model);
    scene.objects.push_back(o);
  }
  return scene;
}

struct Segmented {
  std::map<int, double> best_iou;  // per true object
  std::size_t clusters = 0;
};

// Filter + Describe on an organized frame with a true object id per pixel (0 = floor).
Segmented Segment(const PointCloud& frame, const std::vector<std::uint16_t>& truth, const PipelineOptions& options) {
  FrameFilter filter;
  FilteredFrame filtered;
  std::vector<std::uint32_t> to_voxel;
  filter.Apply(frame, filtered, nullptr, &to_voxel);
  EXPECT_TRUE(filtered.stats.plane_found) << "the floor is the support plane";
  PipelineOptions o = options;
  o.remove_leftover_plane = false;  // voxel indices must stay the filter's
  const FramePipeline pipeline(o, nullptr);
  const auto described = pipeline.Describe(filtered.cloud, SupportPlaneOf(filtered.stats));
  std::vector<int> cluster_of_voxel(filtered.cloud.size(), -1);
  for (std::size_t c = 0; c < described.clusters.size(); ++c) {
    for (std::uint32_t v : described.clusters[c].indices) cluster_of_voxel[v] = static_cast<int>(c);
  }
  // IoU over pixels with depth: an object's pixels against a cluster's.
  std::map<int, std::size_t> object_pixels, cluster_pixels;
  std::map<std::pair<int, int>, std::size_t> both;
  for (std::size_t i = 0; i < frame.size(); ++i) {
    if (!frame.points[i].IsFinite()) continue;
    const int object = truth[i] >= 1 && truth[i] != sim::kNoHit ? truth[i] : 0;
    const int cluster = to_voxel[i] != FrameFilter::kDropped ? cluster_of_voxel[to_voxel[i]] : -1;
    if (object > 0) ++object_pixels[object];
    if (cluster >= 0) ++cluster_pixels[cluster];
    if (object > 0 && cluster >= 0) ++both[{object, cluster}];
  }
  Segmented out;
  out.clusters = described.clusters.size();
  for (const auto& [object, pixels] : object_pixels) out.best_iou[object] = 0;
  for (const auto& [key, inter] : both) {
    const double iou = static_cast<double>(inter) /
                       static_cast<double>(object_pixels[key.first] + cluster_pixels[key.second] - inter);
    out.best_iou[key.first] = std::max(out.best_iou[key.first], iou);
  }
  return out;
}

Segmented SegmentSimulated(const sim::Scene& scene, const PipelineOptions& options = {}) {
  const sim::SimFrame frame = sim::Render(scene, kPose, sim::SensorModel{}, 7);
  return Segment(frame.cloud, frame.object_id, options);
}

void ExpectEveryObjectRecovered(const Segmented& s, std::size_t objects) {
  ASSERT_EQ(s.best_iou.size(), objects) << "every object is in view";
  for (const auto& [object, iou] : s.best_iou) EXPECT_GE(iou, 0.8) << "object " << object;
  EXPECT_EQ(s.clusters, objects) << "no fragments or phantoms beside the objects";
}

// Everything connects: the clustering without its convexity cut.
PipelineOptions NoConvexityCut() {
  PipelineOptions o;
  for (ConnectionRule* rule : {&o.segmenter.between_faces, &o.segmenter.within_face}) {
    rule->concave_tolerance_deg = 180;
    rule->max_step_m = 0;
  }
  return o;
}

TEST(ConvexitySegmenterTest, TwoTouchingBoxesAreTwoObjects) {
  // A low box in front of a tall one, touching it: the low one's top meets the tall one's front.
  const sim::Scene scene = SceneOf({Box({-0.12F, 0, -0.05F}, {0.12F, 0.20F, 0.10F}, {160, 120, 80}),
                                    Box({-0.08F, 0, -0.17F}, {0.08F, 0.10F, -0.05F}, {150, 130, 90})});
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 2);
  // The control: they do touch, so without the cut they are one cluster.
  EXPECT_EQ(SegmentSimulated(scene, NoConvexityCut()).clusters, 1U);
}

TEST(ConvexitySegmenterTest, TheColourCueJoinsTouchingSegmentsOfNearlyOneColourOnly) {
  // The touching boxes above, 0.068 apart in mean colour (10 units a channel of 255).
  const sim::Scene scene = SceneOf({Box({-0.12F, 0, -0.05F}, {0.12F, 0.20F, 0.10F}, {160, 120, 80}),
                                    Box({-0.08F, 0, -0.17F}, {0.08F, 0.10F, -0.05F}, {150, 130, 90})});
  PipelineOptions o;
  o.segmenter.colour_join_distance = 0.12F;
  EXPECT_EQ(SegmentSimulated(scene, o).clusters, 1U);
  o.segmenter.colour_join_distance = 0.04F;
  ExpectEveryObjectRecovered(SegmentSimulated(scene, o), 2);
}

TEST(ConvexitySegmenterTest, APartHangingOffAnObjectStaysWithIt) {
  // A fin standing on a wide box, one object: their joint is as concave as a box on a box, but the
  // fin is under attached_part_ratio of the box it touches.
  sim::Scene scene = SceneOf({Box({-0.15F, 0, -0.12F}, {0.15F, 0.10F, 0.12F}, {160, 120, 80})});
  scene.objects[0].model.parts.push_back(Box({-0.06F, 0.10F, -0.01F}, {0.06F, 0.16F, 0.01F}, {160, 120, 80}));
  sim::ComputeBounds(scene.objects[0].model);
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 1);
  PipelineOptions no_join;
  no_join.segmenter.attached_part_ratio = 0;
  EXPECT_EQ(SegmentSimulated(scene, no_join).clusters, 2U) << "the control: the joint is a concave cut";
}

TEST(ConvexitySegmenterTest, ABoxOnABoxIsTwoObjects) {
  const sim::Scene scene = SceneOf({Box({-0.15F, 0, -0.12F}, {0.15F, 0.10F, 0.12F}, {160, 120, 80}),
                                    Box({-0.07F, 0.10F, -0.05F}, {0.07F, 0.20F, 0.05F}, {150, 130, 90})});
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 2);
  EXPECT_EQ(SegmentSimulated(scene, NoConvexityCut()).clusters, 1U);
}

TEST(ConvexitySegmenterTest, ACylinderBesideABoxIsTwoObjects) {
  const sim::Scene scene = SceneOf({Box({-0.20F, 0, -0.10F}, {0, 0.15F, 0.10F}, {160, 120, 80}),
                                    Cylinder(0.05F, -0.02F, 0.05F, 0.14F, {170, 40, 35})});
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 2);
  EXPECT_EQ(SegmentSimulated(scene, NoConvexityCut()).clusters, 1U);
}

// A bowl (a hemispherical shell, radius 8 cm, on the floor) and the floor around it, ray cast
// from kPose: the outside of the near wall and, over its rim, the inside of the far wall.
void RenderBowl(PointCloud& frame, std::vector<std::uint16_t>& truth) {
  constexpr float kRadius = 0.08F;
  const std::array<float, 3> centre{0, kRadius, 0};
  const std::array<float, 3> eye = kPose.position;
  constexpr int kWidth = 320, kHeight = 240;
  frame.width = kWidth;
  frame.height = kHeight;
  frame.points.clear();
  truth.clear();
  for (int row = 0; row < kHeight; ++row) {
    for (int col = 0; col < kWidth; ++col) {
      // Rays over a 30 x 22.5 degree field around the optical axis, in the camera frame.
      const float dx = std::tan((static_cast<float>(col) / kWidth - 0.5F) * 0.52F);
      const float dy = std::tan((static_cast<float>(row) / kHeight - 0.5F) * 0.39F);
      const std::array<float, 3> in_camera{dx, dy, 1.0F};
      const std::array<float, 3> far_world = sim::CameraToWorld(kPose, in_camera);
      std::array<float, 3> d{far_world[0] - eye[0], far_world[1] - eye[1], far_world[2] - eye[2]};
      const float length = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (float& c : d) c /= length;
      // Sphere: |eye + t d - centre| = r; the shell is its lower half (y <= centre).
      const std::array<float, 3> m{eye[0] - centre[0], eye[1] - centre[1], eye[2] - centre[2]};
      const float b = m[0] * d[0] + m[1] * d[1] + m[2] * d[2];
      const float c = m[0] * m[0] + m[1] * m[1] + m[2] * m[2] - kRadius * kRadius;
      float hit = -1;
      std::uint16_t id = 0;
      if (const float disc = b * b - c; disc >= 0) {
        for (const float t : {-b - std::sqrt(disc), -b + std::sqrt(disc)}) {
          if (t > 0 && eye[1] + t * d[1] <= centre[1]) {
            hit = t;
            id = 1;
            break;
          }
        }
      }
      if (hit < 0 && d[1] < 0) hit = -eye[1] / d[1];  // the floor
      PointXYZRGB p{std::nanf(""), std::nanf(""), std::nanf(""), 128, 128, 128, 255};
      if (hit > 0) {
        const std::array<float, 3> w{eye[0] + hit * d[0], eye[1] + hit * d[1], eye[2] + hit * d[2]};
        const std::array<float, 3> q = sim::WorldToCamera(kPose, w);
        p.x = q[0], p.y = q[1], p.z = q[2];
        if (id == 1) p.r = 200, p.g = 200, p.b = 210;
      }
      frame.points.push_back(p);
      truth.push_back(id);
    }
  }
}

TEST(ConvexitySegmenterTest, ABowlIsOneObject) {
  PointCloud frame;
  std::vector<std::uint16_t> truth;
  RenderBowl(frame, truth);
  ExpectEveryObjectRecovered(Segment(frame, truth, PipelineOptions{}), 1);
}

// The segmentation without its occlusion test (occlusion_gaps.h).
PipelineOptions NoOcclusionGaps() {
  PipelineOptions o;
  o.segmenter.occlusion.max_gap_m = 0;
  return o;
}

TEST(ConvexitySegmenterTest, ABoxCutInTwoByATinBeforeItIsOneObject) {
  // A wide, low box and, well in front of it, a tall tin that hides the box's middle from the
  // camera: the box is seen as a left and a right piece that do not touch.
  const sim::Scene scene = SceneOf({Box({-0.20F, 0, 0.05F}, {0.20F, 0.12F, 0.15F}, {160, 120, 80}),
                                    Cylinder(0.0F, -0.15F, 0.035F, 0.40F, {170, 40, 35})});
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 2);
  // The control: without the occlusion test the pieces are two segments of their own.
  EXPECT_EQ(SegmentSimulated(scene, NoOcclusionGaps()).clusters, 3U);
}

TEST(ConvexitySegmenterTest, TwoBoxesWithTheTableSeenBetweenThemStayTwo) {
  // Side by side, fronts in one plane, 6 cm apart: the gap shows the (removed) floor, nothing hides it.
  const sim::Scene scene = SceneOf({Box({-0.20F, 0, 0.0F}, {-0.03F, 0.12F, 0.10F}, {160, 120, 80}),
                                    Box({0.03F, 0, 0.0F}, {0.20F, 0.12F, 0.10F}, {160, 120, 80})});
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 2);
}

TEST(ConvexitySegmenterTest, ATinBeforeABoxThatItHalfHidesIsNotJoinedToIt) {
  // The tin stands 3 cm before the box and hides part of it: the gap between them is hidden by
  // the tin itself, which is no reason to join the two.
  const sim::Scene scene = SceneOf({Box({-0.15F, 0, 0.0F}, {0.15F, 0.15F, 0.10F}, {160, 120, 80}),
                                    Cylinder(0.08F, -0.08F, 0.05F, 0.12F, {170, 40, 35})});
  ExpectEveryObjectRecovered(SegmentSimulated(scene), 2);
}

TEST(ConvexitySegmenterTest, PointsAnyDistanceAwayAreSegmentedWithoutHarm) {
  // A frame from the network may hold any finite coordinate: the box beside the cylinder as the
  // SDK sends it, plus points far beyond any scene, at the sensor and beside it (cell indices must
  // stay in range). The objects come out as without them, and no lone far point is an object.
  const sim::Scene scene = SceneOf({Box({-0.20F, 0, -0.10F}, {0, 0.15F, 0.10F}, {160, 120, 80}),
                                    Cylinder(0.05F, -0.02F, 0.05F, 0.14F, {170, 40, 35})});
  const sim::SimFrame frame = sim::Render(scene, kPose, sim::SensorModel{}, 7);
  FrameFilter filter;
  FilteredFrame filtered;
  filter.Apply(frame.cloud, filtered);
  PipelineOptions o;
  o.remove_leftover_plane = false;
  const FramePipeline pipeline(o, nullptr);
  const auto plain = pipeline.Describe(filtered.cloud, SupportPlaneOf(filtered.stats));
  PointCloud cloud = filtered.cloud;
  for (const std::array<float, 3> far : {std::array<float, 3>{3e38F, 0, 1}, {0, -3e38F, 1}, {0, 0, 3e38F},
                                         {1, 1, 1e-30F}, {0, 0, 0}, {-3e38F, -3e38F, -3e38F}}) {
    cloud.points.push_back(PointXYZRGB{far[0], far[1], far[2], 0, 0, 0, 255});
  }
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  cloud.height = 1;
  const auto with_far = pipeline.Describe(cloud, SupportPlaneOf(filtered.stats));
  ASSERT_EQ(plain.clusters.size(), 2U);
  ASSERT_EQ(with_far.clusters.size(), plain.clusters.size());
  for (std::size_t c = 0; c < plain.clusters.size(); ++c) {
    EXPECT_EQ(with_far.clusters[c].indices, plain.clusters[c].indices);
  }
}

TEST(SightLinesTest, APointBehindAnotherSegmentsSurfaceIsHidden) {
  // A 20 cm square wall of segment 7 at 1 m, 1 cm apart.
  std::vector<PointXYZRGB> wall;
  std::vector<std::uint32_t> owner;
  for (int i = -10; i <= 10; ++i) {
    for (int j = -10; j <= 10; ++j) {
      wall.push_back(PointXYZRGB{0.01F * static_cast<float>(i), 0.01F * static_cast<float>(j), 1.0F, 0, 0, 0, 255});
      owner.push_back(7);
    }
  }
  const SightLines sight(wall, owner, 0.004F);
  EXPECT_TRUE(sight.HiddenByAnother({0.0F, 0.0F, 1.5F}, 0.03F, 1, 2)) << "behind the wall";
  EXPECT_TRUE(sight.HiddenByAnother({0.095F, 0.0F, 1.2F}, 0.03F, 1, 2)) << "behind the wall's edge";
  EXPECT_FALSE(sight.HiddenByAnother({0.0F, 0.0F, 1.5F}, 0.03F, 7, 2)) << "the wall is one of the pair";
  EXPECT_FALSE(sight.HiddenByAnother({0.0F, 0.0F, 1.02F}, 0.03F, 1, 2)) << "within the margin";
  EXPECT_FALSE(sight.HiddenByAnother({0.0F, 0.0F, 0.8F}, 0.03F, 1, 2)) << "in front of the wall";
  EXPECT_FALSE(sight.HiddenByAnother({0.3F, 0.0F, 1.5F}, 0.03F, 1, 2)) << "beside it, in the open";
  EXPECT_FALSE(sight.HiddenByAnother({0.0F, 0.0F, -1.0F}, 0.03F, 1, 2)) << "behind the sensor";
  const SightLines nothing({}, {}, 0.004F);
  EXPECT_FALSE(nothing.HiddenByAnother({0.0F, 0.0F, 1.5F}, 0.03F, 1, 2));
}

TEST(ConvexitySegmenterTest, ConvexEdgesConnectAndConcaveCreasesCut) {
  const ConnectionRule rule;  // between faces: 10 degrees, sanity criterion, 6 mm steps
  // A box's top (normal up, -y in the camera frame) and its front (toward the camera, -z), their
  // centroids on either side of the edge: convex.
  EXPECT_TRUE(ConvexlyConnected({0, 0, 1.02F}, {0, -1, 0}, {0, 0.02F, 1.0F}, {0, 0, -1},
                                rule));
  // A lower box's top in front of an upper box's front: the crease where they meet is concave.
  EXPECT_FALSE(ConvexlyConnected({0, 0.0F, 0.98F}, {0, -1, 0}, {0, -0.02F, 1.0F}, {0, 0, -1},
                                 rule));
  // Parallel patches a step apart (a box's top beside a lower lid) do not connect.
  EXPECT_FALSE(ConvexlyConnected({0, 0, 1.0F}, {0, -1, 0}, {0.04F, 0.01F, 1.0F}, {0, -1, 0}, rule));
  EXPECT_TRUE(ConvexlyConnected({0, 0, 1.0F}, {0, -1, 0}, {0.04F, 0.002F, 1.0F}, {0, -1, 0}, rule));
  // A shallow concavity (a bowl's inside: normals 20 degrees apart, toward each other) connects
  // within a 25-degree tolerance, not within 10.
  const float a = 10.0F * 3.14159265F / 180.0F;
  EXPECT_TRUE(ConvexlyConnected({-0.02F, 0, 1.0F}, {std::sin(a), 0, -std::cos(a)}, {0.02F, 0, 1.0F},
                                {-std::sin(a), 0, -std::cos(a)}, ConnectionRule{25.0F, true, 0}));
  EXPECT_FALSE(ConvexlyConnected({-0.02F, 0, 1.0F}, {std::sin(a), 0, -std::cos(a)}, {0.02F, 0, 1.0F},
                                 {-std::sin(a), 0, -std::cos(a)}, ConnectionRule{10.0F, true, 0}));
}

}  // namespace
}  // namespace pointcull::service
