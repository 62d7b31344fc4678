// The run directory of a training run: config.yaml, progress.csv (its schema is one column table)
// and the file names the trainer writes there, plus the console progress report. Torch-free.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

namespace hyperrl::rl {

/// One iteration's numbers: a progress.csv row. NaN where there is nothing to report yet.
struct IterationLog {
  int64_t iteration = 0;          // iterations done (1 after the first)
  int64_t total_timesteps = 0;    // env steps so far, all envs
  double fps = 0.0;               // env steps per second of this run segment (SB3 time/fps)
  double time_elapsed = 0.0;      // s since this process started training
  double ep_rew_mean = 0.0;       // mean return of the last 100 finished episodes
  double ep_len_mean = 0.0;       // their mean length, steps
  double mpe_mean = 0.0;          // their mean path error, m (NaN: the task has no path)
  double maxpe_mean = 0.0;        // mean of their max path error, m (NaN: no path)
  double termination_rate = 0.0;  // fraction of them that terminated (not time limit)
  double policy_gradient_loss = 0.0, value_loss = 0.0, entropy_loss = 0.0, approx_kl = 0.0,
         clip_fraction = 0.0, loss = 0.0, explained_variance = 0.0, std = 0.0, learning_rate = 0.0;
  int64_t n_updates = 0;          // epochs run so far
  double rollout_s = 0.0;         // env stepping (incl. episode bookkeeping), s
  double inference_s = 0.0;       // policy forward + sampling, and the batched value pass, s
  double gae_s = 0.0;             // GAE + flattening, s
  double update_s = 0.0;          // PPO update, s
  double eval_maxpe_mean = 0.0;   // mean MaxPE on the fixed evaluation set (NaN if not evaluated)
  double eval_mpe_mean = 0.0;     // mean MPE there (NaN if not evaluated)
  double eval_return_mean = 0.0;  // mean return there (NaN if not evaluated)
  // Console only (not a progress.csv column):
  int64_t nonfinite_resets = 0;  // training episodes ended by a non-finite state so far
};

/// The progress.csv header line (no newline) and one row, from the same column table.
std::string progress_header();
std::string progress_row(const IterationLog& l);

/// A run directory; an empty path writes nothing (tests, benchmarks).
class RunDir {
 public:
  explicit RunDir(std::string path = "") : path_(std::move(path)) {}
  bool enabled() const { return !path_.empty(); }
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  bool has(const std::string& name) const;

  /// A fresh run: creates the folder (refusing one that already holds a checkpoint), writes
  /// config.yaml and the progress.csv header.
  void create(const std::string& config_yaml) const;
  /// A resumed run: cuts progress.csv back to its first `iteration` rows, so rows never repeat
  /// (its header restored if the file lost it or is gone).
  void truncate_progress(int64_t iteration) const;
  /// A resumed run: config.yaml rewritten with the config it continues with (the --set overrides
  /// of the resume included), then truncate_progress(iteration).
  void resume(const std::string& config_yaml, int64_t iteration) const;
  void append_progress(const IterationLog& l) const;

 private:
  std::string path_;
};

/// How the console report of a training run looks.
struct ProgressStyle {
  enum class Mode {
    kQuiet,           // nothing per iteration (other ranks of a world, tests)
    kLine,            // a terminal: one progress line updated in place, a line per validation
    kPeriodic,        // not a terminal: a progress line every interval_s seconds
    kEveryIteration,  // --log-level debug: a full line per iteration (with kl, clip, ev)
  };
  Mode mode = Mode::kQuiet;
  double interval_s = 10.0;  // kPeriodic
};

/// The console report of a training run: steps, steps/s, ETA, return and MPE (where the task has a
/// path) to 3 significant digits, the non-finite reset count whenever it changes, the validations,
/// and a summary at the end. progress.csv keeps every iteration at full precision.
class ConsoleReport {
 public:
  ConsoleReport(ProgressStyle style, int64_t total_timesteps);
  /// One iteration; `best` is whether its validation (if any) made the best model.
  void iteration(const IterationLog& l, int64_t nonfinite_before, bool best);
  /// Ends the in-place line and prints the summary: steps, time, the best validation.
  void finish(int64_t total_timesteps_done, double seconds);

 private:
  std::string progress(const IterationLog& l, int64_t nonfinite_before) const;
  ProgressStyle style_;
  int64_t total_;
  double last_line_s_ = -1e300;  // time_elapsed of the last periodic line
  bool line_open_ = false;       // an in-place line is on the terminal
  std::string pending_eval_;     // the last validation since the last periodic line
  // the best validation so far
  double best_maxpe_ = std::nan(""), best_return_ = std::nan("");
  int64_t best_steps_ = -1, best_iteration_ = -1;
};

}  // namespace hyperrl::rl
