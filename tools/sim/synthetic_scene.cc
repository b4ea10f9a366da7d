#include "sim/synthetic_scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

namespace pointcull::sim {
namespace {

struct Colour {
  std::uint8_t r, g, b;
};

class Sampler {
 public:
  Sampler(const SyntheticSceneOptions& o, int index, PointCloud& out)
      : options_(o), out_(out), rng_(o.seed * 1000003ULL + static_cast<std::uint64_t>(index)) {
    const double angle = 2.0 * std::numbers::pi * index / std::max(1, o.frames_per_lap);
    cos_ = static_cast<float>(std::cos(angle));
    sin_ = static_cast<float>(std::sin(angle));
  }

  // Emits a point given in table coordinates (x right, y up, z away; origin = table centre).
  void Emit(float x, float y, float z, Colour c) {
    // The robot orbits the table: rotate the scene about its vertical axis, then place it in front
    // of the camera (camera y points down).
    const float rx = cos_ * x + sin_ * z;
    const float rz = -sin_ * x + cos_ * z;
    const float cz = options_.distance_m + rz;
    const float cx = rx;
    const float cy = 0.35F - y;
    // Kinect-class depth noise: sigma grows with the square of range.
    std::normal_distribution<float> depth_noise(0.0F, 0.0014F * cz * cz);
    std::normal_distribution<float> colour_noise(0.0F, 4.0F);
    auto channel = [&](std::uint8_t v) {
      return static_cast<std::uint8_t>(std::clamp(v + colour_noise(rng_), 0.0F, 255.0F));
    };
    out_.points.push_back(PointXYZRGB{cx, cy, cz + depth_noise(rng_), channel(c.r), channel(c.g),
                                      channel(c.b), 255});
  }

  // Samples the rectangle origin + u*a + v*b for u, v in [0, 1].
  void Patch(const float o[3], const float a[3], const float b[3], Colour c) {
    const float area = std::sqrt(Cross2(a, b));
    const int n = static_cast<int>(area * options_.points_per_m2);
    std::uniform_real_distribution<float> u01(0.0F, 1.0F);
    for (int i = 0; i < n; ++i) {
      const float u = u01(rng_), v = u01(rng_);
      Emit(o[0] + u * a[0] + v * b[0], o[1] + u * a[1] + v * b[1], o[2] + u * a[2] + v * b[2], c);
    }
  }

  void Cylinder(float cx, float cz, float radius, float height, Colour c) {
    const int n = static_cast<int>(2 * std::numbers::pi * radius * height * options_.points_per_m2);
    std::uniform_real_distribution<float> u01(0.0F, 1.0F);
    for (int i = 0; i < n; ++i) {
      const float t = static_cast<float>(2 * std::numbers::pi) * u01(rng_);
      Emit(cx + radius * std::cos(t), height * u01(rng_), cz + radius * std::sin(t), c);
    }
  }

 private:
  static float Cross2(const float a[3], const float b[3]) {
    const float x = a[1] * b[2] - a[2] * b[1];
    const float y = a[2] * b[0] - a[0] * b[2];
    const float z = a[0] * b[1] - a[1] * b[0];
    return x * x + y * y + z * z;
  }

  const SyntheticSceneOptions& options_;
  PointCloud& out_;
  std::mt19937_64 rng_;
  float cos_ = 1.0F;
  float sin_ = 0.0F;
};

void Box(Sampler& s, float x0, float z0, float w, float h, float d, Colour c) {
  const float faces[5][3][3] = {
      {{x0, h, z0}, {w, 0, 0}, {0, 0, d}},      // top
      {{x0, 0, z0}, {w, 0, 0}, {0, h, 0}},      // front
      {{x0, 0, z0 + d}, {w, 0, 0}, {0, h, 0}},  // back
      {{x0, 0, z0}, {0, 0, d}, {0, h, 0}},      // left
      {{x0 + w, 0, z0}, {0, 0, d}, {0, h, 0}},  // right
  };
  for (const auto& f : faces) s.Patch(f[0], f[1], f[2], c);
}

}  // namespace

PointCloud MakeSyntheticTabletop(int index, const SyntheticSceneOptions& options) {
  PointCloud cloud;
  Sampler s(options, index, cloud);
  const float table_o[3] = {-0.6F, 0.0F, -0.4F}, table_a[3] = {1.2F, 0, 0}, table_b[3] = {0, 0, 0.8F};
  s.Patch(table_o, table_a, table_b, Colour{150, 110, 70});
  Box(s, -0.35F, -0.1F, 0.2F, 0.15F, 0.12F, Colour{200, 40, 40});
  s.Cylinder(0.2F, 0.05F, 0.05F, 0.14F, Colour{40, 60, 200});
  cloud.width = static_cast<std::uint32_t>(cloud.points.size());
  cloud.height = 1;
  return cloud;
}

}  // namespace pointcull::sim
