#ifndef POINTCULL_TOOLS_SIM_RENDERER_H_
#define POINTCULL_TOOLS_SIM_RENDERER_H_

// A virtual Asus Xtion Pro Live: ray casts a Scene into an organized 640x480 XYZRGB frame with the
// sensor's range, depth noise, disparity quantization and dropouts, plus per-pixel ground truth.

#include <array>
#include <cstdint>
#include <vector>

#include "pointcull/point_cloud.h"
#include "sim/scene.h"

namespace pointcull::sim {

struct SensorModel {
  int width = 640;
  int height = 480;
  double horizontal_fov_deg = 58.0;
  double vertical_fov_deg = 45.0;
  float min_depth_m = 0.8F;
  float max_depth_m = 3.5F;
  bool noise = true;
  /// Axial depth noise sigma = coefficient * z^2 (Khoshelham & Elberink 2012: 1.4 mm at 1 m).
  float depth_sigma_per_m2 = 0.0014F;
  /// Disparity quantization: depth is snapped to steps of 1/8 pixel of disparity for this baseline
  /// (0 turns quantization off).
  float baseline_m = 0.075F;
  float disparity_step_px = 0.125F;
  /// Pixels seen at grazing angles (|cos| below this) have no depth.
  float grazing_cos = 0.12F;
  /// Depth discontinuities: a pixel whose neighbour's depth differs by more than this fraction of
  /// its own loses its depth with probability edge_dropout.
  float edge_jump = 0.04F;
  float edge_dropout = 0.6F;
  /// Colour noise per channel, 0..255 units.
  float colour_sigma = 3.0F;
};

struct CameraPose {
  std::array<float, 3> position{};  ///< world, metres (y up)
  std::array<float, 3> target{};    ///< the point the optical axis passes through
};

inline constexpr std::uint16_t kNoHit = 0xFFFF;

struct SimFrame {
  PointCloud cloud;  ///< organized, camera frame (x right, y down, z forward), NaN = no depth
  std::vector<std::uint16_t> object_id;  ///< per pixel: 0 floor, 1.. object, kNoHit nothing
  std::vector<std::uint8_t> class_id;    ///< per pixel: 0 floor or nothing, else ObjectClass
  CameraPose pose;
  /// Pixels with valid depth per object id (index = id; 0 = floor).
  std::vector<std::uint32_t> visible_pixels;
  /// Pixels the object would cover with nothing in front of it (index = id).
  std::vector<std::uint32_t> unoccluded_pixels;
};

/// Renders frames, keeping its scratch buffers (and the caller's frame) between calls: fresh 12 MB
/// of buffers per frame would cost more in page faults than the ray casting.
/// Thread-safety: one Renderer per thread.
class Renderer {
 public:
  explicit Renderer(const SensorModel& sensor = {}) : sensor_(sensor) {}
  /// Renders into `frame`, reusing its storage. Deterministic for (scene, pose, sensor, seed).
  void Render(const Scene& scene, const CameraPose& pose, std::uint64_t seed, SimFrame& frame);
  const SensorModel& sensor() const { return sensor_; }

 private:
  SensorModel sensor_;
  std::vector<float> depth_, cosine_;
  std::vector<std::array<float, 3>> colour_;
};

/// One frame with a fresh Renderer (convenient; a loop should keep a Renderer).
SimFrame Render(const Scene& scene, const CameraPose& pose, const SensorModel& sensor,
                std::uint64_t seed);

/// Camera-frame coordinates of world point `p` seen from `pose`, and back.
std::array<float, 3> WorldToCamera(const CameraPose& pose, const std::array<float, 3>& p);
std::array<float, 3> CameraToWorld(const CameraPose& pose, const std::array<float, 3>& p);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_RENDERER_H_
