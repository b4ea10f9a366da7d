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
    if (it == sums.end()) continue;
    const auto& s = it->second;
    out.push_back(TrueObject{o.id, sim::ClassName(o.model.cls),
                             {static_cast<float>(s[0] / s[3]), static_cast<float>(s[1] / s[3]),
                              static_cast<float>(s[2] / s[3])},
                             s[3] >= kMinVisiblePixels});
  }
  return out;
}

ResultMatch MatchResult(const std::vector<TrueObject>& truth, const std::vector<ObjectLabel>& result) {
  ResultMatch match;
  match.object_of.assign(result.size(), ResultMatch::kNoObject);
  std::map<int, std::uint32_t> points;  // true object id -> point count of the cluster labelling it
  for (std::size_t k = 0; k < result.size(); ++k) {
    const ObjectLabel& o = result[k];
    const TrueObject* nearest = nullptr;
    float nearest_d = std::numeric_limits<float>::infinity();
    for (const TrueObject& t : truth) {
      const float d = std::hypot(o.centroid[0] - t.centroid[0], o.centroid[1] - t.centroid[1],
                                 o.centroid[2] - t.centroid[2]);
      if (d < nearest_d) nearest_d = d, nearest = &t;
    }
    if (nearest == nullptr || nearest_d > kMaxMatchDistanceM) {
      // Counted whatever the label says, "unknown" included: see ResultMatch::phantoms.
      ++match.phantoms;
      continue;
    }
    match.object_of[k] = nearest->id;
    const auto [slot, first] = points.try_emplace(nearest->id, o.point_count);
    if (first || o.point_count > slot->second) {
      slot->second = o.point_count;
      match.labels[nearest->id] = o.label;
    }
  }
  return match;
}

std::map<int, std::string> LabelsByObject(const std::vector<TrueObject>& truth,
                                          const std::vector<ObjectLabel>& result) {
  return MatchResult(truth, result).labels;
}

namespace {

std::size_t CountScored(const std::vector<TrueObject>& truth) {
  std::size_t n = 0;
  for (const TrueObject& t : truth) n += t.scored ? 1 : 0;
  return n;
}

std::size_t CountLabelledRight(const std::vector<TrueObject>& truth, const std::map<int, std::string>& in_effect) {
  std::size_t right = 0;
  for (const TrueObject& t : truth) {
    if (!t.scored) continue;
    const auto it = in_effect.find(t.id);
    right += it != in_effect.end() && it->second == t.label ? 1 : 0;
  }
  return right;
}

}  // namespace

FrameScore ScoreFrame(const std::vector<TrueObject>& truth, const ResultMatch& in_effect) {
  FrameScore score;
  score.true_objects = CountScored(truth);
  score.labelled_right = CountLabelledRight(truth, in_effect.labels);
  score.phantoms = in_effect.phantoms;
  return score;
}

bool AllLabelled(const std::vector<TrueObject>& truth, const std::map<int, std::string>& in_effect) {
  return CountLabelledRight(truth, in_effect) == CountScored(truth);
}

}  // namespace pointcull::paper_bench
