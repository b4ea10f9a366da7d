#include "core/tracker.h"

#include <algorithm>
#include <limits>
#include <tuple>

namespace pointcull::service {

std::vector<TrackResult> Tracker::Update(const std::vector<Observation>& clusters) {
  std::vector<TrackResult> out(clusters.size());
  // Algorithm 2's match: argmin over the previous frame, no gate.
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    double best = std::numeric_limits<double>::infinity();
    for (const Observation& p : previous_) {
      const double d = LogEuclideanDistance(clusters[i].descriptor, p.descriptor);
      if (d < best) {
        best = d;
        out[i].has_match = true;
        out[i].match_label_id = p.label_id;
        out[i].match_distance = d;
      }
    }
  }
  // Track ids: closest (cluster, track) pairs first, within the gate, one-to-one.
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    for (std::size_t t = 0; t < tracks_.size(); ++t) {
      const double d = LogEuclideanDistance(clusters[i].descriptor, tracks_[t].descriptor);
      if (d <= options_.gate_distance) pairs.emplace_back(d, i, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<bool> cluster_done(clusters.size(), false), track_done(tracks_.size(), false);
  for (const auto& [d, i, t] : pairs) {
    if (cluster_done[i] || track_done[t]) continue;
    cluster_done[i] = track_done[t] = true;
    out[i].track_id = tracks_[t].id;
    tracks_[t].descriptor = clusters[i].descriptor;
    tracks_[t].label_id = clusters[i].label_id;
    tracks_[t].missed = 0;
  }
  std::vector<Track> kept;
  for (std::size_t t = 0; t < tracks_.size(); ++t) {
    if (!track_done[t] && ++tracks_[t].missed > options_.memory_frames) continue;
    kept.push_back(tracks_[t]);
  }
  for (std::size_t i = 0; i < clusters.size(); ++i) {
    if (cluster_done[i]) continue;
    out[i].track_id = next_id_++;
    kept.push_back(Track{out[i].track_id, clusters[i].descriptor, clusters[i].label_id, 0});
  }
  tracks_ = std::move(kept);
  previous_ = clusters;
  return out;
}

}  // namespace pointcull::service
