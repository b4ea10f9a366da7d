#include "sim/renderer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

namespace pointcull::sim {
namespace {

using Vec = std::array<float, 3>;

Vec Sub(const Vec& a, const Vec& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
float Dot(const Vec& a, const Vec& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec Cross(const Vec& a, const Vec& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
Vec Normalize(const Vec& a) {
  const float n = std::sqrt(Dot(a, a));
  return {a[0] / n, a[1] / n, a[2] / n};
}

struct Basis {
  Vec right, down, forward;
};

Basis CameraBasis(const CameraPose& pose) {
  const Vec f = Normalize(Sub(pose.target, pose.position));
  const Vec up{0, 1, 0};
  const Vec right = Normalize(Cross(up, f));
  return Basis{right, Cross(right, f), f};
}

// Fast deterministic noise: xorshift64* and a table of standard normal samples.
class Noise {
 public:
  explicit Noise(std::uint64_t seed) : state_(seed * 0x9E3779B97F4A7C15ULL + 0x2545F4914F6CDD1DULL) {
    if (state_ == 0) state_ = 1;
  }
  std::uint64_t Next() {
    state_ ^= state_ >> 12;
    state_ ^= state_ << 25;
    state_ ^= state_ >> 27;
    return state_ * 0x2545F4914F6CDD1DULL;
  }
  float Uniform() { return static_cast<float>(Next() >> 40) / static_cast<float>(1 << 24); }
  float Normal() { return Table()[Next() >> 52]; }

 private:
  static const std::array<float, 4096>& Table() {
    static const std::array<float, 4096> table = [] {
      std::array<float, 4096> t{};
      std::mt19937_64 rng(12345);
      std::normal_distribution<float> n(0.0F, 1.0F);
      for (float& v : t) v = n(rng);
      return t;
    }();
    return table;
  }
  std::uint64_t state_;
};

struct Hit {
  float t = std::numeric_limits<float>::infinity();
  Vec normal{};  // object frame
  Rgb colour{};
  std::uint16_t object = kNoHit;
  std::uint8_t cls = 0;
  float local_y = 0;
};

// Ray o + t d against one primitive in its object's frame; updates `hit` if nearer.
void Intersect(const Primitive& p, const Vec& o, const Vec& d, Hit& hit) {
  float t = std::numeric_limits<float>::infinity();
  Vec n{};
  switch (p.kind) {
    case Primitive::Kind::kBox: {
      float t0 = 0.0F, t1 = t;
      int axis0 = -1;
      float sign0 = 0;
      for (int i = 0; i < 3; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (std::abs(d[k]) < 1e-12F) {
          if (o[k] < p.a[k] || o[k] > p.b[k]) return;
          continue;
        }
        float ta = (p.a[k] - o[k]) / d[k], tb = (p.b[k] - o[k]) / d[k];
        float s = -1;
        if (ta > tb) std::swap(ta, tb), s = 1;
        if (ta > t0) t0 = ta, axis0 = i, sign0 = s;
        t1 = std::min(t1, tb);
        if (t0 > t1) return;
      }
      if (axis0 < 0) return;  // origin inside
      t = t0;
      n[static_cast<std::size_t>(axis0)] = sign0;
      break;
    }
    case Primitive::Kind::kCylinderY:
    case Primitive::Kind::kCylinderX: {
      // Work in (axis, u, v) with the axis being y or x.
      const bool along_y = p.kind == Primitive::Kind::kCylinderY;
      const std::size_t ax = along_y ? 1 : 0, ua = along_y ? 0 : 1, va = 2;
      const float r = p.b[0], lo = p.b[1], hi = p.b[2];
      const float ou = o[ua] - p.a[ua], ov = o[va] - p.a[va];
      const float a = d[ua] * d[ua] + d[va] * d[va];
      if (a > 1e-12F) {
        const float b = ou * d[ua] + ov * d[va];
        const float c = ou * ou + ov * ov - r * r;
        const float disc = b * b - a * c;
        if (disc >= 0) {
          const float ts = (-b - std::sqrt(disc)) / a;
          const float y = o[ax] + ts * d[ax];
          if (ts > 0 && y >= lo && y <= hi) {
            t = ts;
            n[ua] = (ou + ts * d[ua]) / r;
            n[va] = (ov + ts * d[va]) / r;
          }
        }
      }
      if (std::abs(d[ax]) > 1e-12F) {  // caps
        for (float cap : {lo, hi}) {
          const float tc = (cap - o[ax]) / d[ax];
          if (tc <= 0 || tc >= t) continue;
          const float u = ou + tc * d[ua], v = ov + tc * d[va];
          if (u * u + v * v <= r * r) {
            t = tc;
            n = Vec{};
            n[ax] = cap == lo ? -1.0F : 1.0F;
          }
        }
      }
      break;
    }
    case Primitive::Kind::kEllipsoid: {
      const Vec oc{(o[0] - p.a[0]) / p.b[0], (o[1] - p.a[1]) / p.b[1], (o[2] - p.a[2]) / p.b[2]};
      const Vec dc{d[0] / p.b[0], d[1] / p.b[1], d[2] / p.b[2]};
      const float a = Dot(dc, dc), b = Dot(oc, dc), c = Dot(oc, oc) - 1.0F;
      const float disc = b * b - a * c;
      if (disc < 0) return;
      const float te = (-b - std::sqrt(disc)) / a;
      if (te <= 0) return;
      t = te;
      const Vec q{oc[0] + te * dc[0], oc[1] + te * dc[1], oc[2] + te * dc[2]};
      n = Normalize({q[0] / p.b[0], q[1] / p.b[1], q[2] / p.b[2]});
      break;
    }
  }
  if (!(t < hit.t)) return;
  hit.t = t;
  hit.normal = n;
  hit.local_y = o[1] + t * d[1];
  hit.colour = (hit.local_y >= p.band_lo && hit.local_y <= p.band_hi) ? p.band_colour : p.colour;
}

struct PreparedObject {
  const SceneObject* object;
  float c, s;  // yaw
  int u0, u1, v0, v1;  // screen rectangle that can see it
};

// World -> object frame (yaw about y, then translation).
Vec ToObject(const PreparedObject& po, const Vec& w) {
  const float x = w[0] - po.object->pose.x, z = w[2] - po.object->pose.z;
  return {po.c * x - po.s * z, w[1], po.s * x + po.c * z};
}
Vec DirToObject(const PreparedObject& po, const Vec& w) {
  return {po.c * w[0] - po.s * w[2], w[1], po.s * w[0] + po.c * w[2]};
}
Vec DirToWorld(const PreparedObject& po, const Vec& l) {
  return {po.c * l[0] + po.s * l[2], l[1], -po.s * l[0] + po.c * l[2]};
}

}  // namespace

std::array<float, 3> WorldToCamera(const CameraPose& pose, const std::array<float, 3>& p) {
  const Basis b = CameraBasis(pose);
  const Vec r = Sub(p, pose.position);
  return {Dot(r, b.right), Dot(r, b.down), Dot(r, b.forward)};
}

std::array<float, 3> CameraToWorld(const CameraPose& pose, const std::array<float, 3>& p) {
  const Basis b = CameraBasis(pose);
  std::array<float, 3> w = pose.position;
  for (std::size_t k = 0; k < 3; ++k) w[k] += p[0] * b.right[k] + p[1] * b.down[k] + p[2] * b.forward[k];
  return w;
}

SimFrame Render(const Scene& scene, const CameraPose& pose, const SensorModel& sensor,
                std::uint64_t seed) {
  Renderer renderer(sensor);
  SimFrame frame;
  renderer.Render(scene, pose, seed, frame);
  return frame;
}

void Renderer::Render(const Scene& scene, const CameraPose& pose, std::uint64_t seed, SimFrame& frame) {
  const SensorModel& sensor = sensor_;
  const int W = sensor.width, H = sensor.height;
  const std::size_t n = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
  const double fx = 0.5 * W / std::tan(sensor.horizontal_fov_deg * std::numbers::pi / 360.0);
  const double fy = 0.5 * H / std::tan(sensor.vertical_fov_deg * std::numbers::pi / 360.0);
  const double cx = 0.5 * (W - 1), cy = 0.5 * (H - 1);
  const Basis basis = CameraBasis(pose);
  const Vec& C = pose.position;
  const Vec light = Normalize({0.3F, 1.0F, 0.2F});

  // Screen rectangles: project each object's box corners; a corner behind the camera means the
  // whole image.
  std::vector<PreparedObject> prepared;
  std::uint16_t max_id = 0;
  for (const SceneObject& obj : scene.objects) {
    PreparedObject po{&obj, std::cos(obj.pose.yaw), std::sin(obj.pose.yaw), W, -1, H, -1};
    max_id = std::max(max_id, obj.id);
    bool behind = false;
    for (int k = 0; k < 8; ++k) {
      const Vec l{(k & 1) ? obj.model.hi[0] : obj.model.lo[0], (k & 2) ? obj.model.hi[1] : obj.model.lo[1],
                  (k & 4) ? obj.model.hi[2] : obj.model.lo[2]};
      const Vec w0 = DirToWorld(po, l);
      const Vec w{w0[0] + obj.pose.x, w0[1], w0[2] + obj.pose.z};
      const Vec c = WorldToCamera(pose, w);
      if (c[2] < 0.05F) {
        behind = true;
        break;
      }
      const double u = fx * c[0] / c[2] + cx, v = fy * c[1] / c[2] + cy;
      po.u0 = std::min(po.u0, static_cast<int>(std::floor(u)) - 1);
      po.u1 = std::max(po.u1, static_cast<int>(std::ceil(u)) + 1);
      po.v0 = std::min(po.v0, static_cast<int>(std::floor(v)) - 1);
      po.v1 = std::max(po.v1, static_cast<int>(std::ceil(v)) + 1);
    }
    if (behind) po.u0 = 0, po.u1 = W - 1, po.v0 = 0, po.v1 = H - 1;
    prepared.push_back(po);
  }

  frame.pose = pose;
  frame.object_id.assign(n, kNoHit);
  frame.class_id.assign(n, 0);
  frame.visible_pixels.assign(static_cast<std::size_t>(max_id) + 1, 0);
  frame.unoccluded_pixels.assign(static_cast<std::size_t>(max_id) + 1, 0);
  std::vector<float>& depth = depth_;
  std::vector<float>& cosine = cosine_;
  std::vector<Rgb>& colour = colour_;
  depth.assign(n, std::numeric_limits<float>::quiet_NaN());
  cosine.assign(n, 0.0F);
  colour.resize(n);

  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
      const float du = static_cast<float>((u - cx) / fx), dv = static_cast<float>((v - cy) / fy);
      const Vec d{du * basis.right[0] + dv * basis.down[0] + basis.forward[0],
                  du * basis.right[1] + dv * basis.down[1] + basis.forward[1],
                  du * basis.right[2] + dv * basis.down[2] + basis.forward[2]};
      Hit best;
      Vec normal_world{0, 1, 0};
      if (d[1] < 0) {
        const float t = -C[1] / d[1];
        if (t > 0) {
          best.t = t;
          best.object = 0;
          const float px = C[0] + t * d[0], pz = C[2] + t * d[2];
          // 10 cm floor tiles of slightly varying shade: texture the descriptor can see.
          // Unsigned: the products wrap by design (UBSan: signed overflow); the same bits as before.
          const std::uint32_t tile =
              static_cast<std::uint32_t>(static_cast<int>(std::floor(px * 10))) * 73856093U ^
              static_cast<std::uint32_t>(static_cast<int>(std::floor(pz * 10))) * 19349663U;
          const float shade = static_cast<float>(tile % 17) - 8.0F;
          best.colour = {scene.floor_colour[0] + shade, scene.floor_colour[1] + shade,
                         scene.floor_colour[2] + shade};
        }
      }
      for (const PreparedObject& po : prepared) {
        if (u < po.u0 || u > po.u1 || v < po.v0 || v > po.v1) continue;
        const Vec o = ToObject(po, C), dl = DirToObject(po, d);
        // Bounding sphere first.
        const Vec oc = Sub(o, po.object->model.centre);
        const float b = Dot(oc, dl), a = Dot(dl, dl);
        const float r = po.object->model.radius;
        if (b * b - a * (Dot(oc, oc) - r * r) < 0) continue;
        Hit h;
        for (const Primitive& p : po.object->model.parts) Intersect(p, o, dl, h);
        if (h.t < std::numeric_limits<float>::infinity()) {
          ++frame.unoccluded_pixels[po.object->id];
          if (h.t < best.t) {
            best = h;
            best.object = po.object->id;
            best.cls = static_cast<std::uint8_t>(po.object->model.cls);
            normal_world = DirToWorld(po, h.normal);
          }
        }
      }
      if (best.object == kNoHit) continue;
      frame.object_id[i] = best.object;
      frame.class_id[i] = best.cls;
      depth[i] = best.t;  // d has unit z in the camera frame, so t is the depth
      const float dn = std::sqrt(Dot(d, d));
      cosine[i] = std::abs(Dot(normal_world, d)) / dn;
      const float lambert = 0.5F + 0.5F * std::max(0.0F, Dot(normal_world, light));
      colour[i] = {best.colour[0] * lambert, best.colour[1] * lambert, best.colour[2] * lambert};
    }
  }

  Noise noise(seed);
  const float fb = static_cast<float>(fx) * sensor.baseline_m;
  frame.cloud.points.resize(n);
  frame.cloud.width = static_cast<std::uint32_t>(W);
  frame.cloud.height = static_cast<std::uint32_t>(H);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const std::size_t i = static_cast<std::size_t>(v) * static_cast<std::size_t>(W) + static_cast<std::size_t>(u);
      PointXYZRGB& p = frame.cloud.points[i];
      p = PointXYZRGB{nan, nan, nan, 0, 0, 0, 255};
      float z = depth[i];
      if (!(z > 0)) continue;
      bool valid = true;
      if (sensor.noise) {
        if (cosine[i] < sensor.grazing_cos) valid = false;
        // Dropouts at depth discontinuities (the projector's shadow and mixed pixels).
        const std::size_t nb[4] = {u > 0 ? i - 1 : i, u + 1 < W ? i + 1 : i,
                                   v > 0 ? i - static_cast<std::size_t>(W) : i,
                                   v + 1 < H ? i + static_cast<std::size_t>(W) : i};
        bool edge = false;
        for (std::size_t j : nb) {
          const float dz = depth[j];
          if (!(dz > 0) || std::abs(dz - z) > sensor.edge_jump * z) edge = true;
        }
        if (edge && noise.Uniform() < sensor.edge_dropout) valid = false;
        z += sensor.depth_sigma_per_m2 * z * z * noise.Normal();
        // Disparity quantization to 1/8 pixel.
        if (sensor.disparity_step_px > 0) {
          const float disparity = fb / z;
          const float q = std::round(disparity / sensor.disparity_step_px) * sensor.disparity_step_px;
          if (q > 0) z = fb / q;
        }
      }
      if (!valid || z < sensor.min_depth_m || z > sensor.max_depth_m) continue;
      const float du = static_cast<float>((u - cx) / fx), dv = static_cast<float>((v - cy) / fy);
      p.x = du * z;
      p.y = dv * z;
      p.z = z;
      auto channel = [&](float c) {
        const float value = c + (sensor.noise ? sensor.colour_sigma * noise.Normal() : 0.0F);
        return static_cast<std::uint8_t>(std::clamp(value, 0.0F, 255.0F));
      };
      p.r = channel(colour[i][0]);
      p.g = channel(colour[i][1]);
      p.b = channel(colour[i][2]);
      if (frame.object_id[i] < frame.visible_pixels.size()) ++frame.visible_pixels[frame.object_id[i]];
    }
  }
}

}  // namespace pointcull::sim
