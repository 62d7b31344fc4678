// The run directory of a training run: config.yaml, progress.csv (its schema is one column table)
// and the file names the trainer writes there, plus the console progress report. Torch-free.
#pragma once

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

/// How the console report looks.
struct ProgressStyle {
  bool progress_line = false;   // one updating terminal line (for a TTY)
  bool log_iterations = false;  // one plain log line per iteration (when not a TTY)
};

/// Prints an iteration's report: steps, speed, ETA, reward, MPE (where the task has a path), and
/// the non-finite reset count whenever it changed since `nonfinite_before`.
void report_progress(const IterationLog& l, int64_t total_timesteps, int64_t nonfinite_before,
                     const ProgressStyle& style);

}  // namespace hyperrl::rl
