// Batched SoA stepping of docs/model.md §1 (equations of motion) and §3 (control delay),
// vectorised: blocks of kLanes rows copied into aligned locals, one `omp simd` loop whose body is
// branch-free (commands clipped as they are copied in, stuck actuators as a 0/1 multiply), sin and
// cos from one inline reduction (vmath::sincos), sin α and cos α as ratios of the air-relative
// velocity, and glibc's exp, atan2 and asin through simd-declared aliases that GCC maps to
// libmvec. Built with -fopenmp-simd -fno-math-errno -ffp-contract=off (never
// -ffast-math: the non-finite flag needs NaN semantics).
#include "hyperrl/sim/batch.h"

#include <cstdlib>
#include <cstring>
#include <stdexcept>

#include "hyperrl/core/error.h"
#include "hyperrl/core/vmath.h"
#include "model_impl.h"

namespace hyperrl::sim {
namespace {

constexpr std::size_t L = BatchSim::kLanes;

/// Maths policy of the vector kernel.
struct VectorMath {
  static HYPERRL_SIM_INLINE double atan2(double y, double x) { return hyperrl_vatan2(y, x); }
  static HYPERRL_SIM_INLINE double asin(double x) { return hyperrl_vasin(x); }
  static HYPERRL_SIM_INLINE double sqrt(double x) { return __builtin_sqrt(x); }
  static HYPERRL_SIM_INLINE void sincos(double x, double& s, double& c) { vmath::sincos(x, s, c); }
  /// the stall blend's e1 = exp(2 M α0) / e2 (Aircraft::blend_e12): one exp instead of two (no
  /// overflow for |α| ≤ π at the airframe's M α0 = 14)
  static HYPERRL_SIM_INLINE void blend_exps(const Aircraft& ac, double alpha, double& e1,
                                            double& e2) {
    e2 = hyperrl_vexp(ac.p.M_blend * (alpha + ac.p.alpha0));
    e1 = ac.blend_e12 / e2;
  }
  /// sin and cos of alpha = atan2(y, x) as y/h and x/h, h = √(x² + y²) (cos 0 = 1 at h = 0):
  /// a division instead of two more trigonometric calls, equal to them within a few ulp
  static HYPERRL_SIM_INLINE void sincos_of_atan2(double y, double x, double /*alpha*/, double& s,
                                                 double& c) {
    const double h = __builtin_sqrt(x * x + y * y);
    const double at0 = h == 0.0 ? 1.0 : 0.0;
    const double inv = 1.0 / (h + at0);
    s = y * inv;
    c = x * inv + at0;
  }
};

// Array layout inside the single buffer (each array padded_ doubles).
enum Slot : std::size_t {
  kSlotX = 0,
  kSlotCmd = kSlotX + kStateSize,
  kSlotCmdPrev = kSlotCmd + kNumCommands,
  kSlotWind = kSlotCmdPrev + kNumCommands,
  kSlotDeltaC = kSlotWind + 3,
  kSlotMask = kSlotDeltaC + 6,
  kSlotValue = kSlotMask + kNumActuators,
  kSlotDelay = kSlotValue + kNumActuators,
  kSlotAirspeed = kSlotDelay + 1,
  kSlotAlpha,
  kSlotBeta,
  kSlotF = kSlotBeta + 1,
  kSlotVned = kSlotF + 3,
  kSlotFlags = kSlotVned + 3,  // uint8 flags live in the last slot's bytes
  kNumSlots = kSlotFlags + 1,
};
// Arrays that define a row's evolution (saved by save_state): state and inputs.
constexpr std::size_t kNumSavedSlots = kSlotAirspeed;

/// Aligned views of one block of L rows, gathered from / scattered to the SoA arrays.
struct Block {
  alignas(64) double X[kStateSize][L];
  alignas(64) double cmd[kNumCommands][L];
  alignas(64) double prev[kNumCommands][L];
  alignas(64) double wind[3][L];
  alignas(64) double dC[6][L];
  alignas(64) double mask[kNumActuators][L];
  alignas(64) double value[kNumActuators][L];
  alignas(64) double delay[L];
  alignas(64) double out[9][L];  // airspeed, alpha, beta, f_body(3), v_ned(3)
  alignas(64) double bad[L];
};

/// Post-step outputs of one row from its state (air data, specific force, inertial velocity).
HYPERRL_SIM_INLINE void row_outputs(const Aircraft& ac, Block& b, std::size_t j, const double* X,
                                    const double* wind, const double* dC) {
  double cf, sf, ct, st, cps, sps;
  VectorMath::sincos(X[kPhi], sf, cf);
  VectorMath::sincos(X[kTheta], st, ct);
  VectorMath::sincos(X[kPsi], sps, cps);
  double R[9], F[3], Mo[3];
  rot_ned_from_body(cf, sf, ct, st, cps, sps, R);
  detail::Aux aux;
  detail::forces_moments<VectorMath>(ac, X, wind, dC, R, F, Mo, aux);
  b.out[0][j] = aux.Va;
  b.out[1][j] = aux.alpha;
  b.out[2][j] = aux.beta;
  b.out[3][j] = F[0] / ac.p.mass;
  b.out[4][j] = F[1] / ac.p.mass;
  b.out[5][j] = F[2] / ac.p.mass;
  double vn[3];
  ned_from_body(R, X + kU, vn);
  b.out[6][j] = vn[0];
  b.out[7][j] = vn[1];
  b.out[8][j] = vn[2];
}

/// One row of the step. Kept out of the simd loop's own scope so that its local arrays are plain
/// locals (scalarised after inlining), not "omp simd arrays", which GCC 12 cannot vectorise.
template <bool kDelay, bool kOutputs>
HYPERRL_SIM_INLINE void row_step(const Aircraft& ac, Block& b, std::size_t j, double dt) {
  double X[kStateSize], cc[kNumCommands], wind[3], dC[6], keep[kNumActuators];
#pragma GCC unroll 17
  for (int k = 0; k < kStateSize; ++k) X[k] = b.X[k][j];
#pragma GCC unroll 4
  for (int k = 0; k < kNumCommands; ++k) cc[k] = b.cmd[k][j];
#pragma GCC unroll 3
  for (int k = 0; k < 3; ++k) wind[k] = b.wind[k][j];
#pragma GCC unroll 6
  for (int k = 0; k < 6; ++k) dC[k] = b.dC[k][j];
    // stuck actuators: state := value (m = 1) or unchanged (m = 0), derivative scaled by 1 - m
#pragma GCC unroll 5
  for (int a = 0; a < kNumActuators; ++a) {
    const double m = b.mask[a][j];
    keep[a] = 1.0 - m;
    X[kDE + a] = X[kDE + a] * keep[a] + m * b.value[a][j];
  }
  if constexpr (kDelay) {
    double cp[kNumCommands];
#pragma GCC unroll 4
    for (int k = 0; k < kNumCommands; ++k) cp[k] = b.prev[k][j];
    const double d = b.delay[j];
    detail::rk4<VectorMath>(ac, X, cp, wind, dC, keep, d);
    detail::rk4<VectorMath>(ac, X, cc, wind, dC, keep, dt - d);
  } else {
    detail::rk4<VectorMath>(ac, X, cc, wind, dC, keep, dt);
  }
  // non-finite flag: x - x is NaN exactly when x is NaN or inf
  double s = 0.0;
#pragma GCC unroll 17
  for (int k = 0; k < kStateSize; ++k) {
    b.X[k][j] = X[k];
    s += X[k] - X[k];
  }
  b.bad[j] = (s != s) ? 1.0 : 0.0;
  if constexpr (kOutputs) row_outputs(ac, b, j, X, wind, dC);
}

/// The vectorised loop: steps the L rows of `b` in place.
template <bool kDelay, bool kOutputs>
void step_block(const Aircraft& ac, Block& b, double dt) {
#pragma omp simd
  for (std::size_t j = 0; j < L; ++j) row_step<kDelay, kOutputs>(ac, b, j, dt);
}

/// Outputs only of one row.
HYPERRL_SIM_INLINE void row_outputs_only(const Aircraft& ac, Block& b, std::size_t j) {
  double X[kStateSize], wind[3], dC[6];
#pragma GCC unroll 17
  for (int k = 0; k < kStateSize; ++k) X[k] = b.X[k][j];
#pragma GCC unroll 3
  for (int k = 0; k < 3; ++k) wind[k] = b.wind[k][j];
#pragma GCC unroll 6
  for (int k = 0; k < 6; ++k) dC[k] = b.dC[k][j];
  row_outputs(ac, b, j, X, wind, dC);
}

/// Outputs only (no integration) of the L rows of `b`.
void outputs_block(const Aircraft& ac, Block& b) {
#pragma omp simd
  for (std::size_t j = 0; j < L; ++j) row_outputs_only(ac, b, j);
}

std::size_t round_up(std::size_t n) { return (n + L - 1) / L * L; }

}  // namespace

void BatchSim::Free::operator()(double* p) const { std::free(p); }

BatchSim::BatchSim(const Aircraft& aircraft, std::size_t rows, BatchOptions options)
    : ac_(aircraft), opt_(options), rows_(rows), padded_(round_up(rows < 1 ? 1 : rows)) {
  if (!(opt_.dt > 0.0)) throw Error("BatchSim: dt must be > 0, got " + std::to_string(opt_.dt));
  num_arrays_ = kNumSlots;
  const std::size_t bytes = num_arrays_ * padded_ * sizeof(double);
  buf_.reset(static_cast<double*>(std::aligned_alloc(64, bytes)));
  if (!buf_) throw std::bad_alloc();
  std::memset(buf_.get(), 0, bytes);
  bind();
  // every row (padding included) starts in benign cruise so padding lanes never divide by zero
  for (std::size_t i = 0; i < padded_; ++i) x[kU][i] = ac_.p.V_nom > 0 ? ac_.p.V_nom : 20.0;
  update_outputs(0, padded_);
}

BatchSim::BatchSim(BatchSim&& o) noexcept
    : ac_(std::move(o.ac_)),
      opt_(o.opt_),
      rows_(o.rows_),
      padded_(o.padded_),
      num_arrays_(o.num_arrays_),
      buf_(std::move(o.buf_)) {
  bind();
}

BatchSim& BatchSim::operator=(BatchSim&& o) noexcept {
  ac_ = std::move(o.ac_);
  opt_ = o.opt_;
  rows_ = o.rows_;
  padded_ = o.padded_;
  num_arrays_ = o.num_arrays_;
  buf_ = std::move(o.buf_);
  bind();
  return *this;
}

BatchSim::~BatchSim() = default;

void BatchSim::bind() {
  double* base = buf_.get();
  auto slot = [&](std::size_t s) { return base ? base + s * padded_ : nullptr; };
  for (int k = 0; k < kStateSize; ++k) x[k] = slot(kSlotX + k);
  for (int k = 0; k < kNumCommands; ++k) {
    cmd[k] = slot(kSlotCmd + k);
    cmd_prev[k] = slot(kSlotCmdPrev + k);
  }
  for (int k = 0; k < 3; ++k) {
    wind[k] = slot(kSlotWind + k);
    f_body[k] = slot(kSlotF + k);
    v_ned[k] = slot(kSlotVned + k);
  }
  for (int k = 0; k < 6; ++k) delta_C[k] = slot(kSlotDeltaC + k);
  for (int a = 0; a < kNumActuators; ++a) {
    stuck_mask[a] = slot(kSlotMask + a);
    stuck_value[a] = slot(kSlotValue + a);
  }
  delay = slot(kSlotDelay);
  airspeed = slot(kSlotAirspeed);
  alpha = slot(kSlotAlpha);
  beta = slot(kSlotBeta);
  nonfinite = reinterpret_cast<uint8_t*>(slot(kSlotFlags));
}

void BatchSim::step(ThreadPool* pool) {
  // Below kMinRowsPerWorker rows per worker the pool's hand-off costs more than the work; the
  // result is the same either way (rows never depend on the slicing).
  constexpr std::size_t kMinRowsPerWorker = 128;
  if (pool && pool->size() > 1 && padded_ >= kMinRowsPerWorker * std::size_t(pool->size())) {
    pool->parallel_for(
        padded_, [this](int, std::size_t b, std::size_t e) { step_slice(b, e); }, L);
  } else {
    step_slice(0, padded_);
  }
}

void BatchSim::step_slice(std::size_t begin, std::size_t end) {
  if (begin % L != 0) throw Error("BatchSim::step_slice: begin must be a multiple of kLanes");
  end = round_up(end);
  if (end > padded_) end = padded_;
  if (begin >= end) return;
  const AircraftParams& p = ac_.p;
  const double lo[kNumCommands] = {-p.dE_max, -p.dA_max, -p.dR_max, p.n_min};
  const double hi[kNumCommands] = {p.dE_max, p.dA_max, p.dR_max, p.n_max};
  const double dt = opt_.dt;
  Block b;
  for (std::size_t base = begin; base < end; base += L) {
    // gather
    for (int k = 0; k < kStateSize; ++k) std::memcpy(b.X[k], x[k] + base, sizeof(b.X[k]));
    for (int k = 0; k < kNumCommands; ++k) {  // commands clipped to the limits on the way in
      const double l = lo[k], h = hi[k];
      for (std::size_t j = 0; j < L; ++j) b.cmd[k][j] = detail::sat(cmd[k][base + j], l, h);
      if (opt_.control_delay)
        for (std::size_t j = 0; j < L; ++j) b.prev[k][j] = detail::sat(cmd_prev[k][base + j], l, h);
    }
    for (int k = 0; k < 3; ++k) std::memcpy(b.wind[k], wind[k] + base, sizeof(b.wind[k]));
    for (int k = 0; k < 6; ++k) std::memcpy(b.dC[k], delta_C[k] + base, sizeof(b.dC[k]));
    for (int a = 0; a < kNumActuators; ++a) {
      std::memcpy(b.mask[a], stuck_mask[a] + base, sizeof(b.mask[a]));
      std::memcpy(b.value[a], stuck_value[a] + base, sizeof(b.value[a]));
    }
    if (opt_.control_delay) {
      for (std::size_t j = 0; j < L; ++j) b.delay[j] = detail::sat(delay[base + j], 0.0, dt);
    }
    // integrate
    if (opt_.control_delay) {
      if (opt_.outputs)
        step_block<true, true>(ac_, b, dt);
      else
        step_block<true, false>(ac_, b, dt);
    } else {
      if (opt_.outputs)
        step_block<false, true>(ac_, b, dt);
      else
        step_block<false, false>(ac_, b, dt);
    }
    // scatter
    for (int k = 0; k < kStateSize; ++k) std::memcpy(x[k] + base, b.X[k], sizeof(b.X[k]));
    for (std::size_t j = 0; j < L; ++j) nonfinite[base + j] = b.bad[j] != 0.0 ? 1 : 0;
    if (opt_.outputs) {
      std::memcpy(airspeed + base, b.out[0], sizeof(b.out[0]));
      std::memcpy(alpha + base, b.out[1], sizeof(b.out[1]));
      std::memcpy(beta + base, b.out[2], sizeof(b.out[2]));
      for (int k = 0; k < 3; ++k) {
        std::memcpy(f_body[k] + base, b.out[3 + k], sizeof(b.out[0]));
        std::memcpy(v_ned[k] + base, b.out[6 + k], sizeof(b.out[0]));
      }
    }
    for (int k = 0; k < kNumCommands; ++k)
      std::memcpy(cmd_prev[k] + base, cmd[k] + base, L * sizeof(double));
  }
}

void BatchSim::update_outputs(std::size_t begin, std::size_t end) {
  begin = begin / L * L;
  end = round_up(end);
  if (end > padded_) end = padded_;
  Block b;
  for (std::size_t base = begin; base < end; base += L) {
    for (int k = 0; k < kStateSize; ++k) std::memcpy(b.X[k], x[k] + base, sizeof(b.X[k]));
    for (int k = 0; k < 3; ++k) std::memcpy(b.wind[k], wind[k] + base, sizeof(b.wind[k]));
    for (int k = 0; k < 6; ++k) std::memcpy(b.dC[k], delta_C[k] + base, sizeof(b.dC[k]));
    outputs_block(ac_, b);
    std::memcpy(airspeed + base, b.out[0], sizeof(b.out[0]));
    std::memcpy(alpha + base, b.out[1], sizeof(b.out[1]));
    std::memcpy(beta + base, b.out[2], sizeof(b.out[2]));
    for (int k = 0; k < 3; ++k) {
      std::memcpy(f_body[k] + base, b.out[3 + k], sizeof(b.out[0]));
      std::memcpy(v_ned[k] + base, b.out[6 + k], sizeof(b.out[0]));
    }
  }
}

void BatchSim::update_row_outputs(std::size_t begin, std::size_t end) {
  if (end > padded_) end = padded_;
  for (std::size_t i = begin; i < end; ++i) {
    const StateVector X = state(i);
    const Vec3 w = {wind[0][i], wind[1][i], wind[2][i]};
    CoeffVector dc;
    for (int j = 0; j < 6; ++j) dc[j] = delta_C[j][i];
    AirData air;
    const ForcesMoments fm = forces_moments(ac_, X, w, dc, &air);
    airspeed[i] = air.airspeed;
    alpha[i] = air.alpha;
    beta[i] = air.beta;
    const Vec3 vn = velocity_ned(X);
    for (int j = 0; j < 3; ++j) {
      f_body[j][i] = fm.force[j] / ac_.p.mass;
      v_ned[j][i] = vn[j];
    }
    double s = 0.0;  // x - x is NaN exactly when x is NaN or inf
    for (int k = 0; k < kStateSize; ++k) s += X[k] - X[k];
    nonfinite[i] = (s != s) ? 1 : 0;
  }
}

void BatchSim::set_state(std::size_t row, const StateVector& X) {
  for (int k = 0; k < kStateSize; ++k) x[k][row] = X[k];
}

StateVector BatchSim::state(std::size_t row) const {
  StateVector X;
  for (int k = 0; k < kStateSize; ++k) X[k] = x[k][row];
  return X;
}

void BatchSim::set_command(std::size_t row, const Command& c) {
  for (int k = 0; k < kNumCommands; ++k) cmd[k][row] = cmd_prev[k][row] = c[k];
}

Command BatchSim::command(std::size_t row) const {
  Command c;
  for (int k = 0; k < kNumCommands; ++k) c[k] = cmd[k][row];
  return c;
}

void BatchSim::set_inputs(std::size_t row, const StepInputs& in) {
  for (int k = 0; k < 3; ++k) wind[k][row] = in.wind_ned[k];
  for (int k = 0; k < 6; ++k) delta_C[k][row] = in.delta_C[k];
  for (int a = 0; a < kNumActuators; ++a) {
    stuck_mask[a][row] = in.stuck.stuck[a] ? 1.0 : 0.0;
    stuck_value[a][row] = in.stuck.value[a];
  }
}

StepInputs BatchSim::inputs(std::size_t row) const {
  StepInputs in;
  for (int k = 0; k < 3; ++k) in.wind_ned[k] = wind[k][row];
  for (int k = 0; k < 6; ++k) in.delta_C[k] = delta_C[k][row];
  for (int a = 0; a < kNumActuators; ++a) {
    in.stuck.stuck[a] = stuck_mask[a][row] != 0.0;
    in.stuck.value[a] = stuck_value[a][row];
  }
  return in;
}

std::string BatchSim::save_state() const {
  const std::size_t bytes = kNumSavedSlots * padded_ * sizeof(double);
  return std::string(reinterpret_cast<const char*>(buf_.get()), bytes);
}

void BatchSim::load_state(const std::string& blob) {
  const std::size_t bytes = kNumSavedSlots * padded_ * sizeof(double);
  if (blob.size() != bytes)
    throw CheckpointError("BatchSim::load_state: expected " + std::to_string(bytes) +
                          " bytes for " + std::to_string(rows_) + " rows, got " +
                          std::to_string(blob.size()));
  std::memcpy(buf_.get(), blob.data(), bytes);
  update_outputs(0, padded_);
}

}  // namespace hyperrl::sim
