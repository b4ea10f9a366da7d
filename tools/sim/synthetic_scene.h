#ifndef POINTCULL_TOOLS_SIM_SYNTHETIC_SCENE_H_
#define POINTCULL_TOOLS_SIM_SYNTHETIC_SCENE_H_

#include <cstdint>

#include "pointcull/point_cloud.h"

namespace pointcull::sim {

/// A tabletop seen by a robot that slowly circles it: a table top, a box and a cylinder, sampled
/// as surface points with range-dependent depth noise. Deterministic for (frame, seed).
/// A cheap, small cloud for protocol and codec tests; the ray-casting sensor simulator
/// (simulation.h) is what training, the demo and the Table I runs use.
struct SyntheticSceneOptions {
  int frames_per_lap = 31;
  float distance_m = 1.6F;      ///< Camera to table centre.
  float points_per_m2 = 40000;  ///< Surface sampling density.
  std::uint64_t seed = 1;
};

/// Frame `index` of the lap (wraps around).
PointCloud MakeSyntheticTabletop(int index, const SyntheticSceneOptions& options);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_SYNTHETIC_SCENE_H_
