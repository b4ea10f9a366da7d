#ifndef POINTCULL_SERVICE_CORE_RIM_MERGE_H_
#define POINTCULL_SERVICE_CORE_RIM_MERGE_H_

// Joins the pieces of one hollow object (bowl, pot, mug) that Euclidean clustering returns apart.
//
// Why: seen from above and in front, a bowl shows the outside of its near wall and the inside of
// its far wall. They meet only at the rim's left and right ends, where the sensor looks along the
// wall and returns nothing, and at the bottom, which the near wall hides: on the real mOSD scenes
// the two walls lie 2-12 cm apart and come back as two clusters of about equal size. Their rims,
// though, are one circle at one height above the table. Pieces are joined when the points at the
// top of each (within rim_band_m of its highest point above the support plane) lie at the same
// height and, together, on one circle whose radius each piece's rim alone also finds: two mugs side
// by side give two circles, boxes' top edges give lines (a huge radius), neither is joined.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "pointcull/point_cloud.h"

namespace pointcull::service {

struct RimMergeOptions {
  bool enabled = true;
  float rim_band_m = 0.01F;             // the rim: points this close below a piece's highest point
  float max_top_difference_m = 0.02F;   // the two rims' heights above the plane
  float max_rms_m = 0.005F;             // circle fit residual of the two rims together
  float max_radius_m = 0.15F;           // largest rim taken for one object's
  float max_radius_disagreement = 0.25F;  // each rim's own radius vs the joint one, relative
  std::uint32_t min_rim_points = 5;
};

/// A circle in the support plane's 2D coordinates and its fit residual.
struct RimCircle {
  double centre_u = 0, centre_v = 0, radius = 0, rms = 0;
  bool valid = false;
};

/// Least-squares circle through 2D points (algebraic fit); invalid for fewer than 3 points or
/// collinear ones.
RimCircle FitCircle(std::span<const std::array<double, 2>> points);

/// Merges clusters (point index lists into `points`) in place as described above; `plane` is
/// a x + b y + c z + d = 0 with a unit normal, heights are measured toward the sensor at the origin.
/// Returns the number of merges. Clusters stay sorted largest first.
std::size_t MergeClustersSharingARim(std::span<const PointXYZRGB> points, const std::array<float, 4>& plane,
                                     const RimMergeOptions& options,
                                     std::vector<std::vector<std::uint32_t>>& clusters);

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_RIM_MERGE_H_
