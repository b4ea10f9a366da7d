#ifndef POINTCULL_TOOLS_PAPER_BENCH_POLICY_RUN_H_
#define POINTCULL_TOOLS_PAPER_BENCH_POLICY_RUN_H_

// One policy over one captured sequence, through the real stack: SDK session (culler, codec) ->
// gRPC -> server (pipeline, Algorithm 2) -> threshold updates back to the SDK.

#include <functional>
#include <string>
#include <vector>

#include "pointcull/point_cloud.h"
#include "paper_bench/frame_truth.h"
#include "paper_bench/policies.h"

namespace pointcull::paper_bench {

struct CapturedFrame {
  std::string name;  // "A/7", or the PCD file name in a replay
  PointCloud cloud;
  bool has_truth = false;         // a replay of recorded frames has none
  std::vector<TrueObject> truth;  // the objects in the frame
};

struct FrameRecord {
  double entropy = 0;    // NaN when the frame never reached the SDK (uniform's skipped frames)
  double threshold = 0;  // the threshold the culler's decision used
  bool sent = false;
  bool answered = false;   // its result came back without a frame error
  bool correct = false;    // every object in it carries its true label among those in effect
  // Against the frame's truth (zero in a replay): its objects, those of them carrying their true
  // label among those in effect, and the in-effect result's objects that match no true object.
  std::size_t true_objects = 0, labelled_right = 0, phantoms = 0;
  std::uint64_t raw_bytes = 0;
  std::uint64_t wire_bytes = 0;
  std::vector<std::string> labels;  // the result's labels, for sent frames
};

struct PolicyRun {
  Policy policy = Policy::kSendAll;
  std::vector<FrameRecord> frames;
  std::size_t sent = 0, correct = 0, errors = 0;
  std::size_t true_objects = 0, labelled_right = 0, phantoms = 0;  // sums of the frames' figures
  std::uint64_t raw_bytes = 0, raw_bytes_not_sent = 0, wire_bytes = 0;
  double final_threshold = 0;
};

struct RunSettings {
  std::string target;  // host:port of a pointcull-server
  std::string robot_id;
  double initial_threshold = 0.02;
  ObjectGuardOptions object_guard;   // for Policy::kPaperLoop (the others run without one)
  std::vector<bool> uniform_choice;  // for Policy::kUniform
  /// Called after each frame with (frames done, total).
  std::function<void(std::size_t, std::size_t)> progress;
};

/// Runs `policy` over `frames`, one session, each frame answered (or failed) before the next is
/// captured, so a run is deterministic. Fails only when the session cannot start.
Result<PolicyRun> RunPolicy(const std::vector<CapturedFrame>& frames, Policy policy, const RunSettings& settings);

}  // namespace pointcull::paper_bench

#endif  // POINTCULL_TOOLS_PAPER_BENCH_POLICY_RUN_H_
