// The memory estimate of a training run or an evaluation, and its limit (memory.h).
#include "memory.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numeric>

#include "hyperrl/core/error.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/nn/model_config.h"

namespace hyperrl::cli {
namespace {

using env::kFlightRowBytes;
constexpr double kPendulumRowBytes = 256;
// One kept evaluation episode (its record, strings and the per-deflection accumulators): the
// hardening probe measured about 375 bytes; rounded up.
constexpr double kEpisodeBytes = 512;

std::string bytes_text(double b) {
  const char* unit[] = {"B", "kB", "MB", "GB", "TB"};
  int k = 0;
  while (b >= 1000.0 && k < 4) b /= 1000.0, ++k;
  char buf[32];
  std::snprintf(buf, sizeof buf, b < 10.0 && k > 0 ? "%.1f %s" : "%.0f %s", b, unit[k]);
  return buf;
}

}  // namespace

std::string MemoryEstimate::describe() const {
  std::string s = "about " + bytes_text(total()) + " (";
  const std::pair<const char*, double> parts[] = {{"network", network},
                                                  {"rollout", rollout},
                                                  {"update", update},
                                                  {"environments", envs},
                                                  {"episode records", episodes}};
  bool first = true;
  for (const auto& [name, b] : parts) {
    if (b <= 0) continue;
    s += (first ? "" : ", ") + std::string(name) + " " + bytes_text(b);
    first = false;
  }
  return s + ")";
}

MemoryEstimate training_memory(const tasks::ExperimentConfig& cfg, int world_size) {
  const bool flight = cfg.run.task != "pendulum";
  const nn::Dims dims =
      flight ? nn::Dims{env::kObsDim, env::kLamDim, env::kActDim} : nn::Dims{3, 0, 1};
  MemoryEstimate e;
  // parameters in double so that no product overflows before the limit can refuse it
  double params = static_cast<double>(nn::count_parameters(cfg.model, dims).real);
  // the parameters, their gradients, two Adam moments and the rollout's actor snapshot
  e.network = 5.0 * 4.0 * params;
  const double rows = static_cast<double>(cfg.ppo.n_envs) / std::max(world_size, 1);
  const double steps = static_cast<double>(cfg.ppo.n_steps);
  // per step: observation and λ (twice for next steps), action, reward, log-prob, value,
  // advantage, return, done, next-valid
  const double per_step = 2.0 * (dims.obs + dims.lam) + dims.act + 8.0;
  e.rollout = 4.0 * per_step * rows * (steps + 1.0);
  // a minibatch through actor and critic: each hidden layer's pre-activation, activation and
  // their gradients (4 per width), the LoRA factors' rank-wide products, and the hypernetwork's
  // modulation of every layer, per sample unless it is computed once per distinct λ
  // (model.dedup_lambda). Checked against peak RSS at batch 16384 (commit b51e455): 1.8x the
  // measured growth for the MLP, 2x for LoRA 64: an upper bound, not a forecast.
  const double widths = std::accumulate(cfg.model.hidden.begin(), cfg.model.hidden.end(), 0.0);
  const double layers = static_cast<double>(cfg.model.hidden.size()) + 1.0;
  double per_sample = 2.0 * 4.0 * widths + 2.0 * (dims.obs + dims.lam + dims.act);
  double modulation = 0.0;
  if (cfg.model.kind == "film") modulation = 2.0 * widths;
  if (cfg.model.kind == "lora") {
    per_sample += 2.0 * 2.0 * cfg.model.lora_rank * layers;
    double in = dims.obs;
    for (int h : cfg.model.hidden) modulation += cfg.model.lora_rank * (in + h), in = h;
  }
  if (!cfg.model.dedup_lambda) per_sample += 2.0 * 2.0 * modulation;
  e.update = 4.0 * 2.0 * per_sample * static_cast<double>(cfg.ppo.batch_size);
  const double row = flight ? kFlightRowBytes : kPendulumRowBytes;
  e.envs = row * (rows + (cfg.ppo.eval_every > 0 ? cfg.eval.episodes : 0));
  return e;
}

MemoryEstimate eval_memory(int64_t policies, int64_t protocols, int64_t episodes, int64_t rows) {
  MemoryEstimate e;
  e.episodes = kEpisodeBytes * static_cast<double>(policies) * static_cast<double>(protocols) *
               static_cast<double>(episodes);
  e.envs = kFlightRowBytes * static_cast<double>(std::min(rows, episodes));
  return e;
}

double memory_limit(std::string* source) {
  if (const char* v = std::getenv("HYPERRL_MEMORY_LIMIT_GB"); v != nullptr && *v != '\0') {
    char* end = nullptr;
    errno = 0;
    const double gb = std::strtod(v, &end);
    if (errno != 0 || end == v || *end != '\0' || !(gb > 0) || !std::isfinite(gb))
      throw Error(std::string("HYPERRL_MEMORY_LIMIT_GB='") + v +
                  "' is not a positive number of gigabytes");
    if (source) *source = std::string("HYPERRL_MEMORY_LIMIT_GB=") + v;
    return gb * 1e9;
  }
  const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
  if (source) *source = "this machine's physical memory";
  return pages > 0 && page > 0 ? static_cast<double>(pages) * static_cast<double>(page) : 1e18;
}

void require_memory(const MemoryEstimate& e, const std::string& what) {
  std::string source;
  const double limit = memory_limit(&source);
  if (e.total() <= limit) return;
  throw Error(what + " would need " + e.describe() + ", more than " + bytes_text(limit) + " (" +
              source + "); make the configuration smaller, or set HYPERRL_MEMORY_LIMIT_GB to " +
              "allow more");
}

}  // namespace hyperrl::cli
