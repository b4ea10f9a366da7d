#ifndef POINTCULL_FRAME_FILTER_H_
#define POINTCULL_FRAME_FILTER_H_

/// \file
/// The robot-side frame filter: range cut, outlier removal, dominant plane removal (RANSAC) and
/// downsampling into a world-aligned voxel grid, in one pass over the frame plus passes over its
/// voxels. Its voxel point counts feed SceneEntropy().
///
/// Why not stock PCL: PassThrough -> StatisticalOutlierRemoval -> SACSegmentation -> VoxelGrid takes
/// 290-780 ms on a VGA frame (SOR alone 285-610 ms). This filter bins the frame once into 1 cm
/// voxels and does the rest on the voxels (~10-60 k instead of ~250 k points): outliers are voxels
/// in sparsely populated 4x4x4-voxel blocks, and RANSAC scores plane hypotheses on a voxel sample.

#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "pointcull/export.h"
#include "pointcull/point_cloud.h"
#include "pointcull/status.h"

namespace pointcull {

struct FilterOptions {
  /// Keep points with min_range_m <= z <= max_range_m (depth along the optical axis).
  bool range_enabled = true;
  float min_range_m = 0.8F;
  float max_range_m = 3.5F;

  /// A voxel is an outlier when the world-aligned block of 4x4x4 voxels it lies in holds fewer than
  /// outlier_min_points points: isolated flying pixels and speckle.
  bool outlier_enabled = true;
  std::uint32_t outlier_min_points = 8;

  /// Dominant plane removal: voxels whose centroid lies within plane_distance_m of the best RANSAC
  /// plane are removed, when that plane holds at least plane_min_fraction of the points.
  bool plane_enabled = true;
  float plane_distance_m = 0.015F;
  int plane_iterations = 150;
  std::uint32_t plane_sample_voxels = 3000;
  float plane_min_fraction = 0.05F;
  /// ... and at least this many points (a server re-checking a frame the robot already cleaned
  /// sets it so that an object's face is never taken for the floor).
  std::uint32_t plane_min_points = 0;
  std::uint64_t plane_seed = 0x5eed;

  /// Edge of the world-aligned voxels (origin at 0), metres. Also the entropy grid.
  float voxel_size_m = 0.01F;

  /// A bound on the work, the nearest voxels first: points are binned in order of depth (z), in
  /// slabs four voxel edges thick, and binning stops after the first slab that brings the voxels to
  /// this many; the deeper points are left out (FilterStats::beyond_budget_points). That last slab
  /// may add any number past it (a wall facing the sensor lies in one), so a caller needing an exact
  /// count trims after (the server does). 0: no bound. A robot may bound its own cost with it; the
  /// server bounds the frames that arrive unfiltered.
  std::uint32_t max_voxels = 0;
};

/// Validates options: sizes positive, range ordered, etc.
POINTCULL_EXPORT Status ValidateFilterOptions(const FilterOptions& options);

struct FilterStats {
  std::uint32_t input_points = 0;
  std::uint32_t finite_points = 0;  ///< points with a depth (z not NaN)
  std::uint32_t in_range_points = 0;
  std::uint32_t outlier_points = 0;
  std::uint32_t plane_points = 0;
  std::uint32_t kept_points = 0;  ///< points in kept voxels (the entropy's d_t)
  std::uint32_t kept_voxels = 0;
  /// In range but beyond FilterOptions::max_voxels: deeper than budget_depth_m (z), not binned (nor
  /// counted in in_range_points).
  std::uint32_t beyond_budget_points = 0;
  float budget_depth_m = 0;  ///< where the voxel budget stopped binning; 0 when it did not
  bool plane_found = false;
  /// a x + b y + c z + d = 0 with (a, b, c) unit length; zeros when no plane was found.
  std::array<float, 4> plane{};
  /// Microseconds per stage: binning (range cut + voxelization), outliers, plane, output.
  std::uint32_t bin_us = 0, outlier_us = 0, plane_us = 0, output_us = 0;
};

/// What survives the filter: one point per kept voxel (centroid, mean colour) and its point count.
struct FilteredFrame {
  PointCloud cloud;
  std::vector<std::uint32_t> voxel_counts;  ///< same order as cloud.points
  FilterStats stats;
};

/// Reusable filter: keeps its buffers between frames so steady-state filtering does not allocate.
/// Thread-safety: not thread-safe; use one FrameFilter per thread.
class POINTCULL_EXPORT FrameFilter {
 public:
  explicit FrameFilter(const FilterOptions& options = {});
  ~FrameFilter();
  FrameFilter(FrameFilter&&) noexcept;
  FrameFilter& operator=(FrameFilter&&) noexcept;

  /// Filters `frame` (organized or not; NaN points are skipped) into `out`. When `kept_mask` is
  /// given it receives one flag per input point: 1 when the point ended in a kept voxel. When
  /// `point_to_output` is given it receives, per input point, the index of its voxel's point in
  /// out.cloud, or kDropped.
  static constexpr std::uint32_t kDropped = 0xFFFFFFFFU;
  void Apply(const PointCloud& frame, FilteredFrame& out,
             std::vector<std::uint8_t>* kept_mask = nullptr,
             std::vector<std::uint32_t>* point_to_output = nullptr);

  const FilterOptions& options() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace pointcull

#endif  // POINTCULL_FRAME_FILTER_H_
