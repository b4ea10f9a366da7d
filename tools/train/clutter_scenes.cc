#include "train/clutter_scenes.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>

#include "sim/simulation.h"

namespace pointcull::train {
namespace {

// 3-6 different objects within a 0.9 m square, close enough that some touch or hide others.
sim::Scene RandomLayout(std::mt19937_64& rng, const ClutterSceneOptions& options) {
  auto classes = sim::AllClasses();
  std::shuffle(classes.begin(), classes.end(), rng);
  std::uniform_int_distribution<int> count(options.min_objects, options.max_objects);
  std::uniform_real_distribution<float> where(-0.45F, 0.45F), yaw(0.0F, 6.2831853F);
  sim::Scene scene;
  const int n = std::min<int>(count(rng), static_cast<int>(classes.size()));
  std::uint16_t id = 1;
  for (int k = 0; k < n; ++k) {
    sim::SceneObject o;
    o.model = sim::MakeModel(classes[static_cast<std::size_t>(k)]);
    // Footprints may touch but not overlap: a few tries, then the object is left out.
    for (int attempt = 0; attempt < 20; ++attempt) {
      const sim::Placement p{where(rng), where(rng), yaw(rng)};
      bool clear = true;
      for (const auto& other : scene.objects) {
        const float d = std::hypot(p.x - other.pose.x, p.z - other.pose.z);
        const float reach = 0.75F * (std::max(o.model.hi[0] - o.model.lo[0], o.model.hi[2] - o.model.lo[2]) +
                                     std::max(other.model.hi[0] - other.model.lo[0],
                                              other.model.hi[2] - other.model.lo[2])) / 2;
        if (d < reach) clear = false;
      }
      if (!clear) continue;
      o.id = id++;
      o.pose = p;
      scene.objects.push_back(o);
      break;
    }
  }
  return scene;
}

}  // namespace

std::vector<service::TrainingSample> ClutterSceneSamples(const ClutterSceneOptions& options, std::uint64_t seed,
                                                         FrameFilter& filter, const service::FramePipeline& pipeline,
                                                         int unknown_label, ClutterSampleCounts* counts) {
  std::vector<service::TrainingSample> samples;
  ClutterSampleCounts local;
  ClutterSampleCounts& c = counts != nullptr ? *counts : local;
  std::mt19937_64 rng(seed);
  const auto classes = sim::AllClasses();
  // The labelling needs the filter's voxel indices, so no leftover plane may renumber them.
  service::PipelineOptions describe_options = pipeline.options();
  describe_options.remove_leftover_plane = false;
  sim::Renderer renderer;
  sim::SimFrame frame;
  FilteredFrame filtered;
  std::vector<std::uint32_t> to_voxel;
  for (int layout = 0; layout < options.layouts; ++layout) {
    sim::Capture capture;
    capture.name = "layout" + std::to_string(layout);
    capture.scene = RandomLayout(rng, options);
    auto orbit = sim::TestRunOrbit(1);
    orbit.frames_per_lap = options.views_per_layout;
    orbit.pause_every = 0;
    orbit.start_angle_rad = std::uniform_real_distribution<float>(0.0F, 6.2831853F)(rng);
    capture.poses = sim::Orbit(0, 0, orbit);
    for (std::size_t k = 0; k < capture.poses.size(); ++k) {
      sim::RenderCaptureFrame(renderer, capture, k, seed + static_cast<std::uint64_t>(layout), frame);
      filter.Apply(frame.cloud, filtered, nullptr, &to_voxel);
      const auto described =
          pipeline.Describe(filtered.cloud, service::SupportPlaneOf(filtered.stats), nullptr, describe_options);
      // Each voxel's object: the most frequent id among its pixels (0: floor).
      std::vector<std::map<int, int>> ids(filtered.cloud.size());
      for (std::size_t i = 0; i < to_voxel.size(); ++i) {
        if (to_voxel[i] == FrameFilter::kDropped) continue;
        const std::uint16_t id = frame.object_id[i];
        ++ids[to_voxel[i]][id == sim::kNoHit ? 0 : id];
      }
      std::vector<int> voxel_object(filtered.cloud.size(), 0);
      std::map<int, int> object_voxels;
      for (std::size_t v = 0; v < ids.size(); ++v) {
        int best = 0, best_count = -1;
        for (const auto& [id, n] : ids[v]) {
          if (n > best_count) best = id, best_count = n;
        }
        voxel_object[v] = best;
        ++object_voxels[best];
      }
      for (const auto& cluster : described.clusters) {
        std::map<int, int> in_cluster;
        for (std::uint32_t v : cluster.indices) ++in_cluster[voxel_object[v]];
        int id = 0, n = 0;
        for (const auto& [object, count] : in_cluster) {
          if (count > n) id = object, n = count;
        }
        const double purity = static_cast<double>(n) / static_cast<double>(cluster.indices.size());
        const double share = static_cast<double>(n) / static_cast<double>(std::max(1, object_voxels[id]));
        service::TrainingSample s;
        s.x = cluster.descriptor;
        s.group = capture.name;
        if (id == 0 && purity >= options.purity) {
          ++c.floor;
          s.label = unknown_label;
        } else if (id > 0 && purity >= options.purity && share >= options.whole) {
          ++c.objects;
          const auto& object = capture.scene.objects[static_cast<std::size_t>(id - 1)];
          s.label = static_cast<int>(std::find(classes.begin(), classes.end(), object.model.cls) - classes.begin());
        } else if (id > 0 && purity >= options.purity && share < options.fragment) {
          ++c.fragments;
          s.label = unknown_label;

        } else if (purity < options.merge_purity) {
          ++c.merges;
          s.label = unknown_label;
        } else {
          ++c.ambiguous;
          continue;
        }
        if (s.label >= 0) samples.push_back(s);
      }
    }
  }
  return samples;
}

}  // namespace pointcull::train
