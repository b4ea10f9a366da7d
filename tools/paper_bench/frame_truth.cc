#include "paper_bench/frame_truth.h"

#include <cmath>
#include <limits>

#include "pointcull/frame_filter.h"

namespace pointcull::paper_bench {

std::vector<TrueObject> ObjectsInFrame(const sim::Scene& scene, const sim::SimFrame& frame) {
  const FilterOptions range;  // the SDK's default range cut
  std::map<int, std::array<double, 4>> sums;  // x, y, z, count
  for (std::size_t i = 0; i < frame.cloud.points.size(); ++i) {
    const std::uint16_t id = frame.object_id[i];
    if (id == 0 || id == sim::kNoHit) continue;
    const PointXYZRGB& p = frame.cloud.points[i];
    if (!p.IsFinite() || p.z < range.min_range_m || p.z > range.max_range_m) continue;
    auto& s = sums[id];
    s[0] += p.x, s[1] += p.y, s[2] += p.z, s[3] += 1;
  }
  std::vector<TrueObject> out;
  for (const sim::SceneObject& o : scene.objects) {
    const auto it = sums.find(o.id);
    if (it == sums.end() || it->second[3] < kMinVisiblePixels) continue;
    const auto& s = it->second;
    out.push_back(TrueObject{o.id, sim::ClassName(o.model.cls),
                             {static_cast<float>(s[0] / s[3]), static_cast<float>(s[1] / s[3]),
                              static_cast<float>(s[2] / s[3])}});
  }
  return out;
}

std::map<int, std::string> LabelsByObject(const std::vector<TrueObject>& truth,
                                          const std::vector<ObjectLabel>& result) {
  constexpr float kMaxDistance = 0.15F;
  std::map<int, std::pair<std::uint32_t, std::string>> best;  // id -> (points, label)
  for (const ObjectLabel& o : result) {
    const TrueObject* nearest = nullptr;
    float nearest_d = std::numeric_limits<float>::infinity();
    for (const TrueObject& t : truth) {
      const float d = std::hypot(o.centroid[0] - t.centroid[0], o.centroid[1] - t.centroid[1],
                                 o.centroid[2] - t.centroid[2]);
      if (d < nearest_d) nearest_d = d, nearest = &t;
    }
    if (nearest == nullptr || nearest_d > kMaxDistance) continue;
    auto& slot = best[nearest->id];
    if (o.point_count > slot.first) slot = {o.point_count, o.label};
  }
  std::map<int, std::string> labels;
  for (const auto& [id, entry] : best) labels[id] = entry.second;
  return labels;
}

bool AllLabelled(const std::vector<TrueObject>& truth, const std::map<int, std::string>& in_effect) {
  for (const TrueObject& t : truth) {
    const auto it = in_effect.find(t.id);
    if (it == in_effect.end() || it->second != t.label) return false;
  }
  return true;
}

}  // namespace pointcull::paper_bench
