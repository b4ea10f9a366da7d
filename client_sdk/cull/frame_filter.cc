#include "pointcull/frame_filter.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <string>

#include "lane4.h"
#include "plane_fit.h"
#include "point_runs.h"
#include "pointcull_internal/micros.h"
#include "provisional_voxels.h"
#include "vector_clones.h"
#include "voxel_accumulator.h"
#include "voxel_block_grid.h"

namespace pointcull {
namespace {

using detail::Broadcast;
using detail::F4;
using detail::I4;
using detail::LaneBits;
using detail::VoxelAccumulator;

// a / d for a voxel's colour sums, by multiplying with ceil(2^40 / d) for the counts voxels have:
// exact while a * d < 2^40 (here a < 2^20 and d < 2^12), and three divisions per kept voxel were a
// tenth of a room's decision. Larger counts divide.
class ExactDivision {
 public:
  static const ExactDivision& Table() {
    static const ExactDivision table;
    return table;
  }
  std::uint32_t operator()(std::uint32_t a, std::uint32_t d) const {
    return d < kTabled ? static_cast<std::uint32_t>((std::uint64_t{a} * multiplier_[d]) >> kShift) : a / d;
  }

 private:
  static constexpr std::uint32_t kTabled = 4096;
  static constexpr int kShift = 40;
  ExactDivision() {
    for (std::uint32_t d = 1; d < kTabled; ++d) multiplier_[d] = ((std::uint64_t{1} << kShift) + d - 1) / d;
  }
  std::array<std::uint64_t, kTabled> multiplier_{};
};

enum class VoxelFate : std::uint8_t { kKept, kOutlier, kPlane };
static_assert(static_cast<int>(VoxelFate::kKept) == 0, "fates are or-ed into kKept");

// The per-voxel passes are written with masks, not branches: which voxels are outliers, on the
// plane or kept follows no pattern in voxel order, and compilers turn a conditional add into a
// branch mispredicted on every other voxel.
std::uint32_t MaskIf(bool b) { return 0U - static_cast<std::uint32_t>(b); }

// Points in order of depth (z), in slabs: a counting sort into `indices` (stable, so neighbouring
// pixels of a slab stay neighbours, which the binning's runs feed on).
constexpr std::uint32_t kMaxSlabs = 1U << 14;  // 164 m at 1 cm voxels
constexpr std::uint32_t kSkipped = 0xFFFFFFFFU;

struct NearestFirstOrder {
  std::vector<std::uint32_t> indices;
  std::vector<std::uint32_t> slab_start;  // into indices; one more than slabs
  std::vector<std::uint32_t> cursor;
  std::vector<std::uint32_t> slab_of_point;
};

// Sorts the points to bin by depth into `order`: slabs `slab` thick from z = 0; nearer points share
// the first, and the last holds everything beyond kMaxSlabs slabs (a hostile frame's coordinates may
// be anything finite), so one pass sorts. The caller bins slab by slab and stops at its budget (no
// callback: the binning loop's running sums must stay in registers, which a closure handed to
// another function would prevent).
void SortNearestFirst(const PointCloud& frame, bool range, float zmin, float zmax, float slab,
                      NearestFirstOrder& order, std::uint32_t& finite) {
  const std::size_t n = frame.points.size();
  order.slab_of_point.resize(n);
  std::uint32_t* slab_of = order.slab_of_point.data();
  order.slab_start.assign(kMaxSlabs + 1, 0);
  std::uint32_t* count = order.slab_start.data() + 1;
  const float inv = 1.0F / slab, last = static_cast<float>(kMaxSlabs - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const float z = frame.points[i].z;
    slab_of[i] = kSkipped;
    if (z != z) continue;
    ++finite;
    if (range ? !(z >= zmin && z <= zmax) : !std::isfinite(z)) continue;
    // NaN-safe (a degenerate voxel edge makes 0 * inf): anything not above 0 is the first slab.
    const float q = z * inv;
    const auto s = static_cast<std::uint32_t>(q >= last ? last : (q > 0.0F ? q : 0.0F));
    slab_of[i] = s;
    ++count[s];
  }
  for (std::uint32_t s = 0; s < kMaxSlabs; ++s) order.slab_start[s + 1] += order.slab_start[s];
  const std::uint32_t total = order.slab_start[kMaxSlabs];
  order.indices.resize(total);
  order.cursor.assign(order.slab_start.begin(), order.slab_start.end() - 1);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t s = slab_of[i];
    if (s != kSkipped) order.indices[order.cursor[s]++] = static_cast<std::uint32_t>(i);
  }
}

struct VoxelOfRun {
  std::uint32_t index;
  bool is_new;  // opened by this run: its sums start from zero
};

// The binning's second pass over a chunk's runs: each run with a voxel gets the voxel
// voxel_of(packed key, the run's first point, its points) gives it (and whether the run opened it)
// and adds its sums there; runs without get none. Keeps each run's packed key and voxel (the next
// row's guesses, the points' voxels). Returns the points in runs with a voxel.
template <typename VoxelOf>
[[gnu::always_inline]] inline std::uint32_t AddRuns(detail::PointRuns& runs, std::size_t run_count,
                                                   VoxelAccumulator* acc, VoxelOf voxel_of) {
  constexpr std::uint64_t kNoVoxel = ~0ULL;
  std::uint64_t* packed_of_run = runs.packed_key.data();
  std::uint32_t* voxel_of_run = runs.voxel.data();
  packed_of_run[0] = kNoVoxel;
  voxel_of_run[0] = detail::VoxelBlockGrid::kNotFound;
  const I4* key_of_run = runs.key.data();
  const F4* sum_of_run = runs.sum.data();
  const I4* colour_of_run = runs.colour.data();
  const std::uint32_t* end_of_run = runs.end.data();
  const I4 invalid = Broadcast(detail::kInvalidLane);
  const VoxelAccumulator zero{};
  std::uint32_t in_voxels = 0;
  for (std::size_t r = 1; r <= run_count; ++r) {
    const I4 k = key_of_run[r];
    if (LaneBits(k == invalid) != 0) {
      packed_of_run[r] = kNoVoxel;
      voxel_of_run[r] = detail::VoxelBlockGrid::kNotFound;
      continue;
    }
    const std::uint64_t key = detail::PackOffsetVoxelKey(static_cast<std::uint32_t>(k[0]), static_cast<std::uint32_t>(k[1]),
                                                         static_cast<std::uint32_t>(k[2]));
    const std::uint32_t begin = end_of_run[r - 1], points_in_run = end_of_run[r] - begin;
    in_voxels += points_in_run;
    const VoxelOfRun voxel = voxel_of(key, begin, points_in_run);
    packed_of_run[r] = key;
    voxel_of_run[r] = voxel.index;
    // A new voxel's sums start from a zero kept at hand, not from its slot: the slot holds an
    // earlier frame's sums (nothing is cleared between frames) and is seldom in cache. The address
    // is picked with a mask (as a conditional, compilers branch on it, mispredicted on every other
    // run: whether a run opens a voxel is a coin toss).
    const std::uintptr_t pick_zero = 0 - static_cast<std::uintptr_t>(voxel.is_new);
    const std::uintptr_t from = (reinterpret_cast<std::uintptr_t>(&zero) & pick_zero) |
                                (reinterpret_cast<std::uintptr_t>(&acc[voxel.index]) & ~pick_zero);
    VoxelAccumulator a = *reinterpret_cast<const VoxelAccumulator*>(from);
    const I4 c = colour_of_run[r];
    a.sum += sum_of_run[r];
    a.sr += static_cast<std::uint32_t>(c[0]);
    a.sg += static_cast<std::uint32_t>(c[1]);
    a.sb += static_cast<std::uint32_t>(c[2]);
    a.count += points_in_run;
    acc[voxel.index] = a;
  }
  return in_voxels;
}

// AddRuns with provisional voxels: the voxel of the pixel above the run's first or last pixel
// (`above`: the row above's runs, or none), else a new one numbered `ids`; chosen without a branch
// (whether the row above holds it is a coin toss), the key written either way (a voxel found above
// has that key already).
POINTCULL_VECTOR_CLONES std::uint32_t AddRunsToProvisionalVoxels(detail::PointRuns& runs, std::size_t run_count,
                                                                 const detail::PointRuns& above,
                                                                 VoxelAccumulator* acc,
                                                                 std::uint64_t* provisional_key, std::size_t& ids) {
  const std::uint32_t* run_above = above.run_of_point.data();
  const std::uint64_t* packed_above = above.packed_key.data();
  const std::uint32_t* voxel_above = above.voxel.data();
  auto next = static_cast<std::uint32_t>(ids);
  const std::uint32_t in_voxels =
      AddRuns(runs, run_count, acc, [&](std::uint64_t key, std::uint32_t begin, std::uint32_t points) {
        const std::uint32_t above_first = run_above[begin], above_last = run_above[begin + points - 1];
        const std::uint32_t first_hit = MaskIf(packed_above[above_first] == key);
        const std::uint32_t last_hit = MaskIf(packed_above[above_last] == key) & ~first_hit;
        const std::uint32_t index = (voxel_above[above_first] & first_hit) | (voxel_above[above_last] & last_hit) |
                                    (next & ~(first_hit | last_hit));
        next += (first_hit | last_hit) + 1U;  // + 0 for a hit (all ones), + 1 for a new voxel
        provisional_key[index] = key;
        return VoxelOfRun{index, (first_hit | last_hit) == 0};
      });
  ids = next;
  return in_voxels;
}

}  // namespace

Status ValidateFilterOptions(const FilterOptions& o) {
  auto bad = [](const std::string& what) { return Status(ErrorCode::kInvalidArgument, what); };
  if (!(o.voxel_size_m > 0.0005F && o.voxel_size_m < 10.0F)) return bad("voxel_size_m out of range");
  if (o.range_enabled && !(o.min_range_m >= 0 && o.max_range_m > o.min_range_m)) {
    return bad("range must satisfy 0 <= min_range_m < max_range_m");
  }
  if (o.plane_enabled && !(o.plane_distance_m > 0 && o.plane_iterations > 0 &&
                           o.plane_sample_voxels >= 3 && o.plane_min_fraction >= 0 &&
                           o.plane_min_fraction <= 1)) {
    return bad("plane options out of range");
  }
  return Status();
}

// Hidden: the public class is exported, and its members with it, but not its implementation.
struct __attribute__((visibility("hidden"))) FrameFilter::Impl {
  FilterOptions options;
  detail::VoxelBlockGrid voxels;
  // The voxels' sums, indices [0, voxel_count) once binned; sized ahead (a chunk's runs can each add
  // a voxel) so that adding a run needs no branch on whether its voxel is new. While binning, ids
  // counts the voxels opened so far: provisional ones (provisional_voxels.h), or with exact_voxels
  // (the nearest-first budget, which must count voxels as it goes) the block grid's.
  std::vector<VoxelAccumulator> acc;
  std::size_t ids = 0, voxel_count = 0;
  bool exact_voxels = false;
  std::vector<std::uint64_t> provisional_key;
  detail::ProvisionalMergeScratch merge;
  std::vector<std::uint32_t> final_voxel_of;
  std::vector<std::uint32_t> block_of_voxel;  // exact_voxels only
  std::vector<std::uint32_t> block_counts;
  std::vector<std::uint32_t> cell_points;  // points in each voxel's 4x4x4 block (the outlier cell)
  std::vector<VoxelFate> fate;
  std::vector<std::uint8_t> on_plane;
  std::vector<std::uint32_t> voxel_of_point;
  std::vector<detail::WeightedPoint> centroids;
  std::vector<std::uint32_t> output_of_voxel;
  std::vector<std::uint32_t> kept_voxel;
  NearestFirstOrder nearest_first;

  struct BinCounts {
    std::uint32_t finite = 0, in_range = 0;
  };
  // An organized frame is binned a row at a time; other points (and rows longer than kChunk) in
  // pieces of kChunk.
  static constexpr std::size_t kChunk = detail::PointRuns::kMaxChunk;
  // This row's runs and the row above's: the pixels above a run's ends are the best guesses for its
  // voxel after the pixel to its left (which the run already is).
  detail::PointRuns runs_now, runs_above;

  void Bin(const PointCloud& frame, bool record_points, FilterStats& stats);
  void BinPoints(const PointCloud& frame, const std::uint32_t* order, std::size_t first, std::size_t last,
                 bool record_points, BinCounts& counts);
  void RemoveOutliers(FilterStats& stats);
  void RemovePlane(FilterStats& stats);
};

// Bins points [first, last) of `frame` (through `order` when given, else in place; at most kChunk),
// in two passes. The first finds the runs of neighbouring points in one voxel and their sums
// (point_runs.h). The second finds each run's voxel once (the one above it in runs_above, which
// holds an organized frame's row above and nothing otherwise, or a new provisional voxel; with
// exact_voxels the block grid's) and adds its sums. A run never crosses a call: a row's end or a
// chunk's splits it, which only costs a voxel.
void FrameFilter::Impl::BinPoints(const PointCloud& frame, const std::uint32_t* order, std::size_t first,
                                  std::size_t last, bool record_points, BinCounts& counts) {
  const std::size_t count = last - first;
  auto point_index = [&](std::size_t j) { return order != nullptr ? order[first + j] : first + j; };
  detail::PointRuns& runs = runs_now;
  std::uint32_t finite = 0, in_range = 0;
  const std::size_t points_after = order == nullptr ? frame.points.size() - last : 0;  // in place: the next row
  const std::size_t run =
      detail::FindPointRuns(frame.points.data(), order, first, count, points_after, options, runs, finite);
  counts.finite += finite;

  // Every run can add a voxel: room for all of them, so adding a run needs no branch on whether
  // its voxel is new (a new voxel's sums start from zero, not from its slot: AddRuns).
  if (ids + run + 1 > acc.size()) {
    acc.resize(std::max<std::size_t>(2 * acc.size(), ids + run + 1));
    block_of_voxel.resize(acc.size());
    provisional_key.resize(acc.size());
  }
  if (exact_voxels) {
    in_range = AddRuns(runs, run, acc.data(), [&](std::uint64_t key, std::uint32_t, std::uint32_t) {
      std::uint32_t block = 0;
      bool inserted = false;
      const std::uint32_t index = voxels.FindOrInsert(key, inserted, block);
      block_of_voxel[index] = block;
      return VoxelOfRun{index, inserted};
    });
  } else {
    in_range = AddRunsToProvisionalVoxels(runs, run, runs_above, acc.data(), provisional_key.data(), ids);
  }
  counts.in_range += in_range;
  if (exact_voxels) ids = voxels.voxels();
  if (record_points) {
    const std::uint32_t* run_of = runs.run_of_point.data();
    const std::uint32_t* voxel_of_run = runs.voxel.data();
    for (std::size_t j = 0; j < count; ++j) voxel_of_point[point_index(j)] = voxel_of_run[run_of[j]];
  }
}

void FrameFilter::Impl::Bin(const PointCloud& frame, bool record_points, FilterStats& stats) {
  const bool range = options.range_enabled;
  const float zmin = options.min_range_m, zmax = options.max_range_m;
  const std::uint32_t budget = options.max_voxels;
  const std::size_t n = frame.points.size();
  exact_voxels = budget != 0 && n > budget;
  voxels.Clear();
  ids = 0;
  if (record_points) voxel_of_point.assign(frame.points.size(), detail::VoxelIndexMap::kNotFound);
  const std::size_t width = frame.IsOrganized() ? frame.width : 0;
  BinCounts counts;
  if (!exact_voxels) {
    // Row by row, the row above as a guess; a row longer than kChunk (or an unorganized frame) in
    // pieces of kChunk, without it.
    const bool rows = width != 0 && width <= kChunk;
    const std::size_t step = rows ? width : kChunk;
    runs_above.run_of_point.assign(kChunk + 9, 0);
    runs_above.packed_key[0] = ~0ULL;
    for (std::size_t first = 0; first < n; first += step) {
      BinPoints(frame, nullptr, first, std::min(n, first + step), record_points, counts);
      if (rows) std::swap(runs_now, runs_above);
    }
  } else {
    // Nearest first, slab by slab, until the voxels reach the budget at the end of a slab; the
    // points of the farther slabs are counted in stats.beyond_budget_points.
    const float slab = 4.0F * options.voxel_size_m;
    NearestFirstOrder& order = nearest_first;
    std::uint32_t sorted_finite = 0;
    SortNearestFirst(frame, range, zmin, zmax, slab, order, sorted_finite);
    const std::uint32_t total = order.slab_start[kMaxSlabs];
    for (std::uint32_t s = 0; s < kMaxSlabs; ++s) {
      const std::uint32_t end = order.slab_start[s + 1];
      if (end == order.slab_start[s]) continue;
      for (std::uint32_t first = order.slab_start[s]; first < end; first += kChunk) {
        BinPoints(frame, order.indices.data(), first, std::min<std::size_t>(end, first + kChunk), record_points,
                  counts);
      }
      if (voxels.voxels() >= budget && end < total) {
        stats.beyond_budget_points = total - end;
        stats.budget_depth_m = slab * static_cast<float>(s + 1);
        break;
      }
    }
    counts.finite = sorted_finite;  // the sort saw every point; the slabs only the binned ones
  }
  const std::uint32_t finite = counts.finite, in_range = counts.in_range;
  stats.finite_points = finite;
  stats.in_range_points = in_range;
  if (exact_voxels) {
    voxel_count = ids;
    block_counts.assign(voxels.blocks(), 0);
    for (std::size_t v = 0; v < voxel_count; ++v) block_counts[block_of_voxel[v]] += acc[v].count;
    cell_points.resize(voxel_count);
    for (std::size_t v = 0; v < voxel_count; ++v) cell_points[v] = block_counts[block_of_voxel[v]];
  } else {
    voxel_count = detail::MergeProvisionalVoxels({provisional_key.data(), ids}, {acc.data(), ids}, merge, cell_points,
                                                 record_points ? &final_voxel_of : nullptr);
    if (record_points) {
      for (std::uint32_t& v : voxel_of_point) v = v == detail::VoxelIndexMap::kNotFound ? v : final_voxel_of[v];
    }
  }
  fate.assign(voxel_count, VoxelFate::kKept);
  centroids.resize(voxel_count);
  for (std::size_t v = 0; v < voxel_count; ++v) {
    const VoxelAccumulator& a = acc[v];
    const F4 mean = a.sum * (1.0F / static_cast<float>(a.count));
    centroids[v] = detail::WeightedPoint{mean[0], mean[1], mean[2], a.count};
  }
}

// Outliers also leave the plane's candidates: their centroids' weight becomes 0.
void FrameFilter::Impl::RemoveOutliers(FilterStats& stats) {
  std::uint64_t outlier_points = 0;
  for (std::size_t v = 0; v < voxel_count; ++v) {  // every fate is kKept here
    const std::uint32_t outlier = MaskIf(cell_points[v] < options.outlier_min_points);
    fate[v] = static_cast<VoxelFate>(outlier & static_cast<std::uint32_t>(VoxelFate::kOutlier));
    outlier_points += acc[v].count & outlier;
    centroids[v].weight &= ~outlier;
  }
  stats.outlier_points = static_cast<std::uint32_t>(outlier_points);
}

void FrameFilter::Impl::RemovePlane(FilterStats& stats) {
  const std::vector<detail::WeightedPoint>& candidates = centroids;  // outliers have weight 0
  // Every binned point is in one voxel: the candidates hold all but the outliers' points.
  const std::uint64_t candidate_points = std::uint64_t{stats.in_range_points} - stats.outlier_points;
  detail::PlaneFitOptions fit;
  fit.distance = options.plane_distance_m;
  fit.iterations = options.plane_iterations;
  fit.sample_size = options.plane_sample_voxels;
  fit.seed = options.plane_seed;
  const auto plane = detail::FitDominantPlane(candidates, fit);
  if (!plane) return;
  const auto& pl = *plane;
  // One pass for which voxels lie on the plane and how many points they hold (an outlier has
  // weight 0); the fates change only when the plane is taken.
  on_plane.resize(voxel_count);
  std::uint64_t inlier_points = 0;
  for (std::size_t v = 0; v < voxel_count; ++v) {
    const detail::WeightedPoint& c = candidates[v];
    const std::uint32_t in = MaskIf(std::abs(pl[0] * c.x + pl[1] * c.y + pl[2] * c.z + pl[3]) <= fit.distance);
    on_plane[v] = static_cast<std::uint8_t>(in & MaskIf(c.weight > 0) & 1U);
    inlier_points += c.weight & in;
  }
  if (candidate_points == 0 || inlier_points < options.plane_min_points ||
      static_cast<double>(inlier_points) < options.plane_min_fraction * static_cast<double>(candidate_points)) {
    return;
  }
  stats.plane_found = true;
  stats.plane = pl;
  stats.plane_points = static_cast<std::uint32_t>(inlier_points);
  for (std::size_t v = 0; v < voxel_count; ++v) {  // a voxel on the plane is no outlier: kKept so far
    const auto plane_fate = static_cast<std::uint32_t>(VoxelFate::kPlane) * on_plane[v];
    fate[v] = static_cast<VoxelFate>(static_cast<std::uint32_t>(fate[v]) | plane_fate);
  }
}

FrameFilter::FrameFilter(const FilterOptions& options) : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
}
FrameFilter::~FrameFilter() = default;
FrameFilter::FrameFilter(FrameFilter&&) noexcept = default;
FrameFilter& FrameFilter::operator=(FrameFilter&&) noexcept = default;

const FilterOptions& FrameFilter::options() const { return impl_->options; }

void FrameFilter::Apply(const PointCloud& frame, FilteredFrame& out,
                        std::vector<std::uint8_t>* kept_mask,
                        std::vector<std::uint32_t>* point_to_output) {
  Impl& s = *impl_;
  out.stats = FilterStats{};
  out.stats.input_points = static_cast<std::uint32_t>(frame.points.size());
  using Clock = std::chrono::steady_clock;
  using detail::MicrosSince;
  auto t = Clock::now();
  const bool per_point = kept_mask != nullptr || point_to_output != nullptr;
  s.Bin(frame, per_point, out.stats);
  out.stats.bin_us = MicrosSince(t);
  t = Clock::now();
  if (s.options.outlier_enabled) s.RemoveOutliers(out.stats);
  out.stats.outlier_us = MicrosSince(t);
  t = Clock::now();
  if (s.options.plane_enabled) s.RemovePlane(out.stats);
  out.stats.plane_us = MicrosSince(t);
  t = Clock::now();

  // The kept voxels are listed first, without a branch on the fates (plane and objects interleave
  // in voxel order, so a branch would be mispredicted on every other voxel), then written.
  const std::size_t voxels = s.voxel_count;
  s.kept_voxel.resize(voxels);
  std::size_t kept = 0;
  for (std::size_t v = 0; v < voxels; ++v) {
    s.kept_voxel[kept] = static_cast<std::uint32_t>(v);
    kept += static_cast<std::size_t>(s.fate[v] == VoxelFate::kKept);
  }
  out.cloud.points.resize(kept);
  out.voxel_counts.resize(kept);
  std::uint64_t kept_points = 0;
  const ExactDivision& divide = ExactDivision::Table();
  for (std::size_t k = 0; k < kept; ++k) {
    const std::uint32_t v = s.kept_voxel[k];
    const VoxelAccumulator& a = s.acc[v];
    const detail::WeightedPoint& c = s.centroids[v];
    const std::uint32_t half = a.count / 2;  // round the mean colour
    out.cloud.points[k] = PointXYZRGB{c.x, c.y, c.z, static_cast<std::uint8_t>(divide(a.sr + half, a.count)),
                                      static_cast<std::uint8_t>(divide(a.sg + half, a.count)),
                                      static_cast<std::uint8_t>(divide(a.sb + half, a.count)), 255};
    out.voxel_counts[k] = a.count;
    kept_points += a.count;
  }
  out.stats.kept_points = static_cast<std::uint32_t>(kept_points);
  if (per_point) {
    s.output_of_voxel.assign(voxels, kDropped);
    for (std::size_t k = 0; k < kept; ++k) s.output_of_voxel[s.kept_voxel[k]] = static_cast<std::uint32_t>(k);
  }
  out.stats.kept_voxels = static_cast<std::uint32_t>(out.voxel_counts.size());
  out.cloud.width = out.stats.kept_voxels;
  out.cloud.height = 1;
  out.stats.output_us = MicrosSince(t);

  if (per_point) {
    if (kept_mask != nullptr) kept_mask->assign(frame.points.size(), 0);
    if (point_to_output != nullptr) point_to_output->assign(frame.points.size(), kDropped);
    for (std::size_t i = 0; i < frame.points.size(); ++i) {
      const std::uint32_t v = s.voxel_of_point[i];
      if (v == detail::VoxelBlockGrid::kNotFound || s.fate[v] != VoxelFate::kKept) continue;
      if (kept_mask != nullptr) (*kept_mask)[i] = 1;
      if (point_to_output != nullptr) (*point_to_output)[i] = s.output_of_voxel[v];
    }
  }
}

}  // namespace pointcull
