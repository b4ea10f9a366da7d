#include "bench/mosd_scenes.h"

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "pointcull/pcd_io.h"
#include "bench/bench_support.h"

namespace pointcull::bench {

std::vector<Scene> MosdScenes(const std::string& data) {
  std::vector<Scene> out;
  std::ifstream in(data + "/real/mosd/learn_index.csv");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream s(line);
    std::string split, index, group;
    std::getline(s, split, ',');
    std::getline(s, index, ',');
    std::getline(s, group, ',');
    out.push_back(Scene{std::atoi(index.c_str()), group});
  }
  return out;
}

std::vector<std::string> GroupsOf(const std::vector<Scene>& scenes) {
  std::vector<std::string> groups;
  for (const Scene& s : scenes) {
    if (std::find(groups.begin(), groups.end(), s.group) == groups.end()) groups.push_back(s.group);
  }
  return groups;
}

FilterOptions MosdFilter() {
  FilterOptions o;
  o.min_range_m = 0.4F;
  return o;
}

service::PipelineOptions MosdPipeline() {
  service::PipelineOptions o;
  o.remove_leftover_plane = false;
  return o;
}

bool LoadMosd(const std::string& data, int index, FrameFilter& filter, MosdFrame& f) {
  auto raw = LoadPcd(data + "/real/mosd/learn/learn" + std::to_string(index) + ".pcd", &f.labels);
  if (!raw.ok() || f.labels.size() != raw->size()) return false;
  f.raw = std::move(raw).value();
  const auto t0 = std::chrono::steady_clock::now();
  filter.Apply(f.raw, f.filtered, nullptr, &f.to_voxel);
  f.filter_ms = MsSince(t0);
  return true;
}

std::map<std::uint32_t, std::vector<std::uint32_t>> GroundTruthObjects(const MosdFrame& f) {
  std::map<std::uint32_t, std::vector<std::uint32_t>> objects;
  for (std::size_t i = 0; i < f.labels.size(); ++i) {
    if (f.labels[i] >= 20 && f.raw.points[i].IsFinite()) objects[f.labels[i] / 10].push_back(static_cast<std::uint32_t>(i));
  }
  return objects;
}

std::vector<int> ClusterOfRawPoint(const MosdFrame& f, const std::vector<std::vector<std::uint32_t>>& clusters) {
  std::vector<int> cluster_of_voxel(f.filtered.cloud.size(), -1);
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (std::uint32_t v : clusters[c]) cluster_of_voxel[v] = static_cast<int>(c);
  }
  std::vector<int> cluster_of_point(f.raw.size(), -1);
  for (std::size_t i = 0; i < f.raw.size(); ++i) {
    const std::uint32_t v = f.to_voxel[i];
    if (v != FrameFilter::kDropped) cluster_of_point[i] = cluster_of_voxel[v];
  }
  return cluster_of_point;
}

std::vector<int> PointCullClusters(const MosdFrame& f, const service::PipelineOptions& options, double* describe_ms) {
  service::PipelineOptions o = options;
  o.remove_leftover_plane = false;
  const service::FramePipeline pipeline(o, nullptr);
  const auto t0 = std::chrono::steady_clock::now();
  auto described = pipeline.Describe(f.filtered.cloud, service::SupportPlaneOf(f.filtered.stats));
  if (describe_ms != nullptr) *describe_ms = MsSince(t0);
  std::vector<std::vector<std::uint32_t>> clusters;
  clusters.reserve(described.clusters.size());
  for (auto& c : described.clusters) clusters.push_back(std::move(c.indices));
  return ClusterOfRawPoint(f, clusters);
}

SceneScore Score(const Scene& scene, const MosdFrame& f, const std::vector<int>& cluster_of_point,
                 const std::vector<std::uint8_t>* only) {
  SceneScore s;
  s.group = scene.group;
  s.index = scene.index;
  auto counted = [&](std::size_t i) { return only == nullptr || (*only)[i] != 0; };
  std::map<int, std::size_t> cluster_points;
  for (std::size_t i = 0; i < cluster_of_point.size(); ++i) {
    if (cluster_of_point[i] >= 0 && counted(i)) ++cluster_points[cluster_of_point[i]];
  }
  for (const auto& [id, points] : GroundTruthObjects(f)) {
    std::map<int, std::size_t> overlap;
    std::size_t size = 0;
    for (std::uint32_t i : points) {
      if (!counted(i)) continue;
      ++size;
      if (cluster_of_point[i] >= 0) ++overlap[cluster_of_point[i]];
    }
    double best = 0;
    for (const auto& [c, inter] : overlap) {
      const double union_size = static_cast<double>(size + cluster_points[c] - inter);
      best = std::max(best, static_cast<double>(inter) / union_size);
    }
    ++s.objects;
    s.recovered += best >= kRecoveredIoU ? 1 : 0;
    s.iou_sum += best;
    s.best_iou.emplace_back(id, best);
  }
  return s;
}

}  // namespace pointcull::bench
