#ifndef POINTCULL_SERVICE_CORE_TRACKER_H_
#define POINTCULL_SERVICE_CORE_TRACKER_H_

// Per-session tracking by descriptor (the paper's Eq. 6): each cluster's match is the previous
// frame's cluster with the smallest log-Euclidean distance.
//
// Two uses of that match, deliberately different:
//  * Algorithm 2 takes the plain argmin over the previous frame's clusters, ungated, exactly as the
//    paper writes it (a previous frame with no clusters means no match, and no threshold step).
//  * Track ids are only inherited within `gate_distance`, one-to-one (closest pairs first): a
//    cluster with no plausible match starts a new track. A track whose object is not seen is kept
//    for `memory_frames` frames so a brief occlusion does not renumber it, then dropped.

#include <cstdint>
#include <vector>

#include "core/spd_log.h"

namespace pointcull::service {

struct TrackerOptions {
  double gate_distance = 4.0;
  int memory_frames = 3;
};

struct Observation {
  LogVector descriptor{};
  int label_id = -1;
};

struct TrackResult {
  std::uint32_t track_id = 0;
  /// Algorithm 2's match in the previous frame (ungated); label_id of that cluster.
  bool has_match = false;
  int match_label_id = -1;
  double match_distance = 0;
};

/// Thread-safety: not thread-safe; one per session (a session's frames are processed in order).
class Tracker {
 public:
  explicit Tracker(const TrackerOptions& options = {}) : options_(options) {}

  std::vector<TrackResult> Update(const std::vector<Observation>& clusters);
  std::size_t live_tracks() const { return tracks_.size(); }

 private:
  struct Track {
    std::uint32_t id;
    LogVector descriptor;
    int label_id;
    int missed;
  };
  TrackerOptions options_;
  std::vector<Observation> previous_;  // the last frame's clusters, for Algorithm 2
  std::vector<Track> tracks_;
  std::uint32_t next_id_ = 1;
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_TRACKER_H_
