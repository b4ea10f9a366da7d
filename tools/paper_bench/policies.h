#ifndef POINTCULL_TOOLS_PAPER_BENCH_POLICIES_H_
#define POINTCULL_TOOLS_PAPER_BENCH_POLICIES_H_

// The six ways a robot may choose which frames go to the cloud, compared on the same frames.

#include <string>
#include <vector>

#include "pointcull/session.h"

namespace pointcull::paper_bench {

enum class Policy {
  kSendAll,        // every frame: the upper bound on accuracy (the paper's "no culling")
  kPaperLoop,      // |H - H_last_sent| >= threshold, the server's Algorithm 2 moving the threshold, and
                   // the SDK's object guard (object_guard.h): what a PointCull robot runs
  kEntropyOnly,    // the same loop without the guard: the paper's entropy test alone
  kReferenceRule,  // |H - H_previous_captured| >= a fixed threshold (the authors' code)
  kUniform,        // every k-th frame, as many as the paper's loop sent
  kAbsolute,       // H >= threshold, server-driven (the literal Section III-B)
};

std::vector<Policy> AllPolicies();
/// "send_all", "paper_loop", "entropy_only", "reference_rule", "uniform", "absolute".
const char* PolicyName(Policy p);
/// One line saying what the policy does, for the table's legend.
const char* PolicyDescription(Policy p);

/// The session options that implement `p` (uniform: the SDK sends every frame it is given; the
/// bench gives it only the chosen ones).
SessionOptions SessionOptionsFor(Policy p, const std::string& target, const std::string& robot_id,
                                 double initial_threshold, const ObjectGuardOptions& object_guard = {});

/// Which of `captured` frames uniform subsampling sends to match `sent` transmissions: evenly
/// spread, the first one included.
std::vector<bool> UniformChoice(std::size_t captured, std::size_t sent);

}  // namespace pointcull::paper_bench

#endif  // POINTCULL_TOOLS_PAPER_BENCH_POLICIES_H_
