// Evaluation protocols (docs/model.md §5 Scenarios and episode sets, §8 Termination and episode
// metrics): every policy flies the identical fixed episode sets (static failures over Λ_eval,
// flutter, nominal), episodes run to their full length, divergences counted.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "hyperrl/env/env_config.h"
#include "hyperrl/env/scenario.h"
#include "hyperrl/eval/metrics.h"

namespace hyperrl::eval {

/// A deterministic policy: action means for a batch of row-major observations.
class Policy {
 public:
  virtual ~Policy() = default;
  /// obs [n, 34], lam [n, 6] -> actions [n, 4]. A row's action must not depend on n or other rows.
  virtual void act(const float* obs, const float* lam, int n, float* actions) = 0;
  /// The rows that start an episode before this act() (a stateful controller resets them; the
  /// learned policies are memoryless and ignore it).
  virtual void start(const uint8_t* first, int n) {
    (void)first;
    (void)n;
  }
  /// The relative work of act() per row: side-by-side evaluation starts the costliest first, so
  /// that a long one does not start last. 1 unless a policy knows better.
  virtual double cost() const { return 1.0; }
  /// Whether act() calls the BLAS (a TorchScript forward does): such a policy does not fly beside
  /// another one in a second thread, since Debian's serial OpenBLAS is not thread-safe.
  virtual bool calls_blas() const { return false; }
  /// Short label for tables (the run or file name).
  const std::string& label() const { return label_; }
  void set_label(std::string l) { label_ = std::move(l); }

 private:
  std::string label_;
};

/// Loads a policy from a run directory, a weights file (nn::save_weights) or an exported
/// TorchScript file (.pt). A .pt that hyperrl exported flies through the hand-written forward of
/// its weights (the run's own path: the same episodes as its weights file), unless
/// `module_forward`; any other module through its TorchScript forward. Throws
/// hyperrl::CheckpointError when nothing loadable is found.
std::unique_ptr<Policy> load_policy(const std::string& path, bool module_forward = false);
/// The label a policy file or run directory gets in every table: the directory name, or the file
/// name without `.pt`, `.weights` or `.weights.bin`.
std::string policy_label(const std::string& path);

/// The zero-action policy (the trim command): a baseline and a test double.
std::unique_ptr<Policy> trim_policy();

/// The built-in controllers that fly wherever a policy does: "autopilot" (the classical autopilot,
/// env/autopilot.h) and "autopilot_lambda" (its failure-aware form, which reads λ).
bool is_builtin_controller(const std::string& name);
/// One of them, built for the environment `cfg` (its aircraft, scales and step); throws
/// hyperrl::Error for another name.
std::unique_ptr<Policy> builtin_controller(const std::string& name, const env::EnvConfig& cfg);
/// What `hyperrl eval` and `fly` accept as a policy: a built-in controller's name (built for
/// `cfg`), else a run directory or policy file (load_policy).
std::unique_ptr<Policy> load_policy_or_controller(const std::string& path,
                                                  const env::EnvConfig& cfg,
                                                  bool module_forward = false);

/// `inner` shown λ = 0 (the nominal vector: no failure) whatever failure the episode applies. The
/// change of the error against the same policy with the true λ measures how much the policy uses
/// its conditioning (docs/statistics.md). Keeps the inner label.
std::unique_ptr<Policy> with_nominal_lambda(std::unique_ptr<Policy> inner);

/// `inner`, also measuring the Jacobian ∂a/∂λ by central differences (step h) on every state it
/// is asked about: its mean Frobenius norm, and the mean |∂a/∂λ_j| summed over the actions per λ
/// component. 12 more forwards per call.
class LambdaSensitivity final : public Policy {
 public:
  explicit LambdaSensitivity(Policy& inner, float h = 1e-2f);
  void act(const float* obs, const float* lam, int n, float* actions) override;
  void start(const uint8_t* first, int n) override { inner_.start(first, n); }
  bool calls_blas() const override { return inner_.calls_blas(); }
  double cost() const override { return 13.0 * inner_.cost(); }  // 12 more forwards per call
  int64_t states() const { return states_; }
  double mean_norm() const;  // mean ‖∂a/∂λ‖_F over the states (NaN if none)
  std::vector<double> mean_component() const;  // per λ component j: mean Σ_i |∂a_i/∂λ_j|

 private:
  Policy& inner_;
  float h_;
  int64_t states_ = 0;
  double norm_sum_ = 0.0;
  std::vector<double> comp_sum_;
  std::vector<float> lam_, plus_, minus_;
};

/// One protocol run.
struct ProtocolOptions {
  /// The fixed set to fly (build it with env::EnvConfig::eval_set); must be bounded and not train.
  env::EpisodeSet episodes = env::EnvConfig{}.eval_set(env::Protocol::kStatic, 1000);
  int rows = 1000;  // episodes flown at once (rows of the batch), >= 1
  int threads = 2;  // environment worker threads
};

/// Progress: (episodes done, episodes total).
using Progress = std::function<void(int64_t, int64_t)>;

/// Flies the protocol's fixed set with `policy`; one record per episode, ordered by episode index.
/// `cfg.mode` is forced to "eval" (no 25 m termination).
std::vector<EpisodeRecord> run_protocol(Policy& policy, const env::EnvConfig& cfg,
                                        const ProtocolOptions& opt, const Progress& progress = {});

/// Flies `episode` (one episode, e.g. opt.episodes.single(k)) alone and writes its per-step history
/// (time, state, command, reference, λ, wind, path error) as CSV. Returns the number of steps
/// written.
int64_t write_trace(Policy& policy, const env::EnvConfig& cfg, const env::EpisodeSet& episode,
                    const std::string& path);

}  // namespace hyperrl::eval
