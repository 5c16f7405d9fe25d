// Run-folder reports: training curves from train_episodes.csv, and the evaluation report
// (per-step mean and standard deviation across runs, summary.json / summary.md, plots of
// coverage and agents inside over time and of the two-zone balance). Plots are drawn by gnuplot
// (PNG and SVG) from CSV files kept beside them, so they can be redrawn (`firl plot`).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace firl::launch {

// A CSV file of numbers with a header line.
struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
  // Column index of `name`; throws std::runtime_error naming the file and column if absent.
  size_t col(const std::string& name) const;
  bool has(const std::string& name) const;
  std::string path;
};
// Throws std::runtime_error naming the file and line of a malformed row.
Table read_csv(const std::string& path);

// Draws DIR/plots/train_coverage.{png,svg} and train_reward.{png,svg} from DIR/train_episodes.csv.
// Returns false (and says why on stderr) when gnuplot is missing.
bool plot_training(const std::string& run_dir);

// One evaluated (policy, scenario) pair: its coordinator run folder holds steps.csv.
struct EvalRun {
  std::string label;     // e.g. FIRL, GNN, MLP, field-following
  std::string scenario;  // e.g. zone-fixed
  std::string dir;
};

// Aggregates the runs into OUT/timeseries_<scenario>.csv, OUT/summary.json, OUT/summary.md and
// the plots in OUT/plots/. Also writes OUT/eval_index.json so `firl plot OUT` can redo it.
void write_eval_report(const std::string& out_dir, const std::vector<EvalRun>& runs);
// Re-reads OUT/eval_index.json and redoes write_eval_report.
void redo_eval_report(const std::string& out_dir);

// Runs gnuplot on a script; false if gnuplot is missing or fails.
bool run_gnuplot(const std::string& script_path);

}  // namespace firl::launch
