// Trim solver for (V, κ, γ) (docs/model.md §2; the CZ-150 surrogate report §4.1): seven unknowns
// from u̇ = v̇ = ẇ = ṗ = q̇ = ṙ = 0 and ṗ_d = −V sin γ with ψ̇ = κ V cos γ, ψ = 0, no wind. Damped
// Newton / Levenberg–Marquardt on a central-difference Jacobian (Eigen), with continuation from
// straight-and-level when a direct solve fails. Nominal and stuck modes as the report's §4.5.
#pragma once

#include <string>
#include <vector>

#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/dynamics.h"

namespace hyperrl::sim {

/// Which actuator is stuck during the trim (report §4.5 modes).
enum class TrimMode {
  kNominal,            // unknowns (α, φ, θ, δE, δA, δR, n), β = 0, δA_l = δA_r = δA
  kStuckRightAileron,  // δA_r = stuck value; unknowns (α, φ, θ, δE, δA_l, δR, n), β = 0
  kStuckLeftAileron,   // δA_l = stuck value; unknowns (α, φ, θ, δE, δA_r, δR, n), β = 0
  kStuckRudder,        // δR = stuck value; unknowns (α, β, φ, θ, δE, δA, n)
};
/// "nominal", "right_aileron", "left_aileron", "rudder".
std::string to_string(TrimMode mode);

/// One trim problem.
struct TrimRequest {
  double airspeed = 21.0;  // V, m/s
  double kappa = 0.0;      // inverse horizontal turn radius, 1/m (> 0: right turn)
  double gamma = 0.0;      // flight-path angle, rad (> 0: climb)
  TrimMode mode = TrimMode::kNominal;
  double stuck_lambda = 0.0;  // λ_val: stuck deflection = λ_val · δ_max (stuck modes only)
  CoeffVector delta_C{};      // constant Δ_C, -
};

/// The requests solve_trim accepts (the CLI and the Python module take their bounds from here):
/// V in [airspeed_min, airspeed_max] m/s, |κ| <= kappa_max 1/m (a 1 m turn radius), |γ| <=
/// gamma_max rad (< π/2), |λ_val| <= 1.
struct TrimBounds {
  static constexpr double airspeed_min = 0.1, airspeed_max = 200.0;
  static constexpr double kappa_max = 1.0, gamma_max = 1.5;
};

/// Solver settings and the acceptance criteria of report §4.1.
struct TrimOptions {
  double tolerance = 1e-12;              // Newton stops when max |residual| < tolerance
  double accept = 1e-10;                 // the trim is accepted when max |residual| < accept
  int max_iterations = 60;               // per Newton solve
  int continuation_steps = 8;            // steps from straight-and-level when a direct solve fails
  bool check_validity = true;            // also require |β| <= max_beta and α < α0 − 4/M_blend
  double max_beta = 0.2617993877991494;  // 15°, the linear-β model's trust limit, rad
};

/// A trim and the reference quantities the environment needs.
struct TrimResult {
  TrimRequest request;
  StateVector x{};  // full 17-state at trim (ψ = 0, position 0; actuators at their trim values)
  Command cmd{};    // trim command [δE, δA, δR, n]; a stuck surface's entry is its stuck value
  double alpha = 0, beta = 0, phi = 0, theta = 0;  // rad
  double psi_dot = 0;                              // κ V cos γ, rad/s
  double chi_minus_psi = 0;  // course minus heading atan2(ṗ_e, ṗ_n) − ψ, rad
  double thrust = 0;         // N
  double torque = 0;         // N m
  Vec3 specific_force{};     // F/m at trim, body axes, m/s^2
  Vec3 velocity_ned{};       // inertial velocity, m/s
  double residual = 0;       // max |residual| of the seven equations
  int iterations = 0;        // Newton iterations of the final solve
};

/// Solves one trim. `seed` (optional) starts Newton from a neighbouring trim. Throws SolverError
/// naming (V, κ, γ, mode, λ) if no trim is found or a control/validity limit is violated.
TrimResult solve_trim(const Aircraft& ac, const TrimRequest& req, const TrimOptions& opt = {},
                      const TrimResult* seed = nullptr);

/// The seven trim equations at unknowns z (ordering per TrimMode), for tests and diagnostics.
std::array<double, 7> trim_residual(const Aircraft& ac, const TrimRequest& req,
                                    const std::array<double, 7>& z);

/// The κ×γ grid at airspeed V (row-major: kappa outer, gamma inner), each trim continued from its
/// neighbour.
std::vector<TrimResult> solve_trim_grid(const Aircraft& ac, double airspeed,
                                        const std::vector<double>& kappas,
                                        const std::vector<double>& gammas,
                                        const TrimOptions& opt = {});

/// The grid as the surrogate report's §4.2 markdown table (header + one row per trim): κ, γ, α, φ,
/// θ, δE, δA (δA_eff), δR, n, n/n_max, T, χ−ψ [deg], max surface use, residual.
std::string trim_table(const Aircraft& ac, const std::vector<TrimResult>& trims);

}  // namespace hyperrl::sim
