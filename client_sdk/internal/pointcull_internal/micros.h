#ifndef POINTCULL_INTERNAL_MICROS_H_
#define POINTCULL_INTERNAL_MICROS_H_

// Not public API: the stage timers shared by the SDK and the service.

#include <algorithm>
#include <chrono>
#include <cstdint>

namespace pointcull::detail {

/// Microseconds from `a` to `b`, clamped to [0, 2^32).
inline std::uint32_t MicrosBetween(std::chrono::steady_clock::time_point a,
                                   std::chrono::steady_clock::time_point b) {
  const auto us = std::chrono::duration_cast<std::chrono::microseconds>(b - a).count();
  return static_cast<std::uint32_t>(std::clamp<long long>(us, 0, UINT32_MAX));
}

inline std::uint32_t MicrosSince(std::chrono::steady_clock::time_point start) {
  return MicrosBetween(start, std::chrono::steady_clock::now());
}

}  // namespace pointcull::detail

#endif  // POINTCULL_INTERNAL_MICROS_H_
