#ifndef POINTCULL_SERVICE_CORE_BASE_BAND_MERGE_H_
#define POINTCULL_SERVICE_CORE_BASE_BAND_MERGE_H_

// Joins an object's base, come back as a thin segment of its own, to the object standing on it.
//
// Why: the robot's filter removes everything within its plane cut (1.5 cm) of the table, so what
// is left of an object's lowest part is a band a centimetre or two tall just above the cut, and
// where the band is parted from the rest (the crease of a rounded or bevelled base, mixed pixels
// along the silhouette's bottom) it is returned as an object of its own: on the simulator's
// cluttered set most phantom objects (results where there is no object) were such bands, 20-25 cm
// wide and 1-1.5 cm tall, each lying within the footprint of the object above it. A segment that
// lies wholly within band_top_m of the plane and, seen from above the table, inside the footprint
// (convex hull of the points, widened by footprint_margin_m) of a taller segment is taken as that
// segment's base. A thin object beside another (a book by a box) lies outside its footprint and
// stays; one that thin is mostly cut away with the table anyway.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "pointcull/point_cloud.h"

namespace pointcull::service {

struct BaseBandOptions {
  bool enabled = true;
  /// A band: no point higher than this above the support plane (the SDK's plane cut, 1.5 cm, and
  /// two 1 cm voxels).
  float band_top_m = 0.035F;
  /// The footprint is widened by this much (two voxels: the band's points lie in voxels beside
  /// the ones above them).
  float footprint_margin_m = 0.02F;
  /// This share of the band's points lies in the footprint.
  float min_inside_fraction = 0.75F;
};

/// Joins bands to the taller segment they lie under (the one holding most of their points, ties to
/// the larger), in place; clusters stay sorted largest first. `plane`: a x + b y + c z + d = 0 with a
/// unit normal, heights measured toward the sensor at the origin. Returns the number of joins.
std::size_t JoinBaseBands(std::span<const PointXYZRGB> points, const std::array<float, 4>& plane,
                          const BaseBandOptions& options, std::vector<std::vector<std::uint32_t>>& clusters);

/// Convex hull of 2D points, counter-clockwise, no repeated or collinear vertices (Andrew's
/// monotone chain); the two ends when the points are collinear, the point when they are one.
std::vector<std::array<double, 2>> ConvexHull(std::vector<std::array<double, 2>> points);

/// A convex hull (ConvexHull's) seen as the lines of its edges, for testing many points against it.
class Footprint {
 public:
  explicit Footprint(std::vector<std::array<double, 2>> hull);
  /// How far `p` lies outside: the largest signed distance to an edge's line, <= 0 inside (the
  /// hull widened by d has its corners mitred); for a hull of one or two vertices (a flat face seen
  /// from above is a segment), the distance to it; infinity for no hull.
  double Outside(const std::array<double, 2>& p) const;
  /// Outside(p) <= margin, stopping at the first edge that says no.
  bool Within(const std::array<double, 2>& p, double margin) const;

 private:
  std::vector<std::array<double, 2>> hull_;
  std::vector<std::array<double, 3>> edges_;  // unit outward normal, offset
};

}  // namespace pointcull::service

#endif  // POINTCULL_SERVICE_CORE_BASE_BAND_MERGE_H_
