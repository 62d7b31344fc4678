// GAE as SB3's RolloutBuffer.compute_returns_and_advantage (float32, same operation order).
#include "hyperrl/rl/gae.h"

#include <cmath>
#include <limits>
#include <vector>

namespace hyperrl::rl {

void compute_gae(int64_t T, int64_t N, const float* rewards, const float* values,
                 const uint8_t* dones, const float* last_values, double gamma, double gae_lambda,
                 float* advantages, float* returns) {
  // numpy float32 array ⊗ Python float: the scalar is rounded to float32 first.
  const float g = static_cast<float>(gamma);
  const float gl = static_cast<float>(gamma * gae_lambda);
  std::vector<float> last_gae(static_cast<size_t>(N), 0.0f);
  for (int64_t t = T - 1; t >= 0; --t) {
    const float* next_values = (t == T - 1) ? last_values : values + (t + 1) * N;
    for (int64_t i = 0; i < N; ++i) {
      const int64_t k = t * N + i;
      const float next_non_terminal = 1.0f - static_cast<float>(dones[k]);
      // delta = r + γ V' (1 − d) − V, evaluated left to right as numpy does.
      const float delta = (rewards[k] + (g * next_values[i]) * next_non_terminal) - values[k];
      last_gae[i] = delta + (gl * next_non_terminal) * last_gae[i];
      advantages[k] = last_gae[i];
    }
  }
  for (int64_t k = 0; k < T * N; ++k) returns[k] = advantages[k] + values[k];
}

void add_time_limit_bootstrap(float* rewards, const int64_t* idx, const float* final_values,
                              int64_t n, double gamma) {
  const float g = static_cast<float>(gamma);
  for (int64_t j = 0; j < n; ++j) rewards[idx[j]] += g * final_values[j];
}

double explained_variance(const float* y_pred, const float* y_true, int64_t n) {
  if (n <= 0) return std::numeric_limits<double>::quiet_NaN();
  double my = 0.0, md = 0.0;
  for (int64_t i = 0; i < n; ++i) {
    my += y_true[i];
    md += static_cast<double>(y_true[i]) - y_pred[i];
  }
  my /= static_cast<double>(n);
  md /= static_cast<double>(n);
  double vy = 0.0, vd = 0.0;
  for (int64_t i = 0; i < n; ++i) {
    const double a = y_true[i] - my;
    const double d = (static_cast<double>(y_true[i]) - y_pred[i]) - md;
    vy += a * a;
    vd += d * d;
  }
  if (vy == 0.0) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - vd / vy;
}

void explained_variance_sums(const float* y_pred, const float* y_true, int64_t n, double sums[5]) {
  for (int k = 0; k < 5; ++k) sums[k] = 0.0;
  sums[0] = static_cast<double>(n);
  for (int64_t i = 0; i < n; ++i) {
    const double y = y_true[i], d = y - y_pred[i];
    sums[1] += y;
    sums[2] += y * y;
    sums[3] += d;
    sums[4] += d * d;
  }
}

double explained_variance_from_sums(const double s[5]) {
  if (s[0] <= 0.0) return std::numeric_limits<double>::quiet_NaN();
  const double vy = s[2] / s[0] - (s[1] / s[0]) * (s[1] / s[0]);
  const double vd = s[4] / s[0] - (s[3] / s[0]) * (s[3] / s[0]);
  if (vy <= 0.0) return std::numeric_limits<double>::quiet_NaN();
  return 1.0 - vd / vy;
}

}  // namespace hyperrl::rl
