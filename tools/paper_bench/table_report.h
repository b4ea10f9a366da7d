#ifndef POINTCULL_TOOLS_PAPER_BENCH_TABLE_REPORT_H_
#define POINTCULL_TOOLS_PAPER_BENCH_TABLE_REPORT_H_

// Table I, its CSV files and its plots.

#include <cstdio>
#include <string>
#include <vector>

#include "paper_bench/policy_run.h"

namespace pointcull::paper_bench {

/// The paper's raw frame size (its Table I counts savings at about 12 MB a frame).
inline constexpr double kPaperRawFrameMB = 12.0;

/// All runs of one set (or of one replayed directory): every seed of every policy.
struct SetRuns {
  std::string set;  // "A", "B", "C" or "replay"
  bool has_truth = true;
  struct Run {
    int seed = 0;
    PolicyRun run;
  };
  std::vector<Run> runs;
};

/// Sums of one policy over a set's seeds.
struct PolicyTotals {
  std::size_t runs = 0, captured = 0, sent = 0, correct = 0, errors = 0;
  std::uint64_t raw_bytes = 0, raw_not_sent = 0, wire_bytes = 0;
  std::size_t true_objects = 0, labelled_right = 0, phantoms = 0;  // over all captured frames
  double accuracy() const { return captured ? 100.0 * static_cast<double>(correct) / static_cast<double>(captured) : 0; }
  /// Result objects in effect that match no true object, per captured frame.
  double phantoms_per_frame() const {
    return captured ? static_cast<double>(phantoms) / static_cast<double>(captured) : 0;
  }
  /// Share of the (captured frame, true object) pairs whose object carries its true label, percent.
  double object_share() const {
    return true_objects ? 100.0 * static_cast<double>(labelled_right) / static_cast<double>(true_objects) : 0;
  }
  double sent_share() const { return captured ? static_cast<double>(sent) / static_cast<double>(captured) : 0; }
  double wire_per_captured() const { return captured ? static_cast<double>(wire_bytes) / static_cast<double>(captured) : 0; }
  double raw_per_captured() const { return captured ? static_cast<double>(raw_bytes) / static_cast<double>(captured) : 0; }
};
PolicyTotals Totals(const SetRuns& set, Policy policy);

/// Prints Table I for a set: one row per policy, frames per run averaged over seeds.
void PrintTable(std::FILE* out, const SetRuns& set);
/// Writes per-frame rows (set, seed, policy, frame, entropy, threshold, sent, correct, bytes,
/// labels, then true objects, those labelled right and phantoms).
bool AppendFramesCsv(const std::string& path, const SetRuns& set, bool header);
/// One row per set and policy with the table's columns.
bool AppendSummaryCsv(const std::string& path, const SetRuns& set, bool header);
/// A PNG of the first seed: entropy and each policy's threshold over time, and which frames each
/// policy sent. Runs gnuplot; returns the PNG's path, or empty when gnuplot failed or is missing.
std::string PlotSet(const std::string& dir, const SetRuns& set);

}  // namespace pointcull::paper_bench

#endif  // POINTCULL_TOOLS_PAPER_BENCH_TABLE_REPORT_H_
