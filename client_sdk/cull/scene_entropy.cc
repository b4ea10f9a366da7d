#include "pointcull/scene_entropy.h"

#include <cmath>
#include <numbers>

namespace pointcull {

double SceneEntropy(std::span<const std::uint32_t> voxel_counts, LogBase base, bool parallel) {
  const std::int64_t n = static_cast<std::int64_t>(voxel_counts.size());
  const std::uint32_t* counts = voxel_counts.data();
  // H = -sum p log p with p = d/T  ==  log T - (1/T) sum d log d: one log per voxel, not two.
  double total = 0.0;
  double weighted = 0.0;
#pragma omp parallel for reduction(+ : total, weighted) if (parallel) schedule(static)
  for (std::int64_t i = 0; i < n; ++i) {
    const double d = counts[i];
    if (d > 0) {
      total += d;
      weighted += d * std::log(d);
    }
  }
  if (total <= 0) return 0.0;
  double h = std::log(total) - weighted / total;
  if (h < 0) h = 0;  // rounding on a single voxel
  return base == LogBase::kBits ? h / std::numbers::ln2 : h;
}

}  // namespace pointcull
