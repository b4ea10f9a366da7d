#include "sim/simulation.h"

namespace pointcull::sim {

Capture TestRunCapture(ObjectSet set, int laps, int frames_per_lap) {
  Capture c;
  c.name = SetName(set);
  c.scene = MakeSetScene(set);
  OrbitOptions orbit = TestRunOrbit(laps);
  orbit.frames_per_lap = frames_per_lap;
  c.poses = Orbit(c.scene.centre_x, c.scene.centre_z, orbit);
  return c;
}

std::vector<Capture> TrainingCaptures(int frames) {
  std::vector<Capture> out;
  for (ObjectClass cls : AllClasses()) {
    Capture c;
    c.name = ClassName(cls);
    c.scene = MakeSingleObjectScene(cls);
    c.poses = Orbit(0, 0, TrainingOrbit(frames));
    out.push_back(std::move(c));
  }
  return out;
}

namespace {
std::uint64_t FrameSeed(std::uint64_t seed, std::size_t index) {
  return seed * 1000003ULL + static_cast<std::uint64_t>(index) + 1;
}
}  // namespace

SimFrame RenderCaptureFrame(const Capture& capture, std::size_t index, const SensorModel& sensor,
                            std::uint64_t seed) {
  return Render(capture.scene, capture.poses.at(index), sensor, FrameSeed(seed, index));
}

void RenderCaptureFrame(Renderer& renderer, const Capture& capture, std::size_t index,
                        std::uint64_t seed, SimFrame& frame) {
  renderer.Render(capture.scene, capture.poses.at(index), FrameSeed(seed, index), frame);
}

}  // namespace pointcull::sim
