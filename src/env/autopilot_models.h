// The classical autopilot's design models (docs/autopilot.md): the reduced single-input models
// of its loops, shared by the gain design (autopilot_design.cpp) and the loop checks
// (autopilot_analysis.cpp), and the constants and clamp the control law (autopilot.cpp) uses.
// Private to the env library.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <cstddef>
#include <vector>

#include "hyperrl/env/autopilot.h"

namespace hyperrl::env::autopilot_detail {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kG = 9.80665;

inline double clamp(double v, double lo, double hi) { return std::min(std::max(v, lo), hi); }

/// A reduced single-input linear model ẋ = A x + B u (the design model of one loop).
struct DesignModel {
  Eigen::MatrixXd A;
  Eigen::VectorXd B;
};

/// The row vector e_i of length n.
Eigen::RowVectorXd unit(int n, int i);
/// The longitudinal rows and columns (w, q, θ) of the Jacobian, input δE (the actuator state).
DesignModel pitch_model(const Linearization& L);
/// (w, q, θ, h, ∫h) with the pitch loop closed; input θ_c.
DesignModel altitude_model(const Linearization& L, const AutopilotGains& g);
/// (v, p, r, φ, ∫β) with the roll loop closed (course open); input δR (the actuator state).
DesignModel rudder_model(const Linearization& L, const AutopilotGains& g);
/// The course model with the cross-track error e_y in place of ∫χ: the L1 loop's design model
/// (input φ_c).
DesignModel cross_track_model(const Linearization& L, const AutopilotGains& g);
/// The linear L1 law φ_c = −(2 V² / (g L1)) (χ + e_y / L1) on cross_track_model's state.
Eigen::RowVectorXd l1_row(const Linearization& L, const AutopilotDesign& d);
/// The step of y = C x for ẋ = A x + B (a unit step), sampled every dt (RK4, 40 pieces a step).
std::vector<double> model_step(const DesignModel& m, const Eigen::RowVectorXd& C, double dt,
                               std::size_t n);

}  // namespace hyperrl::env::autopilot_detail
