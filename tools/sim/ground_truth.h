#ifndef POINTCULL_TOOLS_SIM_GROUND_TRUTH_H_
#define POINTCULL_TOOLS_SIM_GROUND_TRUTH_H_

// Per-frame ground truth next to each simulated PCD: the camera pose and every object's class,
// pose and visibility, one line each:
//   camera <px> <py> <pz> <tx> <ty> <tz>
//   object <id> <class_name> <class_id> <x> <z> <yaw> <visible_pixels> <unoccluded_pixels>

#include <string>
#include <vector>

#include "pointcull/status.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace pointcull::sim {

struct GroundTruthObject {
  int id = 0;
  std::string class_name;
  int class_id = 0;
  float x = 0, z = 0, yaw = 0;
  std::uint32_t visible_pixels = 0;
  std::uint32_t unoccluded_pixels = 0;
};

struct GroundTruth {
  CameraPose camera;
  std::vector<GroundTruthObject> objects;
};

GroundTruth MakeGroundTruth(const Scene& scene, const SimFrame& frame);
Status WriteGroundTruth(const std::string& path, const GroundTruth& truth);
Result<GroundTruth> ReadGroundTruth(const std::string& path);

/// Writes the frame as PCD (label = object id per pixel) plus its ground truth file beside it
/// (same name, .txt).
Status WriteSimFrame(const std::string& pcd_path, const Scene& scene, const SimFrame& frame);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_GROUND_TRUTH_H_
