// Dryden turbulence, MIL-F-8785C low-altitude model (MIL-F-8785C §3.7; Beard & McLain §4.4), with
// filter coefficients at V_nom and an exact discretisation (docs/model.md §3):
//   u (first order):  Gauss–Markov x⁺ = a x + σ√(1−a²) ξ, a = e^{−VΔt/L};
//   v, w (second order): x⁺ = Φ x + L_q ξ (2 normals), Φ = e^{AΔt} and L_q L_qᵀ = ∫
//   e^{As}BBᵀe^{Aᵀs}ds from Van Loan's block exponential; y = C x. Initial states are drawn from
//   the stationary law.
// Gusts are body-axis velocities (m/s) of the air mass; the caller rotates them to NED.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "hyperrl/core/rng.h"
#include "hyperrl/env/batch_rng.h"
#include "hyperrl/env/env_config.h"

namespace hyperrl::env {

/// Turbulence intensities and scale lengths (MIL-F-8785C low altitude, h in feet inside).
struct DrydenScales {
  double sigma_u = 0, sigma_v = 0, sigma_w = 0;  // gust standard deviations, m/s
  double L_u = 0, L_v = 0, L_w = 0;              // scale lengths, m
};

/// σ_w = 0.1 W20, σ_u = σ_v = σ_w / (0.177 + 0.000823 h)^0.4, L_u = L_v = h / (0.177 + 0.000823
/// h)^1.2, L_w = h (h in ft).
DrydenScales mil8785c_low_altitude(double w20_kt, double altitude_m);

/// Analytic one-sided temporal power spectral densities, (m/s)²/Hz, at f Hz for airspeed V: the
/// MIL-F-8785C spatial spectra Φ(Ω) mapped with Ω = 2πf/V, G(f) = (2π/V) Φ(2πf/V).
double dryden_psd_u(const DrydenScales& s, double V, double f_hz);
double dryden_psd_v(const DrydenScales& s, double V, double f_hz, bool second_order = true);
double dryden_psd_w(const DrydenScales& s, double V, double f_hz);

/// Exact discretisation of H(s) = σ√(3V/L) (s + V/(√3 L)) / (s + V/L)² driven by unit white noise,
/// realised as ẋ1 = x2, ẋ2 = −a²x1 − 2a x2 + n, y = σ√(3a)(a/√3 x1 + x2), a = V/L.
struct SecondOrderFilter {
  double Phi[2][2] = {};  // state transition e^{AΔt}, -
  double Lq[2][2] = {};   // lower Cholesky factor of the step noise covariance, -
  double C[2] = {};       // output row, m/s per state unit
  double P0[2][2] = {};   // lower Cholesky factor of the stationary covariance
};
SecondOrderFilter discretise_second_order(double sigma, double L, double V, double dt);

/// The three channels, discretised once per environment.
struct DrydenDiscrete {
  DrydenScales scales;
  double V = 0, dt = 0;  // airspeed the coefficients use (V_nom), m/s; step, s
  bool v_second_order = true;
  double a_u = 0, b_u = 0;  // u: x⁺ = a x + b ξ
  double a_v = 0, b_v = 0;  // v when first order
  SecondOrderFilter v, w;   // v when second order; w

  static DrydenDiscrete make(const DrydenConfig& cfg, double V, double dt);
};

/// SoA filter states and gust outputs of a batch (each array one double per row).
struct DrydenLanes {
  double* xu = nullptr;                           // u state (= gust), m/s
  double* xv[2] = {nullptr, nullptr};             // v states (first order: xv[0] = gust)
  double* xw[2] = {nullptr, nullptr};             // w states
  double* gust[3] = {nullptr, nullptr, nullptr};  // body-axis gust [u, v, w], m/s
};

/// Advances rows [begin, end) by one step. Every row draws exactly 3 normal pairs (6 words) from
/// its stream, whatever the channel orders. Vectorised across rows.
void dryden_step(const DrydenDiscrete& d, const DrydenLanes& x, const RngLanes& rng,
                 std::size_t begin, std::size_t end);

/// Sets row `row` to a draw from the stationary distribution (5 normals from `rng`) and fills its
/// gust outputs.
void dryden_init_row(const DrydenDiscrete& d, const DrydenLanes& x, std::size_t row, Rng& rng);

/// Zeroes the states and gusts of rows [begin, end) (turbulence switched off).
void dryden_zero(const DrydenLanes& x, std::size_t begin, std::size_t end);

/// One gust time series of a single row, as `hyperrl turbulence` writes it and the Python module
/// returns it: samples k = 0..steps at t = k·dt, the stationary start drawn from Rng(seed, 0).
struct DrydenSeries {
  DrydenDiscrete filter;     // the discretisation at the config's V_nom and Δt
  std::vector<double> gust;  // [steps + 1, 3] body-axis gusts u, v, w, m/s (row-major)
  int64_t samples() const { return static_cast<int64_t>(gust.size() / 3); }
};
DrydenSeries dryden_series(const EnvConfig& cfg, uint64_t seed, int64_t steps);

}  // namespace hyperrl::env
