#include "pointcull/scene_entropy.h"

#include <array>
#include <cmath>
#include <numbers>

namespace pointcull {
namespace {

// d log d for the counts most voxels have (a room's voxels hold a few points each, and a log per
// voxel was a tenth of the decision there); the same std::log, so the same sum bit for bit.
constexpr std::uint32_t kTabled = 1024;
const std::array<double, kTabled>& DLogDTable() {
  static const std::array<double, kTabled> table = [] {
    std::array<double, kTabled> t{};
    for (std::uint32_t d = 1; d < kTabled; ++d) t[d] = static_cast<double>(d) * std::log(static_cast<double>(d));
    return t;
  }();
  return table;
}

}  // namespace

double SceneEntropy(std::span<const std::uint32_t> voxel_counts, LogBase base, bool parallel) {
  const std::int64_t n = static_cast<std::int64_t>(voxel_counts.size());
  const std::uint32_t* counts = voxel_counts.data();
  // H = -sum p log p with p = d/T  ==  log T - (1/T) sum d log d: one log per voxel, not two.
  const std::array<double, kTabled>& dlogd = DLogDTable();
  double total = 0.0;
  double weighted = 0.0;
#pragma omp parallel for reduction(+ : total, weighted) if (parallel) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const std::uint32_t c = counts[i];
    const double d = c;
    if (c > 0) {
      total += d;
      weighted += c < kTabled ? dlogd[c] : d * std::log(d);
    }
  }
  if (total <= 0) return 0.0;
  double h = std::log(total) - weighted / total;
  if (h < 0) h = 0;  // rounding on a single voxel
  return base == LogBase::kBits ? h / std::numbers::ln2 : h;
}

}  // namespace pointcull
