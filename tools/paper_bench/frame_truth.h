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

/// A result object further than this from every true object's centroid matches none.
inline constexpr float kMaxMatchDistanceM = 0.15F;

struct TrueObject {
  int id = 0;
  std::string label;  // the class name, as the default model names labels
  std::array<float, 3> centroid{};
  /// At least kMinVisiblePixels in range: its label is scored. A smaller glimpse is not scored but
  /// is still there: a result object on it is no phantom.
  bool scored = true;
};

/// The objects in `frame` (any pixel in range), with their centroids over the pixels in range.
std::vector<TrueObject> ObjectsInFrame(const sim::Scene& scene, const sim::SimFrame& frame);

/// A result's objects matched onto the true objects of the frame it was computed on: the bench's
/// one matching rule, behind accuracy, phantoms and the per-object share alike. Each result object
/// goes to the nearest true object within kMaxMatchDistanceM of its centroid; when several land on
/// one, the one with the most points gives that object its label.
struct ResultMatch {
  static constexpr int kNoObject = -1;
  std::map<int, std::string> labels;  // true object id -> the label it carries
  std::vector<int> object_of;         // per result object: its true object's id, or kNoObject
  /// Result objects that match no true object. Whatever their label: one the classifier calls
  /// "unknown" (label_id -1, an empty label) is still a phantom when nothing is there.
  std::size_t phantoms = 0;
};
ResultMatch MatchResult(const std::vector<TrueObject>& truth, const std::vector<ObjectLabel>& result);

/// Object id -> label the server gave it: MatchResult(truth, result).labels.
std::map<int, std::string> LabelsByObject(const std::vector<TrueObject>& truth,
                                          const std::vector<ObjectLabel>& result);

/// How the labels in effect at a capture (the match of the latest transmitted frame's result, made
/// on that frame's truth) score against the captured frame's objects.
struct FrameScore {
  std::size_t true_objects = 0;    // scored objects in the captured frame
  std::size_t labelled_right = 0;  // of them, those carrying their true label among those in effect
  std::size_t phantoms = 0;        // the in-effect result's objects that matched no true object
  /// The paper's criterion: every object in the frame carries its true label.
  bool correct() const { return labelled_right == true_objects; }
};
FrameScore ScoreFrame(const std::vector<TrueObject>& truth, const ResultMatch& in_effect);

/// The paper's criterion: every object in the frame carries its true label among `in_effect`.
bool AllLabelled(const std::vector<TrueObject>& truth, const std::map<int, std::string>& in_effect);

}  // namespace pointcull::paper_bench

#endif  // POINTCULL_TOOLS_PAPER_BENCH_FRAME_TRUTH_H_
