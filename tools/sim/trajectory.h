#ifndef POINTCULL_TOOLS_SIM_TRAJECTORY_H_
#define POINTCULL_TOOLS_SIM_TRAJECTORY_H_

// Where the virtual robot's sensor is, frame by frame: orbits around a point at a small ground
// robot's sensor height, with optional speed changes and pauses.

#include <cstdint>
#include <vector>

#include "sim/renderer.h"

namespace pointcull::sim {

struct OrbitOptions {
  float radius_m = 1.6F;
  float sensor_height_m = 0.45F;
  float look_at_height_m = 0.12F;
  int frames_per_lap = 31;
  int laps = 1;
  float start_angle_rad = 0.0F;
  /// Speed changes: the angular step varies by this fraction (0 = constant speed) over a lap.
  float speed_variation = 0.0F;
  /// Pauses: after every `pause_every` frames the robot stands still for `pause_frames` frames
  /// (0 = never). A paused robot yields near-identical frames: exactly what culling should drop.
  int pause_every = 0;
  int pause_frames = 0;
};

/// Poses of an orbit around (centre_x, centre_z). The lap itself always has frames_per_lap moving
/// frames; pauses add frames.
std::vector<CameraPose> Orbit(float centre_x, float centre_z, const OrbitOptions& options);

/// The paper's test run: about 31 frames a lap with speed changes and pauses.
OrbitOptions TestRunOrbit(int laps = 1);
/// The paper's training capture: one revolution around a single object.
OrbitOptions TrainingOrbit(int frames);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_TRAJECTORY_H_
