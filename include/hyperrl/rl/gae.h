// Generalised advantage estimation (Schulman et al. 2016) exactly as Stable-Baselines3's
// RolloutBuffer.compute_returns_and_advantage: float32 arithmetic in the same operation order, so
// the results match SB3 bitwise. Time-limit bootstrapping is folded into the rewards beforehand
// (reward += γ V(final_obs) on truncated steps, SB3's OnPolicyAlgorithm.collect_rollouts). Plain
// C++.
#pragma once

#include <cstdint>

namespace hyperrl::rl {

/// Rollout arrays are row-major [T, N] (step-major). For step t of env i:
///   dones[t]       1 if the episode ended at this step (terminated or truncated), else 0;
///   values[t]      V(obs_t) as the rollout saw it; last_values [N] = V(obs_T);
///   rewards[t]     the step reward, already including γ V(final_obs) where truncated.
/// Writes advantages [T, N] and returns = advantages + values [T, N].
///   δ_t = r_t + γ V_{t+1} (1 − d_t) − V_t,  A_t = δ_t + γλ (1 − d_t) A_{t+1}.
/// γλ is formed in double and rounded once, as SB3's `self.gamma * self.gae_lambda` is.
void compute_gae(int64_t T, int64_t N, const float* rewards, const float* values,
                 const uint8_t* dones, const float* last_values, double gamma, double gae_lambda,
                 float* advantages, float* returns);

/// SB3's time-limit bootstrap: rewards[idx[j]] += γ · final_values[j] in float32 (γ rounded to
/// float32, as a float32 tensor times a Python float is), for the n truncated (not terminated)
/// steps.
void add_time_limit_bootstrap(float* rewards, const int64_t* idx, const float* final_values,
                              int64_t n, double gamma);

/// SB3's explained_variance: 1 − Var[y_true − y_pred] / Var[y_true]; NaN when Var[y_true] = 0.
/// Accumulated in double.
double explained_variance(const float* y_pred, const float* y_true, int64_t n);
/// The same from sums that add over the parts of a split sample (a world's ranks): sums[0..4] =
/// n, Σy, Σy², Σd, Σd² with d = y_true − y_pred.
void explained_variance_sums(const float* y_pred, const float* y_true, int64_t n, double sums[5]);
double explained_variance_from_sums(const double sums[5]);

}  // namespace hyperrl::rl
