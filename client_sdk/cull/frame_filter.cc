#include "pointcull/frame_filter.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>

#include "plane_fit.h"
#include "pointcull_internal/micros.h"
#include "voxel_block_grid.h"

namespace pointcull {
namespace {

struct VoxelAccumulator {
  std::uint32_t count;
  float sx, sy, sz;
  std::uint32_t sr, sg, sb;

  void Add(const PointXYZRGB& p) {
    ++count;
    sx += p.x, sy += p.y, sz += p.z;
    sr += p.r, sg += p.g, sb += p.b;
  }
  void Add(const VoxelAccumulator& o) {
    count += o.count;
    sx += o.sx, sy += o.sy, sz += o.sz;
    sr += o.sr, sg += o.sg, sb += o.sb;
  }
};

enum class VoxelFate : std::uint8_t { kKept, kOutlier, kPlane };

// Points in order of depth (z), in slabs: a counting sort into `indices` (stable, so neighbouring
// pixels of a slab stay neighbours, which the binning's runs feed on).
struct NearestFirstOrder {
  std::vector<std::uint32_t> indices;
  std::vector<std::uint32_t> slab_start;  // into indices; one more than slabs
  std::vector<std::uint32_t> cursor;
  std::vector<std::uint32_t> slab_of_point;
};

// Bins points through `bin` slab by slab, nearest first, until `voxels()` reaches `budget` at the
// end of a slab; the points of the farther slabs are counted in stats.beyond_budget_points. Slabs
// are `slab` thick from z = 0; nearer points share the first, and the last holds everything beyond
// kMaxSlabs slabs (a hostile frame's coordinates may be anything finite), so one pass sorts.
template <class BinPoint, class VoxelCount>
void BinNearestFirst(const PointCloud& frame, std::uint32_t budget, bool range, float zmin, float zmax,
                     float slab, NearestFirstOrder& order, std::uint32_t& finite, FilterStats& stats,
                     BinPoint bin, VoxelCount voxels) {
  constexpr std::uint32_t kMaxSlabs = 1U << 14;  // 164 m at 1 cm voxels
  constexpr std::uint32_t kSkipped = 0xFFFFFFFFU;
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
  for (std::uint32_t s = 0; s < kMaxSlabs; ++s) {
    const std::uint32_t end = order.slab_start[s + 1];
    if (end == order.slab_start[s]) continue;
    for (std::uint32_t k = order.slab_start[s]; k < end; ++k) bin(order.indices[k]);
    if (voxels() >= budget && end < total) {
      stats.beyond_budget_points = total - end;
      stats.budget_depth_m = slab * static_cast<float>(s + 1);
      return;
    }
  }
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

struct FrameFilter::Impl {
  FilterOptions options;
  detail::VoxelBlockGrid voxels;
  std::vector<VoxelAccumulator> acc;
  std::vector<std::uint32_t> block_counts;    // points per block (the outlier cell)
  std::vector<std::uint32_t> block_of_voxel;
  std::vector<VoxelFate> fate;
  std::vector<std::uint32_t> voxel_of_point;
  std::vector<detail::WeightedPoint> centroids;
  std::vector<std::uint32_t> output_of_voxel;
  struct RowEntry {
    std::uint64_t key;
    std::uint32_t index;
  };
  std::vector<RowEntry> above;
  NearestFirstOrder nearest_first;

  void Bin(const PointCloud& frame, bool record_points, FilterStats& stats);
  void RemoveOutliers(FilterStats& stats);
  void RemovePlane(FilterStats& stats);
};

void FrameFilter::Impl::Bin(const PointCloud& frame, bool record_points, FilterStats& stats) {
  const bool range = options.range_enabled;
  const float zmin = options.min_range_m, zmax = options.max_range_m;
  voxels.Clear();
  acc.clear();
  block_counts.clear();
  block_of_voxel.clear();
  if (record_points) voxel_of_point.assign(frame.points.size(), detail::VoxelIndexMap::kNotFound);
  std::uint64_t last_key = ~0ULL;
  std::uint32_t last_index = 0;
  // Organized frames: the voxel of the pixel above is the next best guess after the pixel to the
  // left, and checking it avoids most hash probes (cache misses on large tables).
  const std::size_t width = frame.IsOrganized() ? frame.width : 0;
  above.assign(width, RowEntry{~0ULL, 0});
  VoxelAccumulator run{};
  auto flush = [&] {
    if (run.count == 0) return;
    block_counts[block_of_voxel[last_index]] += run.count;
    acc[last_index].Add(run);
    run = VoxelAccumulator{};
  };
  std::uint32_t finite = 0, in_range = 0;
  const std::size_t n = frame.points.size();
  // Offsetting by kVoxelKeyOffset makes every in-grid coordinate positive, so truncation is floor
  // and one comparison per axis rejects NaN, infinities and points off the grid alike. Double keeps
  // the voxel boundaries exact after the offset (a float would blur them by 1/8 voxel).
  const double inv_d = 1.0 / static_cast<double>(options.voxel_size_m);
  const double offset = detail::kVoxelKeyOffset;
  const double grid_max = 2.0 * detail::kVoxelKeyOffset - 1.0;
  // One point into its voxel; `column` is its pixel's column in an organized frame.
  auto bin_point = [&](std::size_t i, std::size_t column) {
    const PointXYZRGB& p = frame.points[i];
    const double fx = p.x * inv_d + offset, fy = p.y * inv_d + offset, fz = p.z * inv_d + offset;
    if (!(fx >= 1.0 && fx < grid_max && fy >= 1.0 && fy < grid_max && fz >= 1.0 && fz < grid_max)) {
      return;
    }
    ++in_range;
    const auto ox = static_cast<std::uint32_t>(fx), oy = static_cast<std::uint32_t>(fy),
               oz = static_cast<std::uint32_t>(fz);
    const std::uint64_t key = detail::PackOffsetVoxelKey(ox, oy, oz);
    // Neighbouring pixels of an organized frame mostly share a voxel: they are summed in registers
    // and flushed to the voxel's accumulator when the voxel changes, so neither the hash nor a
    // store-to-load dependency through memory is paid per point.
    if (key != last_key) {
      flush();
      if (width != 0 && above[column].key == key) {
        last_index = above[column].index;
      } else {
        bool inserted = false;
        std::uint32_t block = 0;
        last_index = voxels.FindOrInsert(ox, oy, oz, inserted, block);
        if (inserted) {
          acc.push_back(VoxelAccumulator{});
          block_of_voxel.push_back(block);
          if (block >= block_counts.size()) block_counts.resize(block + 1, 0);
        }
      }
      last_key = key;
    }
    if (width != 0) above[column] = RowEntry{key, last_index};
    run.Add(p);
    if (record_points) voxel_of_point[i] = last_index;
  };
  const std::uint32_t budget = options.max_voxels;
  if (budget == 0 || n <= budget) {
    std::size_t column = 0;
    for (std::size_t i = 0; i < n; ++i, ++column) {
      if (column == width) column = 0;
      const float z = frame.points[i].z;
      if (z != z) continue;  // no depth: the driver's NaN pixel
      ++finite;
      if (range && !(z >= zmin && z <= zmax)) continue;
      bin_point(i, column);
    }
  } else {
    BinNearestFirst(frame, budget, range, zmin, zmax, 4.0F * options.voxel_size_m, nearest_first, finite, stats,
                    [&](std::size_t i) { bin_point(i, width != 0 ? i % width : 0); },
                    [&] { return voxels.voxels(); });
  }
  flush();
  stats.finite_points = finite;
  stats.in_range_points = in_range;
  fate.assign(acc.size(), VoxelFate::kKept);
  centroids.resize(acc.size());
  for (std::size_t v = 0; v < acc.size(); ++v) {
    const VoxelAccumulator& a = acc[v];
    const float k = 1.0F / static_cast<float>(a.count);
    centroids[v] = detail::WeightedPoint{a.sx * k, a.sy * k, a.sz * k, a.count};
  }
}

void FrameFilter::Impl::RemoveOutliers(FilterStats& stats) {
  for (std::size_t v = 0; v < acc.size(); ++v) {
    if (block_counts[block_of_voxel[v]] < options.outlier_min_points) {
      fate[v] = VoxelFate::kOutlier;
      stats.outlier_points += acc[v].count;
    }
  }
}

void FrameFilter::Impl::RemovePlane(FilterStats& stats) {
  std::vector<detail::WeightedPoint>& candidates = centroids;  // outliers are skipped by weight 0
  std::uint64_t candidate_points = 0;
  for (std::size_t v = 0; v < acc.size(); ++v) {
    if (fate[v] == VoxelFate::kOutlier) {
      candidates[v].weight = 0;
    } else {
      candidate_points += candidates[v].weight;
    }
  }
  detail::PlaneFitOptions fit;
  fit.distance = options.plane_distance_m;
  fit.iterations = options.plane_iterations;
  fit.sample_size = options.plane_sample_voxels;
  fit.seed = options.plane_seed;
  const auto plane = detail::FitDominantPlane(candidates, fit);
  if (!plane) return;
  const auto& pl = *plane;
  std::uint64_t inlier_points = 0;
  for (std::size_t v = 0; v < acc.size(); ++v) {
    const detail::WeightedPoint& c = candidates[v];
    if (c.weight > 0 && std::abs(pl[0] * c.x + pl[1] * c.y + pl[2] * c.z + pl[3]) <= fit.distance) {
      inlier_points += c.weight;
    }
  }
  if (candidate_points == 0 || inlier_points < options.plane_min_points ||
      static_cast<double>(inlier_points) < options.plane_min_fraction * static_cast<double>(candidate_points)) {
    return;
  }
  stats.plane_found = true;
  stats.plane = pl;
  for (std::size_t v = 0; v < acc.size(); ++v) {
    const detail::WeightedPoint& c = candidates[v];
    if (c.weight > 0 && std::abs(pl[0] * c.x + pl[1] * c.y + pl[2] * c.z + pl[3]) <= fit.distance) {
      fate[v] = VoxelFate::kPlane;
      stats.plane_points += acc[v].count;
    }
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

  out.cloud.points.clear();
  out.voxel_counts.clear();
  out.cloud.points.reserve(s.acc.size());
  out.voxel_counts.reserve(s.acc.size());
  if (per_point) s.output_of_voxel.assign(s.acc.size(), kDropped);
  for (std::size_t v = 0; v < s.acc.size(); ++v) {
    if (s.fate[v] != VoxelFate::kKept) continue;
    if (per_point) s.output_of_voxel[v] = static_cast<std::uint32_t>(out.cloud.points.size());
    const VoxelAccumulator& a = s.acc[v];
    const detail::WeightedPoint& c = s.centroids[v];
    const std::uint32_t half = a.count / 2;  // round the mean colour
    out.cloud.points.push_back(PointXYZRGB{c.x, c.y, c.z,
                                           static_cast<std::uint8_t>((a.sr + half) / a.count),
                                           static_cast<std::uint8_t>((a.sg + half) / a.count),
                                           static_cast<std::uint8_t>((a.sb + half) / a.count), 255});
    out.voxel_counts.push_back(a.count);
    out.stats.kept_points += a.count;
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
