#ifndef POINTCULL_TOOLS_SIM_SIMULATION_H_
#define POINTCULL_TOOLS_SIM_SIMULATION_H_

// What the simulator is used for, in one place: a named sequence of sensor poses over a scene
// (a test run around a set, or a training revolution around one object), rendered frame by frame.

#include <cstdint>
#include <string>
#include <vector>

#include "sim/renderer.h"
#include "sim/scene.h"
#include "sim/trajectory.h"

namespace pointcull::sim {

struct Capture {
  std::string name;  ///< "A", "B", "C", or the class name of a training object
  Scene scene;
  std::vector<CameraPose> poses;
};

/// The paper's test run around `set`: `frames_per_lap` moving frames a lap, with speed changes and
/// pauses.
Capture TestRunCapture(ObjectSet set, int laps = 1, int frames_per_lap = 31);

/// One revolution of `frames` views around each of the six objects alone.
std::vector<Capture> TrainingCaptures(int frames = 36);

/// Frame `index` of `capture`; the noise seed mixes `seed` with the index, so frames differ but the
/// sequence is reproducible.
SimFrame RenderCaptureFrame(const Capture& capture, std::size_t index, const SensorModel& sensor,
                            std::uint64_t seed);
/// The same into a reused frame with a reused renderer (loops over many frames).
void RenderCaptureFrame(Renderer& renderer, const Capture& capture, std::size_t index,
                        std::uint64_t seed, SimFrame& frame);

}  // namespace pointcull::sim

#endif  // POINTCULL_TOOLS_SIM_SIMULATION_H_
