// Batched structure-of-arrays simulator: N aircraft of one airframe stepped together with RK4
// (docs/model.md §1; the optional two-piece control-delay step of §3). Rows are aircraft;
// every array below holds padded_rows() doubles (N rounded up to a multiple of kLanes), 64-byte
// aligned. Padding rows are dummies that keep every real row on the same vector code path, so a
// row's result is bit-identical for any N and any thread count. step() allocates nothing.
//
// Usage (the env owns the loop):
//   BatchSim sim(aircraft, n_envs, {/*dt*/ 0.04, /*control_delay*/ true, /*outputs*/ true});
//   sim.set_state(i, x0); sim.x[kU][i] = ...; sim.cmd[kCmdE][i] = ...;   // write rows
//   sim.step(&pool);                  // or sim.step_slice(begin, end) from your own worker slice
//   if (sim.nonfinite[i]) ...;        // reset that row; others are unaffected
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "hyperrl/core/thread_pool.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/dynamics.h"

namespace hyperrl::sim {

/// Fixed choices of one batch.
struct BatchOptions {
  double dt = 0.04;            // step length, s
  bool control_delay = false;  // true: cmd_prev acts for delay[i] s, then cmd (two RK4 pieces)
  bool outputs = true;         // true: fill airspeed/alpha/beta/f_body/v_ned after each step
};

class BatchSim {
 public:
  /// Vector width the batch is padded to (8 doubles = one AVX-512 register).
  static constexpr std::size_t kLanes = 8;

  /// N = rows aircraft. Initial state: every row flies straight ahead at u = V_nom, everything else
  /// 0; commands 0; no wind, Δ_C, failure or delay.
  BatchSim(const Aircraft& aircraft, std::size_t rows, BatchOptions options = {});
  BatchSim(BatchSim&&) noexcept;
  BatchSim& operator=(BatchSim&&) noexcept;
  BatchSim(const BatchSim&) = delete;
  BatchSim& operator=(const BatchSim&) = delete;
  ~BatchSim();

  std::size_t rows() const { return rows_; }
  std::size_t padded_rows() const { return padded_; }
  const Aircraft& aircraft() const { return ac_; }
  const BatchOptions& options() const { return opt_; }

  // ---- State (integrated), [padded_rows] each, indexed by StateIndex -------------------------
  // x[kPn..kPd] NED position m; x[kU..kW] body velocity m/s; x[kPhi..kPsi] Euler angles rad;
  // x[kP..kR] body rates rad/s; x[kDE..kDR] surface outputs rad; x[kN] propeller speed rev/s.
  double* x[kStateSize];

  // ---- Inputs, held over a step, [padded_rows] each -----------------------------------------
  double* cmd[kNumCommands];          // new command [dE rad, dA rad, dR rad, n rev/s], unclipped
  double* cmd_prev[kNumCommands];     // previous command (acts for delay s); step() copies cmd here
  double* wind[3];                    // inertial wind [north, east, down], m/s
  double* delta_C[6];                 // [ΔC_X, ΔC_Y, ΔC_Z, ΔC_l, ΔC_m, ΔC_n], -
  double* stuck_mask[kNumActuators];  // 1.0 = actuator stuck, 0.0 = nominal (ActuatorIndex)
  double* stuck_value[kNumActuators];  // held deflection when stuck, rad (kActN: rev/s)
  double* delay;                       // control delay d in [0, dt], s (used if control_delay)

  // ---- Outputs after each step, [padded_rows] each ------------------------------------------
  uint8_t* nonfinite;  // 1 if any state entry of the row is NaN or inf after the step
  double* airspeed;    // V_r, m/s                  (outputs only)
  double* alpha;       // angle of attack, rad      (outputs only)
  double* beta;        // sideslip, rad             (outputs only)
  double* f_body[3];   // specific force F/m, body axes (accelerometer), m/s^2 (outputs only)
  double* v_ned[3];    // inertial velocity R_Ib [u v w], m/s (outputs only)

  /// Advances every row by dt: clips commands, holds stuck actuators at their value, integrates,
  /// flags non-finite rows, fills the outputs, and copies cmd into cmd_prev. With a pool the rows
  /// are split into kLanes-aligned slices, one per worker (small batches, < 128 rows per worker,
  /// run on the calling thread).
  void step(ThreadPool* pool = nullptr);
  /// The same for rows [begin, end) only; begin must be a multiple of kLanes (end is rounded up
  /// to one, within padded_rows()). Lets a caller step its own slice inside its own worker.
  void step_slice(std::size_t begin, std::size_t end);
  /// Recomputes the outputs from the current state, wind and Δ_C (e.g. after a reset) for the
  /// whole kLanes-row blocks that contain [begin, end) (neighbours in a block are recomputed too).
  void update_outputs(std::size_t begin, std::size_t end);
  /// Recomputes the outputs and the non-finite flag of exactly the rows [begin, end) from their
  /// state, wind and Δ_C, row by row with the scalar model (forces_moments, velocity_ned): for rows
  /// a caller has just set (a reset, a restored checkpoint). Its libm maths may differ from the
  /// vector outputs of step() and update_outputs() in the last bits; the flight env's results are
  /// defined with these.
  void update_row_outputs(std::size_t begin, std::size_t end);

  // ---- Row helpers (not for the hot loop) ---------------------------------------------------
  void set_state(std::size_t row, const StateVector& X);
  StateVector state(std::size_t row) const;
  void set_command(std::size_t row, const Command& c);  // sets cmd and cmd_prev
  Command command(std::size_t row) const;
  /// Sets wind, Δ_C and the failure of a row (stuck values are applied at the next step).
  void set_inputs(std::size_t row, const StepInputs& in);
  StepInputs inputs(std::size_t row) const;

  /// Every array as raw bytes (for checkpoints); load_state() requires the same rows.
  std::string save_state() const;
  void load_state(const std::string& blob);

 private:
  void bind();
  Aircraft ac_;
  BatchOptions opt_;
  std::size_t rows_ = 0, padded_ = 0, num_arrays_ = 0;
  struct Free {
    void operator()(double* p) const;
  };
  std::unique_ptr<double, Free> buf_;
};

}  // namespace hyperrl::sim
