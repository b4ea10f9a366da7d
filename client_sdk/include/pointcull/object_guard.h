#ifndef POINTCULL_OBJECT_GUARD_H_
#define POINTCULL_OBJECT_GUARD_H_

/// \file
/// The culler's novelty guard: counts the separate objects in a filtered frame, so a frame whose
/// count differs from the last sent frame's (an object came into view or left it) is sent whatever
/// its entropy. Scene entropy is a global measure: on the simulator's set B a shuttle coming into
/// view moves it by 0.046 nats while the robot's own motion moves it by up to 0.3 nats over a lap,
/// so no threshold that culls anything catches the shuttle. A count does.

#include <cstdint>
#include <memory>
#include <vector>

#include "pointcull/export.h"
#include "pointcull/point_cloud.h"

namespace pointcull {

struct ObjectGuardOptions {
  /// Off: the paper's entropy test alone decides.
  bool enabled = true;
  /// Kept voxels in occupied cells of this edge that touch (26-neighbours) belong to one object.
  /// Finite and > 0 (the Culler refuses others; a counter given a zero or NaN link counts nothing).
  float link_m = 0.03F;
  /// Smaller pieces (sensor points, summed over their voxels) are not counted: sensor noise and
  /// glimpses at the image border come and go without anything entering.
  std::uint32_t min_points = 100;
  /// Frames with more kept voxels are left to the entropy test alone: that is a room, not a
  /// workspace of a few objects (office1: 33,338 voxels, where counting costs about 0.8 ms, half
  /// the rest of the decision, and its count of separate pieces says little); a tabletop is 1-5
  /// thousand.
  std::uint32_t max_voxels = 16384;
};

/// Reusable counter (keeps its buffers between frames). Thread-safety: one per thread.
class POINTCULL_EXPORT ObjectCounter {
 public:
  explicit ObjectCounter(const ObjectGuardOptions& options = {});
  ~ObjectCounter();
  ObjectCounter(ObjectCounter&&) noexcept;
  ObjectCounter& operator=(ObjectCounter&&) noexcept;

  /// Objects in `voxels` (a filtered frame: one point per kept voxel, non-finite points skipped),
  /// where `voxel_points[i]` is how many sensor points voxel i holds (another size: one each).
  std::uint32_t Count(const PointCloud& voxels, const std::vector<std::uint32_t>& voxel_points);

 private:
  struct Buffers;
  ObjectGuardOptions options_;
  std::unique_ptr<Buffers> buffers_;
};

}  // namespace pointcull

#endif  // POINTCULL_OBJECT_GUARD_H_
