// The run directory: config.yaml, progress.csv from one column table, resume truncation, and the
// console progress report.
#include "hyperrl/rl/run_dir.h"

#include <spdlog/spdlog.h>
#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "hyperrl/core/error.h"
#include "hyperrl/core/fs.h"

namespace hyperrl::rl {

namespace {

// progress.csv, in column order (SB3 keys first, then ours): the one schema of the file.
struct Column {
  const char* name;
  double (*value)(const IterationLog&);
};
// clang-format off
constexpr Column kColumns[] = {
    {"time/iterations",            [](const IterationLog& l) { return static_cast<double>(l.iteration); }},
    {"time/total_timesteps",       [](const IterationLog& l) { return static_cast<double>(l.total_timesteps); }},
    {"time/fps",                   [](const IterationLog& l) { return l.fps; }},
    {"time/time_elapsed",          [](const IterationLog& l) { return l.time_elapsed; }},
    {"rollout/ep_rew_mean",        [](const IterationLog& l) { return l.ep_rew_mean; }},
    {"rollout/ep_len_mean",        [](const IterationLog& l) { return l.ep_len_mean; }},
    {"rollout/mpe_mean",           [](const IterationLog& l) { return l.mpe_mean; }},
    {"rollout/maxpe_mean",         [](const IterationLog& l) { return l.maxpe_mean; }},
    {"rollout/termination_rate",   [](const IterationLog& l) { return l.termination_rate; }},
    {"train/policy_gradient_loss", [](const IterationLog& l) { return l.policy_gradient_loss; }},
    {"train/value_loss",           [](const IterationLog& l) { return l.value_loss; }},
    {"train/entropy_loss",         [](const IterationLog& l) { return l.entropy_loss; }},
    {"train/approx_kl",            [](const IterationLog& l) { return l.approx_kl; }},
    {"train/clip_fraction",        [](const IterationLog& l) { return l.clip_fraction; }},
    {"train/loss",                 [](const IterationLog& l) { return l.loss; }},
    {"train/explained_variance",   [](const IterationLog& l) { return l.explained_variance; }},
    {"train/std",                  [](const IterationLog& l) { return l.std; }},
    {"train/learning_rate",        [](const IterationLog& l) { return l.learning_rate; }},
    {"train/n_updates",            [](const IterationLog& l) { return static_cast<double>(l.n_updates); }},
    {"timing/rollout_s",           [](const IterationLog& l) { return l.rollout_s; }},
    {"timing/inference_s",         [](const IterationLog& l) { return l.inference_s; }},
    {"timing/gae_s",               [](const IterationLog& l) { return l.gae_s; }},
    {"timing/update_s",            [](const IterationLog& l) { return l.update_s; }},
    {"eval/return_mean",           [](const IterationLog& l) { return l.eval_return_mean; }},
    {"eval/mpe_mean",              [](const IterationLog& l) { return l.eval_mpe_mean; }},
    {"eval/maxpe_mean",            [](const IterationLog& l) { return l.eval_maxpe_mean; }},
};
// clang-format on

std::string fmt_num(double v, int digits = 9) {
  if (std::isnan(v)) return "";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

std::string hms(double s) {
  if (!std::isfinite(s) || s < 0) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600)
    std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else
    std::snprintf(buf, sizeof buf, "%02ld:%02ld", t / 60, t % 60);
  return buf;
}

void make_dirs(const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(path, ec);
  if (ec) throw Error("cannot create folder " + path + ": " + ec.message());
}

}  // namespace

std::string progress_header() {
  std::string s;
  for (const Column& c : kColumns) s += (s.empty() ? "" : ",") + std::string(c.name);
  return s;
}

std::string progress_row(const IterationLog& l) {
  std::string s;
  for (const Column& c : kColumns) {
    if (&c != kColumns) s += ',';
    const double v = c.value(l);
    s += std::isnan(v) ? "nan" : fmt_num(v);  // a NaN is a fact (no episode ended), not a gap
  }
  return s;
}

bool RunDir::has(const std::string& name) const {
  struct stat st;
  return ::stat(file(name).c_str(), &st) == 0;
}

void RunDir::create(const std::string& config_yaml) const {
  if (!enabled()) return;
  make_dirs(path_);
  if (has("checkpoint.pt"))
    throw Error("run directory " + path_ + " already holds a run; continue it with --resume " +
                path_ + " or choose another name with --set run.name=NAME");
  write_file_atomic(file("config.yaml"), config_yaml);
  write_file_atomic(file("progress.csv"), progress_header() + "\n");
}

void RunDir::truncate_progress(int64_t iteration) const {
  if (!enabled()) return;
  make_dirs(path_);
  std::string kept;
  std::ifstream in(file("progress.csv"));
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    const bool header = !line.empty() && !std::isdigit(static_cast<unsigned char>(line[0]));
    if (first && !header) kept += progress_header() + "\n";  // a file that lost its header
    if ((first && header) || (!header && std::atoll(line.c_str()) <= iteration))
      kept += line + "\n";
    first = false;
  }
  if (kept.empty()) kept = progress_header() + "\n";  // deleted: the rows are gone, not the schema
  write_file_atomic(file("progress.csv"), kept);
}

void RunDir::resume(const std::string& config_yaml, int64_t iteration) const {
  if (!enabled()) return;
  make_dirs(path_);
  write_file_atomic(file("config.yaml"), config_yaml);
  truncate_progress(iteration);
}

void RunDir::append_progress(const IterationLog& l) const {
  if (!enabled()) return;
  append_file(file("progress.csv"), progress_row(l) + "\n");  // a failed row is an error, not a gap
}

namespace {

/// 3 significant digits, "-" for NaN (no episode ended yet).
std::string sig3(double v) { return std::isnan(v) ? "-" : fmt_num(v, 3); }

/// A step count as 950, 12.3k, 4.56M.
std::string steps(double v) {
  char buf[32];
  if (v >= 1e6)
    std::snprintf(buf, sizeof buf, "%.3gM", v / 1e6);
  else if (v >= 1e4)
    std::snprintf(buf, sizeof buf, "%.3gk", v / 1e3);
  else
    std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

}  // namespace

ConsoleReport::ConsoleReport(ProgressStyle style, int64_t total_timesteps)
    : style_(style), total_(total_timesteps) {}

std::string ConsoleReport::progress(const IterationLog& l, int64_t nonfinite_before) const {
  const double done = static_cast<double>(l.total_timesteps);
  const double remaining = static_cast<double>(total_) - done;
  const double eta = l.fps > 0 ? remaining / l.fps : std::nan("");
  std::string line = "iter " + std::to_string(l.iteration) + "  " + steps(done) + "/" +
                     steps(static_cast<double>(total_)) + " steps (" +
                     std::to_string(static_cast<int>(100.0 * done / std::max<double>(total_, 1))) +
                     " %)  " + steps(l.fps) + " steps/s  ETA " + hms(eta) + "  return " +
                     sig3(l.ep_rew_mean);
  if (!std::isnan(l.mpe_mean)) line += "  MPE " + sig3(l.mpe_mean) + " m";
  if (l.nonfinite_resets != nonfinite_before)
    line += "  non-finite resets " + std::to_string(l.nonfinite_resets) + " (+" +
            std::to_string(l.nonfinite_resets - nonfinite_before) + ")";
  return line;
}

void ConsoleReport::iteration(const IterationLog& l, int64_t nonfinite_before, bool best) {
  const bool validated = !std::isnan(l.eval_return_mean) || !std::isnan(l.eval_maxpe_mean);
  std::string eval;
  if (validated) {
    eval = std::isnan(l.eval_maxpe_mean)
               ? "return " + sig3(l.eval_return_mean)
               : "MaxPE " + sig3(l.eval_maxpe_mean) + " m, MPE " + sig3(l.eval_mpe_mean) +
                     " m, return " + sig3(l.eval_return_mean);
    if (best) {
      best_maxpe_ = l.eval_maxpe_mean;
      best_return_ = l.eval_return_mean;
      best_steps_ = l.total_timesteps;
      best_iteration_ = l.iteration;
      eval += " (best)";
    }
  }
  switch (style_.mode) {
    case ProgressStyle::Mode::kQuiet:
      return;
    case ProgressStyle::Mode::kLine:
      if (validated) {
        std::printf("\r\033[Kvalidation at %s steps: %s\n",
                    steps(static_cast<double>(l.total_timesteps)).c_str(), eval.c_str());
      }
      std::printf("\r\033[K%s", progress(l, nonfinite_before).c_str());
      std::fflush(stdout);
      line_open_ = true;
      return;
    case ProgressStyle::Mode::kPeriodic: {
      if (validated) pending_eval_ = eval;
      const bool last = l.total_timesteps >= total_;
      if (l.time_elapsed - last_line_s_ < style_.interval_s && !last) return;
      last_line_s_ = l.time_elapsed;
      std::string line = progress(l, nonfinite_before);
      if (!pending_eval_.empty()) line += "  | validation " + pending_eval_;
      pending_eval_.clear();
      spdlog::info("{}", line);
      return;
    }
    case ProgressStyle::Mode::kEveryIteration:
      spdlog::debug("{}  kl {:.4f}  clip {:.3f}  ev {:.3f}{}", progress(l, nonfinite_before),
                    l.approx_kl, l.clip_fraction, l.explained_variance,
                    validated ? "  | validation " + eval : std::string());
      return;
  }
}

void ConsoleReport::finish(int64_t done, double seconds) {
  if (style_.mode == ProgressStyle::Mode::kQuiet) return;
  if (line_open_) std::printf("\n");
  line_open_ = false;
  spdlog::info("done: {} steps in {} ({} steps/s)", steps(static_cast<double>(done)), hms(seconds),
               steps(seconds > 0 ? static_cast<double>(done) / seconds : 0.0));
  if (best_iteration_ >= 0)
    spdlog::info("best validation: {} at {} steps (iteration {}); kept as best.weights",
                 std::isnan(best_maxpe_) ? "return " + sig3(best_return_)
                                         : "MaxPE " + sig3(best_maxpe_) + " m",
                 steps(static_cast<double>(best_steps_)), best_iteration_);
}

}  // namespace hyperrl::rl
