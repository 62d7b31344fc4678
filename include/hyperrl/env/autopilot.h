// A classical autopilot on the flight task (docs/autopilot.md): successive loop closure in the
// structure of Beard & McLain, *Small Unmanned Aircraft* (2012), ch. 6 (autopilot), with L1 path
// guidance (Park, Deyst & How 2004), and gains designed from the surrogate's linearisation at the
// nominal trim. It flies the same episodes as the policies and sees exactly what they see: the
// 34-entry observation (measured − reference errors, the trim feed-forward δ_ref, κ and γ of the
// segment, the course; docs/model.md §6) and, in its failure-aware form, λ. Its output is the
// policies' action a = (δ_cmd − δ_ref) / s, so the environment applies its clip, delay and lags
// to both alike. Batched over rows; plain C++ (no torch).
#pragma once

#include <array>
#include <climits>
#include <complex>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <tuple>
#include <vector>

#include "hyperrl/env/env_config.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/dynamics.h"
#include "hyperrl/sim/trim.h"

namespace hyperrl::env {

/// The 17-state linear model about a trim, ẋ = A δx + B δu (δu = [δE, δA, δR, n] commands, the
/// actuator lags included), by central differences of sim::derivatives; plus the textbook's
/// transfer-function coefficients read from it (Beard & McLain §5.4 notation).
struct Linearization {
  sim::TrimResult trim;
  std::array<std::array<double, sim::kStateSize>, sim::kStateSize> A{};
  std::array<std::array<double, sim::kNumCommands>, sim::kStateSize> B{};
  double V = 0;  // trim airspeed, m/s
  // roll: p/δA = a_φ2 / (s + a_φ1), the rate through both ailerons' states
  double a_phi1 = 0, a_phi2 = 0;
  // pitch: θ/δE = a_θ3 / (s² + a_θ1 s + a_θ2) in the textbook's α ≈ θ (for the record: the
  // pitch and altitude loops are placed on the (w, q, θ, h) rows of A instead)
  double a_theta1 = 0, a_theta2 = 0, a_theta3 = 0;
  // airspeed: V/n = a_V2 / (s + a_V1), through the propeller speed state
  double a_V1 = 0, a_V2 = 0;
  double fy_beta = 0;  // ∂f_y/∂β of the specific force: the sideslip estimate β̂ = Δf_y / fy_beta
};

/// Linearises the aircraft about `trim` (no wind, Δ_C = 0).
Linearization linearize(const sim::Aircraft& ac, const sim::TrimResult& trim);

/// The design targets: natural frequencies (rad/s) and damping ratios of each loop, the loop
/// separations of the outer loops, and the guidance and limit settings (docs/autopilot.md §2).
struct AutopilotDesign {
  double roll_wn = 10.0, roll_zeta = 0.8;
  double pitch_wn = 3.0;                          // the attitude's real pole (rad/s): its bandwidth
  double short_period_zeta = 0.8;                 // the short period's damping at its own frequency
  double altitude_wn = 0.8, altitude_zeta = 0.9;  // ω_h, well inside ω_θ
  double airspeed_wn = 1.2, airspeed_zeta = 0.9;
  double dutch_roll_wn = 6.0, dutch_roll_zeta = 0.6, sideslip_integrator = 1.0;  // poles
  double l1_m = 30.0;  // L1 distance of the guidance, m (the cross-track loop's ω = √2 V / L1)
  double phi_max = 0.7853981633974483;   // bank command limit around the reference, rad (45°)
  double bank_max = 1.1344640137963142;  // absolute bank command limit, rad (65°)
  // and the bank a level turn can hold at this airspeed on this share of C_L,max:
  // cos φ_max = (V_stall / V)² / lift_margin (the stall-speed envelope of a turn)
  double lift_margin = 0.8;
  // lift protection: the lift coefficient the accelerometer and airspeed give,
  // Ĉ_L = −m f_z / (q̄ S), is held below lift_margin · C_L,max by nose-down elevator
  // cl_gain · (Ĉ_L − limit) (and the altitude integrator stops while it acts)
  double cl_gain = 2.0;  // rad of elevator per unit of C_L above the limit
  // elevator stop: never more nose-up than the elevator that trims the pitching moment at
  // alpha_margin · α_stall, δE = −(C_m0 + C_mα α) / C_mδE (a static α limit: no vane needed)
  double alpha_margin = 0.8;
  double theta_max = 0.15;       // pitch command limit around the reference, rad (8.6°)
  double surface_rate = 4.0;     // command rate limit of the surfaces, rad/s
  double throttle_rate = 400.0;  // command rate limit of the propeller speed, rev/s²
};

/// The gains the design gives: roll and airspeed by Beard & McLain's ch. 6 formulas; pitch,
/// altitude and the rudder by placing each loop's poles on its rows of the Jacobian (w, q, θ, h
/// for the longitudinal loops, v, p, r, φ with the roll loop closed for the rudder).
struct AutopilotGains {
  double kp_phi = 0, kd_phi = 0;
  double kp_theta = 0, kd_theta = 0, K_theta_dc = 0;
  double kp_h = 0, ki_h = 0;
  double kp_V = 0, ki_V = 0;
  double k_beta = 0, k_r = 0, ki_beta = 0;  // δR = −k_beta β̂ − k_r Δr − ki_beta ∫β̂
};
AutopilotGains design_gains(const Linearization& lin, const AutopilotDesign& d);

/// What one row's control law reads, in physical units (errors are measured − reference).
struct ApInputs {
  double e_p = 0, e_q = 0, e_r = 0;  // body-rate errors, rad/s
  double e_V = 0;                    // airspeed − V_nom, m/s
  double e_phi = 0, e_theta = 0;     // attitude errors, rad
  double e_h = 0;                    // altitude − reference altitude, m
  double e_y = 0;                    // cross-track error, m (> 0: right of the path)
  double e_chi = 0;                  // course − path course, rad (wrapped)
  double e_fy = 0, e_fz = 0;         // lateral and normal specific-force errors, m/s²
  std::array<double, 4> ref{};       // δ_ref: the trim command of the segment
  double kappa = 0, gamma = 0;       // the segment's curvature (1/m) and flight-path angle (rad)
};

/// The episode state of one row: integrators and the last command.
struct ApState {
  double i_h = 0, i_V = 0, i_beta = 0;
  std::array<double, 4> last{};  // last command offset from δ_ref (rate limit); NaN: none yet
  bool fresh = true;
  // the segment's and the failure's trims, looked up again only when their keys change
  std::pair<int, int> seg{INT32_MIN, INT32_MIN};              // (κ, γ) in steps of 1e-4
  std::pair<double, double> seg_trim{};                       // its reference bank and f_z
  std::tuple<int, int, int, int> ff_key{INT32_MIN, 0, 0, 0};  // (surface, λ · 32, κ, γ)
  std::array<double, 4> ff{};                                 // its feed-forward
};

/// The controller. `failure_aware` adds the failure-aware terms: the stuck-surface trim from
/// sim::solve_trim as feed-forward (per segment κ, γ and λ, cached) and the aileron gains
/// scheduled on how many ailerons are free; a stuck rudder's loop is opened.
class Autopilot {
 public:
  Autopilot(const EnvConfig& cfg, const sim::Aircraft& ac, bool failure_aware,
            const AutopilotDesign& design = {});

  /// Rows whose `first[i]` is set start an episode (their integrators reset).
  void start(const uint8_t* first, int n);
  /// obs [n, 34], lam [n, 6] -> actions [n, 4] (the policies' action space).
  void act(const float* obs, const float* lam, int n, float* actions);

  /// One row's command offset from δ_ref (rad, rad, rad, rev/s) for inputs `in` and failure
  /// vector `lam` (null: nominal), updating `st`: the law itself, for tests on the bare simulator.
  std::array<double, 4> law(const ApInputs& in, const float* lam, ApState& st);
  /// The inputs of one observation row.
  ApInputs inputs(const float* obs) const;

  const Linearization& linearization() const { return lin_; }
  const AutopilotGains& gains() const { return gains_; }
  const AutopilotDesign& design() const { return design_; }
  const sim::Aircraft& aircraft() const { return ac_; }
  double dt() const { return dt_; }

 private:
  /// The feed-forward's key: the stuck surface (0 right aileron, 1 left aileron, 2 rudder; −1
  /// none, or not failure-aware), λ in steps of 1/32, and the segment `seg`.
  std::tuple<int, int, int, int> ff_key(const float* lam, std::pair<int, int> seg) const;
  /// Stuck-surface trim − nominal trim command for `key` (zero without a failure), cached.
  std::array<double, 4> feed_forward(const std::tuple<int, int, int, int>& key);
  /// A segment's reference bank and normal specific force: the nominal trim's φ and f_z at
  /// (V_nom, κ, γ), cached.
  std::pair<double, double> reference_trim(std::pair<int, int> seg);

  sim::Aircraft ac_;
  AutopilotDesign design_;
  Linearization lin_;
  AutopilotGains gains_;
  bool aware_;
  double dt_, V_, V_stall_, CL_max_, dE_stop_;
  std::array<double, kObsDim> scale_{};
  std::array<double, kActDim> act_scale_{};
  CommandLimits limits_{};
  std::vector<ApState> rows_;
  // failure-aware feed-forward: (actuator, λ step, κ step, γ step) -> stuck − nominal trim command
  std::map<std::tuple<int, int, int, int>, std::array<double, 4>> ff_;
  std::map<std::pair<int, int>, std::pair<double, double>> ref_trim_;
  std::mutex ff_mutex_;
};

/// The loops the design is checked on (docs/autopilot.md §3).
enum class ApLoop { kRoll, kCrossTrack, kPitch, kAltitude, kAirspeed, kSideslip };
const char* to_string(ApLoop loop);

/// A command step of one loop about straight-and-level trim, with the loop's outer loops open (the
/// step enters as that loop's command) and every other loop closed: the regulated variable's
/// deviation y(t) (rad, rad, rad, m, m/s) flown by the control law on the linear model (`linear`)
/// or on the nonlinear simulator (sim::rk4_step, no wind, no noise, no delay), beside the design's
/// second-order response y_design(t) (Beard & McLain's closed-loop transfer function of that loop).
struct StepResponse {
  std::vector<double> t, y, y_design;
  double amplitude = 0;
  /// max |y − other| over the samples, over the step size.
  double max_error(const std::vector<double>& other) const;
};
StepResponse step_response(Autopilot& ap, ApLoop loop, double amplitude, double seconds,
                           bool linear);

/// Stability margins of one loop, broken at its input, from the design's reduced model with the
/// actuator's first-order lag and the computer's delay (half a step of sample-and-hold plus one
/// step of control delay, e^{−s 1.5 Δt}).
struct LoopMargins {
  double crossover_radps = 0;  // where |L| = 1
  double phase_margin_deg = 0;
  double gain_margin_db = 0;  // +inf when the phase never reaches −180°
};
LoopMargins loop_margins(const Autopilot& ap, ApLoop loop);
/// The poles of one loop's closed design model (the reduced model its gains were placed on).
std::vector<std::complex<double>> design_poles(const Autopilot& ap, ApLoop loop);

}  // namespace hyperrl::env
