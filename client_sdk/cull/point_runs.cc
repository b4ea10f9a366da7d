#include "point_runs.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "pointcull_internal/voxel_index_map.h"
#include "vector_clones.h"

namespace pointcull::detail {
// (In an anonymous namespace: GCC gives a cloned function's resolver default visibility, which would
// export it from the library.)
namespace {

// In two steps. First which points have a depth in range, branch-free, so it vectorises (NaN fails
// both comparisons; without a range cut every finite depth passes and the grid test rejects
// infinities). Then, eight points at a time where any has one (NaN areas and the far room go by
// in one step), each point's voxel key, whether it starts a run, and the run's running sums,
// storing every point's run entry unconditionally: the last store of a run is its whole.
// Written once for points in place and points through an order (the nearest-first budget), and
// compiled for each: the per-point test of which it is cost the in-place loop a tenth on arm64.
template <bool kInOrder>
[[gnu::always_inline]] inline std::size_t FindRuns(const PointXYZRGB* points, const std::uint32_t* order,
                                                   std::size_t first, std::size_t count, std::size_t points_after,
                                                   const FilterOptions& options, PointRuns& runs,
                                                   std::uint32_t& finite_points) {
  const bool range = options.range_enabled;
  const float zmin = options.min_range_m, zmax = options.max_range_m;
  auto point_index = [&](std::size_t j) -> std::size_t {
    if constexpr (kInOrder) {
      return order[first + j];
    } else {
      return first + j;
    }
  };
  // The next chunk's points (in place: the frame's next row) asked for while this one's are worked
  // on, the two cache lines of a group of eight as the group is reached: the hardware's own
  // prefetch keeps up while the memory is idle, not while a busy host shares it (then 3-19 % of the
  // decision, measured call by call against the code without it; no change on an idle one).
  auto fetch_next = [&](std::size_t j) {
    if constexpr (!kInOrder) {
      if (j < points_after) __builtin_prefetch(&points[first + count + j]);
      if (j + 4 < points_after) __builtin_prefetch(&points[first + count + j + 4]);
    }
  };
  const float lo = range ? zmin : -std::numeric_limits<float>::infinity();
  const float hi = range ? zmax : std::numeric_limits<float>::infinity();
  std::uint8_t* depth_ok = runs.depth_ok.data();
  std::uint32_t finite = 0;
  for (std::size_t j = 0; j < count; ++j) {
    const float z = points[point_index(j)].z;
    finite += z == z ? 1U : 0U;  // else no depth: the driver's NaN pixel
    depth_ok[j] = static_cast<std::uint8_t>((z >= lo) & (z <= hi));
  }
  std::fill(depth_ok + count, depth_ok + count + 8, std::uint8_t{0});

  // A voxel's key is the coordinate times (1 / voxel size) in double precision, offset by
  // kVoxelKeyOffset and truncated: every in-grid coordinate is positive after the offset, so
  // truncation is floor, and double keeps the boundaries exact after it (those of PCL's octree on
  // the same grid; a float would blur them by 1/8 voxel). The grid test is made on the float
  // coordinates, within two voxels of the packed key's reach; NaN and infinities fail it. A lane off
  // the grid or out of range is kInvalidLane, which no offset key is.
  // (A voxel size ValidateFilterOptions refuses may reach a FrameFilter built directly: 0 or NaN
  // would make the reciprocal infinite or NaN, and 0 * inf a NaN to convert. Its grid test then
  // passes nothing, or only points at exactly 0, and a zero scale keeps every conversion defined.)
  const double reciprocal = 1.0 / static_cast<double>(options.voxel_size_m);
  const double inv = std::isfinite(reciprocal) ? reciprocal : 0.0;
  const double offset = kVoxelKeyOffset;
  // Both tests at once, lane by lane: x and y within the grid, z within the grid and the range, and
  // lane 3 (zeroed) always.
  const float reach = static_cast<float>(kVoxelKeyOffset - 2) * options.voxel_size_m;
  const F4 lower{-reach, -reach, std::max(lo, -reach), -1.0F}, upper{reach, reach, std::min(hi, reach), 1.0F};
  const I4 xyz_lanes{-1, -1, -1, 0};
  const I4 invalid = Broadcast(kInvalidLane);
  const I8 xyz_pair_lanes = __builtin_shufflevector(xyz_lanes, xyz_lanes, 0, 1, 2, 3, 4, 5, 6, 7);
  const I8 invalid_pair = __builtin_shufflevector(invalid, invalid, 0, 1, 2, 3, 4, 5, 6, 7);
  const F8 lower_pair = __builtin_shufflevector(lower, lower, 0, 1, 2, 3, 4, 5, 6, 7);
  const F8 upper_pair = __builtin_shufflevector(upper, upper, 0, 1, 2, 3, 4, 5, 6, 7);
  I4* key_of_run = runs.key.data();
  F4* sum_of_run = runs.sum.data();
  I4* colour_of_run = runs.colour.data();
  std::uint32_t* end_of_run = runs.end.data();
  std::uint32_t* run_of = runs.run_of_point.data();
  key_of_run[0] = invalid;
  end_of_run[0] = 0;
  std::size_t run = 0;
  I4 last_key = invalid;
  F4 sum{};
  I4 colour{};
  for (std::size_t j = 0; j < count;) {
    std::uint64_t eight;
    std::memcpy(&eight, depth_ok + j, sizeof eight);
    if (eight == 0) {  // eight points without a voxel, and the groups of eight after them that have none
      run += LaneBits(last_key == invalid) != 0xF ? 1U : 0U;
      last_key = invalid;
      key_of_run[run] = invalid;
      const auto this_run = static_cast<std::uint32_t>(run);
      do {
        fetch_next(j);
        for (std::size_t k = 0; k < 8; ++k) run_of[j + k] = this_run;
        j += 8;
        if (j >= count) break;
        std::memcpy(&eight, depth_ok + j, sizeof eight);
      } while (eight == 0);
      j = std::min(j, count);
      end_of_run[run] = static_cast<std::uint32_t>(j);
      continue;
    }
    // The eight points' keys first, two points at a time (most of a point's work, and two fill a
    // register where AVX is on: a tenth off this pass in the AVX2 clones); an odd point at a
    // chunk's end is paired with itself. Lanes not ok are zeroed before the conversion, so that
    // every conversion is in range.
    fetch_next(j);
    const std::size_t stop = std::min(j + 8, count);
    I4 keys[8];
    for (std::size_t k = j; k < stop; k += 2) {
      const std::size_t second_point = k + 1 < stop ? k + 1 : k;
      const I4 a = LoadLanes(&points[point_index(k)]), b = LoadLanes(&points[point_index(second_point)]);
      const F8 xyz = reinterpret_cast<F8>(__builtin_shufflevector(a, b, 0, 1, 2, 3, 4, 5, 6, 7) & xyz_pair_lanes);
      const I8 ok = (xyz >= lower_pair) & (xyz <= upper_pair);
      const F8 safe = reinterpret_cast<F8>(reinterpret_cast<I8>(xyz) & ok);
      const D4 first = __builtin_convertvector(__builtin_shufflevector(safe, safe, 0, 1, 2, 3), D4) * inv + offset;
      const D4 second = __builtin_convertvector(__builtin_shufflevector(safe, safe, 4, 5, 6, 7), D4) * inv + offset;
      const I8 key = __builtin_shufflevector(__builtin_convertvector(first, I4), __builtin_convertvector(second, I4),
                                             0, 1, 2, 3, 4, 5, 6, 7);
      const I8 chosen = ok != 0 ? key : invalid_pair;
      std::memcpy(&keys[k - j], &chosen, sizeof chosen);  // k - j is even: at most keys[6], keys[7]
    }
    for (const std::size_t group = j; j < stop; ++j) {
      const I4 point = LoadLanes(&points[point_index(j)]);
      const F4 xyz = reinterpret_cast<F4>(point & xyz_lanes);
      const I4 key = keys[j - group];
      const I4 keep = AllLanesEqual(key, last_key);  // the run goes on: keep its sums
      run += static_cast<std::size_t>(1 + keep[0]);
      last_key = key;
      sum = reinterpret_cast<F4>(reinterpret_cast<I4>(sum) & keep) + xyz;
      colour = (colour & keep) + ColourLanes(point);
      key_of_run[run] = key;
      sum_of_run[run] = sum;
      colour_of_run[run] = colour;
      end_of_run[run] = static_cast<std::uint32_t>(j + 1);
      run_of[j] = static_cast<std::uint32_t>(run);
    }
  }
  finite_points += finite;
  return run;
}

POINTCULL_VECTOR_CLONES std::size_t FindRunsInPlace(const PointXYZRGB* points, std::size_t first, std::size_t count,
                                                    std::size_t points_after, const FilterOptions& options,
                                                    PointRuns& runs, std::uint32_t& finite) {
  return FindRuns<false>(points, nullptr, first, count, points_after, options, runs, finite);
}

POINTCULL_VECTOR_CLONES std::size_t FindRunsInOrder(const PointXYZRGB* points, const std::uint32_t* order,
                                                    std::size_t first, std::size_t count, const FilterOptions& options,
                                                    PointRuns& runs, std::uint32_t& finite) {
  return FindRuns<true>(points, order, first, count, 0, options, runs, finite);
}

}  // namespace

std::size_t FindPointRuns(const PointXYZRGB* points, const std::uint32_t* order, std::size_t first,
                          std::size_t count, std::size_t points_after, const FilterOptions& options, PointRuns& runs,
                          std::uint32_t& finite) {
  return order != nullptr ? FindRunsInOrder(points, order, first, count, options, runs, finite)
                          : FindRunsInPlace(points, first, count, points_after, options, runs, finite);
}

}  // namespace pointcull::detail
