#include "paper_bench/policy_run.h"

#include <cmath>
#include <limits>
#include <map>
#include <mutex>

#include "pointcull/session.h"

namespace pointcull::paper_bench {

Result<PolicyRun> RunPolicy(const std::vector<CapturedFrame>& frames, Policy policy, const RunSettings& settings) {
  auto session = Session::Start(SessionOptionsFor(policy, settings.target, settings.robot_id, settings.initial_threshold, settings.object_guard));
  if (!session.ok()) return session.status();
  std::mutex mu;
  std::map<std::uint64_t, FrameResultInfo> results;
  (*session)->OnResult([&](const FrameResultInfo& r) {
    std::lock_guard<std::mutex> lock(mu);
    results[r.sequence] = r;
  });

  PolicyRun run;
  run.policy = policy;
  run.frames.resize(frames.size());
  ResultMatch in_effect;  // the latest answered frame's result, matched on that frame's truth
  for (std::size_t t = 0; t < frames.size(); ++t) {
    FrameRecord& record = run.frames[t];
    const bool offered = policy != Policy::kUniform || (t < settings.uniform_choice.size() && settings.uniform_choice[t]);
    record.entropy = std::numeric_limits<double>::quiet_NaN();
    record.raw_bytes = frames[t].cloud.points.size() * sizeof(PointXYZRGB);
    if (offered) {
      SubmitInfo info;
      const SubmitOutcome outcome = (*session)->Submit(frames[t].cloud, std::chrono::steady_clock::now(), &info);
      record.entropy = info.entropy;
      record.threshold = info.threshold;
      record.raw_bytes = info.raw_bytes;
      if (outcome == SubmitOutcome::kQueued) {
        record.sent = true;
        record.wire_bytes = info.payload_bytes;
        // The robot waits for the answer before its next capture: labels in effect are then
        // exactly those of the latest transmitted frame, and the run does not depend on timing.
        (*session)->Flush(std::chrono::seconds(30));
        std::lock_guard<std::mutex> lock(mu);
        const auto it = results.find(info.sequence);
        if (it != results.end() && it->second.error.ok()) {
          record.answered = true;
          for (const ObjectLabel& o : it->second.objects) record.labels.push_back(o.label);
          in_effect = MatchResult(frames[t].truth, it->second.objects);
        } else {
          ++run.errors;
        }
      } else if (outcome == SubmitOutcome::kError) {
        ++run.errors;
      }
    }
    if (frames[t].has_truth) {
      // A culled frame is judged on the labels (and phantoms) of the latest transmitted frame: the
      // result's centroids are in that frame's camera coordinates, so the match is the one made
      // there, and the captured frame's objects are looked up by id.
      const FrameScore score = ScoreFrame(frames[t].truth, in_effect);
      record.correct = score.correct();
      record.true_objects = score.true_objects;
      record.labelled_right = score.labelled_right;
      record.phantoms = score.phantoms;
    }
    run.sent += record.sent ? 1 : 0;
    run.correct += record.correct ? 1 : 0;
    run.true_objects += record.true_objects;
    run.labelled_right += record.labelled_right;
    run.phantoms += record.phantoms;
    run.raw_bytes += record.raw_bytes;
    run.raw_bytes_not_sent += record.sent ? 0 : record.raw_bytes;
    run.wire_bytes += record.wire_bytes;
    if (settings.progress) settings.progress(t + 1, frames.size());
  }
  (*session)->Flush(std::chrono::seconds(30));
  run.final_threshold = (*session)->counters().threshold;
  (*session)->Stop();
  return run;
}

}  // namespace pointcull::paper_bench
