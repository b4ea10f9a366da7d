#ifndef POINTCULL_TOOLS_PAPER_BENCH_FRAME_TRUTH_H_
#define POINTCULL_TOOLS_PAPER_BENCH_FRAME_TRUTH_H_

// What the paper's accuracy needs from a simulated frame: which objects are in it, where (camera
// coordinates, like the server's results) and what they are; and how a result's objects map onto
// them.

#include <array>
#include <map>
#include <string>
#include <vector>

#include "pointcull/session.h"
#include "sim/renderer.h"
#include "sim/scene.h"

namespace pointcull::paper_bench {

/// An object counts as in the frame when at least this many of its pixels have a depth inside the
/// SDK filter's default range: smaller glimpses (an edge at the image border) are below what the
/// server's clusters can hold.
inline constexpr std::uint32_t kMinVisiblePixels = 1000;

struct TrueObject {
  int id = 0;
  std::string label;  // the class name, as the default model names labels
  std::array<float, 3> centroid{};
};

/// The objects in `frame`, with their centroids over the pixels in range.
std::vector<TrueObject> ObjectsInFrame(const sim::Scene& scene, const sim::SimFrame& frame);

/// Object id -> label the server gave it: each result object goes to the nearest true object
/// within 15 cm of its centroid; when several land on one, the one with the most points wins.
std::map<int, std::string> LabelsByObject(const std::vector<TrueObject>& truth,
                                          const std::vector<ObjectLabel>& result);

/// The paper's criterion: every object in the frame carries its true label among `in_effect`.
bool AllLabelled(const std::vector<TrueObject>& truth, const std::map<int, std::string>& in_effect);

}  // namespace pointcull::paper_bench

#endif  // POINTCULL_TOOLS_PAPER_BENCH_FRAME_TRUTH_H_
