// Scalar single-aircraft dynamics: air data, forces and moments, the 17-state derivative and the
// RK4 step (with the two-piece control-delay step). Equations: docs/model.md §1 (order of
// operations as its Appendix A). The batched SoA kernel (batch.h) runs the same inline equations.
// Frames: NED inertial, body x fwd / y right / z down, ZYX Euler angles; wind is inertial (NED).
#pragma once

#include <array>

#include "hyperrl/sim/aircraft.h"

namespace hyperrl::sim {

/// Index of each entry of the 17-state vector X = [x(12), δ(5)].
// clang-format off
enum StateIndex : int {
  kPn = 0, kPe, kPd,      // NED position, m
  kU, kV, kW,             // body velocity, m/s
  kPhi, kTheta, kPsi,     // ZYX Euler angles, rad
  kP, kQ, kR,             // body rates, rad/s
  kDE, kDAl, kDAr, kDR,   // surface actuator outputs (elevator, left/right aileron, rudder), rad
  kN,                     // propeller speed actuator output, rev/s
  kStateSize
};
// clang-format on
/// Index of each actuator within δ = [δE, δA_l, δA_r, δR, n] (state index = kDE + actuator).
enum ActuatorIndex : int { kActE = 0, kActAl, kActAr, kActR, kActN, kNumActuators };
/// Index of each command entry δ_cmd = [δE, δA, δR, n]; one aileron command drives both servos.
enum CommandIndex : int { kCmdE = 0, kCmdA, kCmdR, kCmdN, kNumCommands };

using StateVector = std::array<double, kStateSize>;  // see StateIndex
using Command = std::array<double, kNumCommands>;    // [dE rad, dA rad, dR rad, n rev/s]
using Vec3 = std::array<double, 3>;
using CoeffVector = std::array<double, 6>;  // Δ_C = [ΔC_X, ΔC_Y, ΔC_Z, ΔC_l, ΔC_m, ΔC_n], -

/// Stuck actuators: a stuck actuator's state is held at `value` exactly and ignores commands.
struct StuckSet {
  std::array<bool, kNumActuators> stuck{};    // per ActuatorIndex
  std::array<double, kNumActuators> value{};  // held deflection, rad (n: rev/s)
};

/// Everything held constant over a step besides the command.
struct StepInputs {
  Vec3 wind_ned{};        // inertial wind, NED, m/s
  CoeffVector delta_C{};  // additive coefficient perturbations, -
  StuckSet stuck;         // failures
};

/// Air data and aerodynamic bookkeeping of one force evaluation.
struct AirData {
  double airspeed = 0;   // V_r, m/s
  double alpha = 0;      // rad
  double beta = 0;       // rad
  double qbar = 0;       // dynamic pressure, Pa
  double thrust = 0;     // T, N
  double torque = 0;     // Q, N m
  double Jinv = 0;       // inverse advance ratio nD/V_r, -
  double sigma = 0;      // stall blend, -
  CoeffVector C_aero{};  // [C_X C_Y C_Z C_l C_m C_n] aero incl. Δ_C, excl. propeller, -
};

/// Body-axis force (gravity excluded) and moment about the CG.
struct ForcesMoments {
  Vec3 force{};   // N
  Vec3 moment{};  // N m
};

/// Forces and moments at state X (its actuator entries are the surface/prop outputs).
ForcesMoments forces_moments(const Aircraft& ac, const StateVector& X, const Vec3& wind_ned,
                             const CoeffVector& delta_C, AirData* air = nullptr);

/// Full 17-state derivative for command `cmd` (clipped to the limits here, then the lags); stuck
/// actuators get derivative 0. Does not overwrite stuck states: see apply_stuck().
StateVector derivatives(const Aircraft& ac, const StateVector& X, const Command& cmd,
                        const StepInputs& in, AirData* air = nullptr);

/// Clips a command to the actuator limits (surfaces ±max, n in [n_min, n_max]).
Command clip_command(const Aircraft& ac, const Command& cmd);

/// Overwrites stuck actuator states with their stuck values.
void apply_stuck(StateVector& X, const StuckSet& stuck);

/// One classic RK4 step of length dt with everything held (stuck states are applied first).
StateVector rk4_step(const Aircraft& ac, const StateVector& X, const Command& cmd,
                     const StepInputs& in, double dt);

/// The delayed step: `prev_cmd` acts for the first `delay` s (0 <= delay <= dt), `cmd` for the
/// rest; two RK4 pieces of lengths delay and dt - delay.
StateVector rk4_step_delayed(const Aircraft& ac, const StateVector& X, const Command& prev_cmd,
                             const Command& cmd, const StepInputs& in, double dt, double delay);

/// Body-to-NED rotation R_Ib (rows = NED axes) for ZYX Euler angles.
std::array<Vec3, 3> rotation_ned_from_body(double phi, double theta, double psi);

/// Specific force f = F/m (body axes, non-gravitational): the accelerometer reading, m/s^2.
Vec3 specific_force(const Aircraft& ac, const StateVector& X, const Vec3& wind_ned,
                    const CoeffVector& delta_C);

/// Inertial (NED) velocity R_Ib [u v w], m/s.
Vec3 velocity_ned(const StateVector& X);

}  // namespace hyperrl::sim
