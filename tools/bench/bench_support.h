#ifndef POINTCULL_TOOLS_BENCH_BENCH_SUPPORT_H_
#define POINTCULL_TOOLS_BENCH_BENCH_SUPPORT_H_

// Small helpers shared by the bench tools: data directory, timing statistics, table printing.

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <string>
#include <vector>

namespace pointcull::bench {

/// --data DIR, else $POINTCULL_DATA_DIR, else ../shared/data.
inline std::string DataDir(const std::string& from_flag) {
  if (!from_flag.empty()) return from_flag;
  if (const char* env = std::getenv("POINTCULL_DATA_DIR"); env != nullptr && *env) return env;
  return "../shared/data";
}

inline double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(pos);
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (v[hi] - v[lo]) * (pos - static_cast<double>(lo));
}

/// "a,b,,c" -> {"a", "b", "c"}: a comma-separated flag value.
inline std::vector<std::string> SplitList(const std::string& s) {
  std::vector<std::string> parts;
  std::string::size_type at = 0;
  while (at <= s.size()) {
    const auto comma = std::min(s.find(',', at), s.size());
    if (comma > at) parts.push_back(s.substr(at, comma - at));
    at = comma + 1;
  }
  return parts;
}

/// The real VGA frames (under the data directory's real/) the decision's speed is judged on: two
/// tabletops and a whole room.
inline const std::vector<std::string> kVgaFrames = {"milk_cartoon_all_small_clorox.pcd",
                                                    "table_scene_mug_stereo_textured.pcd", "office1.pcd"};

inline double MsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace pointcull::bench

#endif  // POINTCULL_TOOLS_BENCH_BENCH_SUPPORT_H_
