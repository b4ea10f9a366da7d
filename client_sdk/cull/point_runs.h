#ifndef POINTCULL_CLIENT_SDK_CULL_POINT_RUNS_H_
#define POINTCULL_CLIENT_SDK_CULL_POINT_RUNS_H_

// The binning's first pass over a chunk of a frame (an organized frame's row, or a piece of at
// most PointRuns::kMaxChunk points): runs of neighbouring points in one voxel, each with its
// voxel's coordinates and its points' sums, found a point at a time without a branch on the data.

#include <cstdint>
#include <vector>

#include "lane4.h"
#include "pointcull/frame_filter.h"
#include "pointcull/point_cloud.h"

namespace pointcull::detail {

/// A lane of a run's key off the grid or out of range; no offset voxel coordinate is.
inline constexpr std::int32_t kInvalidLane = INT32_MIN;

/// A chunk's runs, indexed by run; run 0 is a sentinel (no voxel) that ends where the chunk starts.
/// key: the voxel's coordinates, offset by kVoxelKeyOffset (PackOffsetVoxelKey's fields; kInvalidLane
/// in a lane when the run's points have no voxel); sum: their coordinates added up (lane 3 zero);
/// colour: their colours added up (r, g, b, a); end: one past the run's last point in the chunk;
/// run_of_point: each point's run. packed_key and voxel are the second pass's (a run's packed key
/// and its voxel), kept with the rest because the next row reads them.
struct PointRuns {
  static constexpr std::size_t kMaxChunk = 4096;  // a run's colour sums stay below 2^20
  std::vector<I4> key = std::vector<I4>(kMaxChunk + 9);
  std::vector<F4> sum = std::vector<F4>(kMaxChunk + 9);
  std::vector<I4> colour = std::vector<I4>(kMaxChunk + 9);
  std::vector<std::uint32_t> end = std::vector<std::uint32_t>(kMaxChunk + 9);
  std::vector<std::uint32_t> run_of_point = std::vector<std::uint32_t>(kMaxChunk + 9);
  std::vector<std::uint64_t> packed_key = std::vector<std::uint64_t>(kMaxChunk + 9);
  std::vector<std::uint32_t> voxel = std::vector<std::uint32_t>(kMaxChunk + 9);
  std::vector<std::uint8_t> depth_ok = std::vector<std::uint8_t>(kMaxChunk + 8);  // scratch
};

/// Finds the runs of points [first, first + count) of `points` (through `order` when given, else
/// in place; count <= kMaxChunk) into `runs` with the voxel grid and range of `options`; returns
/// the number of runs (the last run's index) and adds the points with a depth to `finite`. In
/// place, the first min(count, points_after) points after the chunk (the next row) are prefetched.
std::size_t FindPointRuns(const PointXYZRGB* points, const std::uint32_t* order, std::size_t first,
                          std::size_t count, std::size_t points_after, const FilterOptions& options, PointRuns& runs,
                          std::uint32_t& finite);

}  // namespace pointcull::detail

#endif  // POINTCULL_CLIENT_SDK_CULL_POINT_RUNS_H_
