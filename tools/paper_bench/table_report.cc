#include "paper_bench/table_report.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>

namespace pointcull::paper_bench {

PolicyTotals Totals(const SetRuns& set, Policy policy) {
  PolicyTotals t;
  for (const SetRuns::Run& r : set.runs) {
    if (r.run.policy != policy) continue;
    ++t.runs;
    t.captured += r.run.frames.size();
    t.sent += r.run.sent;
    t.correct += r.run.correct;
    t.errors += r.run.errors;
    t.raw_bytes += r.run.raw_bytes;
    t.raw_not_sent += r.run.raw_bytes_not_sent;
    t.wire_bytes += r.run.wire_bytes;
    t.true_objects += r.run.true_objects;
    t.labelled_right += r.run.labelled_right;
    t.phantoms += r.run.phantoms;
  }
  return t;
}

void PrintTable(std::FILE* out, const SetRuns& set) {
  std::fprintf(out, "\nTable I, set %s (%s):\n", set.set.c_str(),
               set.has_truth ? "per run, mean over seeds" : "recorded frames, no ground truth");
  std::fprintf(out, "%-15s %15s %9s %11s %10s %13s %13s %12s %13s %11s\n", "policy", "sent/captured", "accuracy",
               "phantoms/fr", "objects ok", "saved MB@12MB", "saved MB real", "wire kB", "wire B/frame", "raw/wire");
  for (const Policy p : AllPolicies()) {
    const PolicyTotals t = Totals(set, p);
    if (t.runs == 0) continue;
    const double runs = static_cast<double>(t.runs);
    const double sent = static_cast<double>(t.sent) / runs, captured = static_cast<double>(t.captured) / runs;
    char share[32], accuracy[16], phantoms[16], objects[16];
    std::snprintf(share, sizeof share, "%.1f/%.0f", sent, captured);
    if (set.has_truth) {
      std::snprintf(accuracy, sizeof accuracy, "%.1f%%", t.accuracy());
      std::snprintf(phantoms, sizeof phantoms, "%.2f", t.phantoms_per_frame());
      std::snprintf(objects, sizeof objects, "%.1f%%", t.object_share());
    } else {
      std::snprintf(accuracy, sizeof accuracy, "-");
      std::snprintf(phantoms, sizeof phantoms, "-");
      std::snprintf(objects, sizeof objects, "-");
    }
    std::fprintf(out, "%-15s %15s %9s %11s %10s %13.1f %13.1f %12.1f %13.0f %10.0fx%s\n", PolicyName(p), share,
                 accuracy, phantoms, objects,
                 (captured - sent) * kPaperRawFrameMB, static_cast<double>(t.raw_not_sent) / runs / 1e6,
                 static_cast<double>(t.wire_bytes) / runs / 1e3, t.wire_per_captured(),
                 t.wire_bytes ? t.raw_per_captured() / t.wire_per_captured() : 0.0,
                 t.errors ? "  (frame errors!)" : "");
  }
}

bool AppendFramesCsv(const std::string& path, const SetRuns& set, bool header) {
  std::ofstream out(path, header ? std::ios::trunc : std::ios::app);
  if (!out) return false;
  if (header) {
    out << "set,seed,policy,frame,entropy,threshold,sent,answered,correct,raw_bytes,wire_bytes,labels,"
           "true_objects,objects_labelled_right,phantoms\n";
  }
  for (const SetRuns::Run& r : set.runs) {
    for (std::size_t t = 0; t < r.run.frames.size(); ++t) {
      const FrameRecord& f = r.run.frames[t];
      out << set.set << ',' << r.seed << ',' << PolicyName(r.run.policy) << ',' << t << ',';
      if (std::isfinite(f.entropy)) out << f.entropy;
      out << ',' << f.threshold << ',' << f.sent << ',' << f.answered << ',';
      if (set.has_truth) out << f.correct;
      out << ',' << f.raw_bytes << ',' << f.wire_bytes << ',';
      for (std::size_t k = 0; k < f.labels.size(); ++k) out << (k ? ";" : "") << f.labels[k];
      out << ',';
      if (set.has_truth) {
        out << f.true_objects << ',' << f.labelled_right << ',' << f.phantoms;
      } else {
        out << ",,";
      }
      out << '\n';
    }
  }
  return static_cast<bool>(out);
}

bool AppendSummaryCsv(const std::string& path, const SetRuns& set, bool header) {
  std::ofstream out(path, header ? std::ios::trunc : std::ios::app);
  if (!out) return false;
  if (header) {
    out << "set,policy,runs,captured,sent,accuracy_percent,saved_mb_at_12mb,saved_mb_real,wire_bytes,"
           "wire_bytes_per_captured_frame,raw_over_wire,phantoms_per_frame,objects_labelled_right_percent\n";
  }
  for (const Policy p : AllPolicies()) {
    const PolicyTotals t = Totals(set, p);
    if (t.runs == 0) continue;
    out << set.set << ',' << PolicyName(p) << ',' << t.runs << ',' << t.captured << ',' << t.sent << ',';
    if (set.has_truth) out << t.accuracy();
    out << ',' << static_cast<double>(t.captured - t.sent) * kPaperRawFrameMB << ','
        << static_cast<double>(t.raw_not_sent) / 1e6 << ',' << t.wire_bytes << ',' << t.wire_per_captured() << ','
        << (t.wire_bytes ? t.raw_per_captured() / t.wire_per_captured() : 0.0) << ',';
    if (set.has_truth) {
      out << t.phantoms_per_frame() << ',' << t.object_share();
    } else {
      out << ',';
    }
    out << '\n';
  }
  return static_cast<bool>(out);
}

std::string PlotSet(const std::string& dir, const SetRuns& set) {
  if (set.runs.empty()) return "";
  const int seed = set.runs.front().seed;
  const std::string data = dir + "/plot_" + set.set + ".dat";
  const std::string png = dir + "/set_" + set.set + ".png";
  const std::string script = dir + "/plot_" + set.set + ".gp";
  {
    // One block per policy (gnuplot's "index"): frame, entropy, threshold, sent.
    std::ofstream out(data);
    if (!out) return "";
    for (const Policy p : AllPolicies()) {
      out << "# " << PolicyName(p) << '\n';
      for (const SetRuns::Run& r : set.runs) {
        if (r.seed != seed || r.run.policy != p) continue;
        for (std::size_t t = 0; t < r.run.frames.size(); ++t) {
          const FrameRecord& f = r.run.frames[t];
          out << t << ' ' << (std::isfinite(f.entropy) ? std::to_string(f.entropy) : std::string("NaN")) << ' '
              << f.threshold << ' ' << (f.sent ? 1 : 0) << '\n';
        }
      }
      out << "\n\n";
    }
  }
  {
    const std::vector<Policy> policies = AllPolicies();
    auto index_of = [&](Policy p) {
      return static_cast<int>(std::find(policies.begin(), policies.end(), p) - policies.begin());
    };
    std::ofstream gp(script);
    if (!gp) return "";
    gp << "set terminal png size 900,760 font ',10' noenhanced\n"
       << "set output '" << png << "'\n"
       << "set multiplot layout 3,1 title 'Set " << set.set << " (seed " << seed << "): entropy, threshold, frames sent'\n"
       << "set grid\nset xlabel 'captured frame'\nset key outside right\n"
       << "set ylabel 'scene entropy H (nats)'\n"
       << "plot '" << data << "' index 0 using 1:2 with linespoints title 'H'\n"
       << "set ylabel 'threshold (nats)'\n"
       << "plot '" << data << "' index " << index_of(Policy::kPaperLoop) << " using 1:3 with steps lw 2 title 'paper_loop', "
       << "'' index " << index_of(Policy::kEntropyOnly) << " using 1:3 with steps title 'entropy_only', "
       << "'' index " << index_of(Policy::kReferenceRule) << " using 1:3 with steps title 'reference_rule', "
       << "'' index " << index_of(Policy::kAbsolute) << " using 1:3 with steps dt 2 title 'absolute'\n"
       << "set ylabel 'policy'\nset yrange [-0.5:" << policies.size() - 0.5 << "]\nset ytics (";
    for (std::size_t i = 0; i < policies.size(); ++i) gp << (i ? ", " : "") << "'" << PolicyName(policies[i]) << "' " << i;
    gp << ")\n"
       << "plot for [i=0:" << policies.size() - 1 << "] '" << data
       << "' index i using 1:($4 > 0 ? i : 1/0) with points pt 7 ps 1.2 notitle\n"
       << "unset multiplot\n";
  }
  const std::string command = "gnuplot '" + script + "' 2>/dev/null";
  if (std::system(command.c_str()) != 0) return "";
  return png;
}

}  // namespace pointcull::paper_bench
