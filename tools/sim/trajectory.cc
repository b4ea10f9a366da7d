#include "sim/trajectory.h"

#include <cmath>
#include <numbers>

namespace pointcull::sim {

std::vector<CameraPose> Orbit(float centre_x, float centre_z, const OrbitOptions& o) {
  std::vector<CameraPose> poses;
  const int moving = std::max(1, o.frames_per_lap) * std::max(1, o.laps);
  // Angle of moving frame k: uniform steps warped by a sinusoid so the speed varies but every lap
  // still ends where it started.
  auto angle = [&](int k) {
    const double lap_phase = 2.0 * std::numbers::pi * k / std::max(1, o.frames_per_lap);
    return o.start_angle_rad + lap_phase + o.speed_variation * std::sin(lap_phase) * 0.5;
  };
  for (int k = 0; k < moving; ++k) {
    const double a = angle(k);
    CameraPose pose;
    pose.position = {centre_x + o.radius_m * static_cast<float>(std::sin(a)), o.sensor_height_m,
                     centre_z - o.radius_m * static_cast<float>(std::cos(a))};
    pose.target = {centre_x, o.look_at_height_m, centre_z};
    poses.push_back(pose);
    if (o.pause_every > 0 && (k + 1) % o.pause_every == 0) {
      for (int p = 0; p < o.pause_frames; ++p) poses.push_back(pose);
    }
  }
  return poses;
}

OrbitOptions TestRunOrbit(int laps) {
  OrbitOptions o;
  o.frames_per_lap = 31;
  o.laps = laps;
  o.speed_variation = 0.6F;
  o.pause_every = 12;
  o.pause_frames = 2;
  return o;
}

OrbitOptions TrainingOrbit(int frames) {
  OrbitOptions o;
  o.frames_per_lap = frames;
  o.radius_m = 1.3F;
  o.look_at_height_m = 0.08F;
  return o;
}

}  // namespace pointcull::sim
