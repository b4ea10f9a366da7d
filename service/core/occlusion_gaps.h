#ifndef POINTCULL_SERVICE_CORE_OCCLUSION_GAPS_H_
#define POINTCULL_SERVICE_CORE_OCCLUSION_GAPS_H_

// Surfaces cut in two by something in front of them. On a cluttered table an object is often seen
// in pieces that do not touch: a box's top above a tin standing before it, its side to the tin's
// left. The patch graph has no contact between the pieces, so the convexity test never sees them,
// and each piece comes back as an object of its own (a phantom, and a label from a fragment).
//
// The sensor tells us why they do not touch: every line of sight into the gap between the pieces
// ends on a nearer surface. Two patches of different segments that lie close, whose gap is hidden
// that way, may be treated as touching; whether they then belong together is still the convexity
// test's call (convexity_segmenter.h). A gap over empty space (the table between two objects, which
// the robot removed) or in front of a farther surface is seen, and keeps the pieces apart.
//
// The surface in front must be a third one: an object standing before another that it half hides
// has a gap to it that the object itself hides.
//
// Points are in the sensor's frame (origin at the sensor, z along its axis), as robots send them.

#include <array>
#include <cstdint>
#include <functional>
#include <span>
#include <utility>
#include <vector>

#include "core/surface_patches.h"

namespace pointcull::service {

/// What the sensor sees first along each direction the frame's points are seen in: a depth image
/// in the tangent plane z = 1, cells of a fixed angular size, each holding the nearest point's depth
/// and its owner (a segment). Thread-safety: immutable once built.
class SightLines {
 public:
  /// `cell` is the image's cell edge in tangent units (about radians near the axis); `owner` has
  /// one entry per point.
  SightLines(std::span<const PointXYZRGB> points, std::span<const std::uint32_t> owner, float cell);

  /// Whether the sensor sees, on the line of sight to `p` (or one cell beside it, so the voxel
  /// grid's gaps between samples do not count as seen), a surface at least `margin` metres nearer
  /// that belongs to neither `a` nor `b`. A point behind the sensor or outside the image is not.
  bool HiddenByAnother(const std::array<float, 3>& p, float margin, std::uint32_t a, std::uint32_t b) const;

  /// Whether the sensor sees a surface nearer than `depth` metres that is not `owner`'s, within
  /// `angle` (tangent units) of the line of sight to `p`, one cell more.
  bool AnotherNearerAround(const std::array<float, 3>& p, float angle, float depth, std::uint32_t owner) const;

 private:
  float cell_ = 0, u0_ = 0, v0_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<float> nearest_;  // row-major, +inf where no point falls
  std::vector<std::uint32_t> owner_;
};

struct OcclusionGapOptions {
  /// Largest gap between two patches' nearest points that may be an occlusion; 0: none is.
  float max_gap_m = 0.15F;
  /// How much nearer than the gap a surface must be to hide it.
  float depth_margin_m = 0.03F;
  /// The depth image's cell edge, tangent units.
  float sight_cell = 0.004F;
};

/// Pairs (a < b) of patches in different segments (`segment_of_patch`) for which `connects(a, b)`
/// holds, that do not touch (no contact in the graph), lie at most max_gap_m apart, and whose gap
/// (its points every half `step_m`, and the point midway between the patches' centroids) is hidden
/// from the sensor throughout by other segments: an object that itself stands before the one it
/// half hides is no reason to join the two. Only patches beside a nearer segment's edge (seen
/// within their radius and a sample's reach, nearer by the margin) are paired. No pair is looked
/// for between segments that the pairs already found join (directly or through others): joining
/// them is all a caller can do with a pair.
/// Thread-safety: pure function (when `connects` is).
std::vector<std::pair<std::uint32_t, std::uint32_t>> PatchesAcrossOcclusions(
    std::span<const PointXYZRGB> points, const PatchGraph& graph, std::span<const std::uint32_t> segment_of_patch,
    float step_m, const OcclusionGapOptions& options,
    const std::function<bool(std::uint32_t, std::uint32_t)>& connects);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_OCCLUSION_GAPS_H_
