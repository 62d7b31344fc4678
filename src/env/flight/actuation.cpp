// Actuation stage (docs/model.md §2 Actuators, failures and trim): a = clip(action, −1, 1),
// δ_cmd = clip(δ_ref + a ⊙ s, limits), the control margin of δ_cmd and the barrier and rate terms
// of the reward (docs/model.md §7); the optional α limiter on the elevator the aircraft receives
// (docs/model.md §2); failure inputs from λ.
#include "../vmath.h"
#include "hyperrl/env/observation.h"
#include "stages.h"

namespace hyperrl::env::flight {

void actuate(const FlightModel& m, FlightData& d, sim::BatchSim& sim, const float* actions,
             std::size_t b, std::size_t e) {
  // rows past N keep action 0
  const std::size_t eN = std::min(e, m.N);
  for (std::size_t i = b; i < eN; ++i)
    for (int j = 0; j < 4; ++j) d.act[j][i] = actions[i * 4 + j];
  const Consts c = m.k;
  double* act[4] = {d.act[0], d.act[1], d.act[2], d.act[3]};
  double* cmd[4] = {d.cmd[0], d.cmd[1], d.cmd[2], d.cmd[3]};
  double* mar[4] = {d.margin[0], d.margin[1], d.margin[2], d.margin[3]};
  double* ref[4] = {d.ref_cmd[0], d.ref_cmd[1], d.ref_cmd[2], d.ref_cmd[3]};
  double* scmd[4] = {sim.cmd[0], sim.cmd[1], sim.cmd[2], sim.cmd[3]};
  const double* __restrict al = sim.alpha;  // true α after the last step (the limiter's input)
  double* __restrict rin = d.r_input;
#pragma omp simd
  for (std::size_t i = b; i < e; ++i) {
    double rate = 0.0, barrier = 0.0;
#pragma GCC unroll 4
    for (int j = 0; j < 4; ++j) {
      const double a = vm::clip(act[j][i], -1.0, 1.0);
      const double r = ref[j][i];
      const double u = vm::clip(r + a * c.s[j], c.lo[j], c.hi[j]);
      const double du = (u - cmd[j][i]) * c.inv_rate[j];
      rate += du * du;
      const double mg = control_margin(u, r, c.lo[j], c.hi[j]);
      barrier += vm::log(mg + c.eps);
      mar[j][i] = mg;
      cmd[j][i] = u;
      scmd[j][i] = u;
    }
    rin[i] = c.k3 * barrier - c.k4 * rate;
    // the α limiter (gain 0 when off: the elevator command is the policy's, exactly)
    const double push = c.alpha_gain * vm::max(al[i] - c.alpha_limit, 0.0);
    scmd[0][i] = vm::clip(cmd[0][i] + push, c.lo[0], c.hi[0]);
  }
}

void set_failure(const FlightModel& m, FlightData& d, sim::BatchSim& sim, std::size_t i,
                 const double lam[kLamDim]) {
  for (int j = 0; j < kLamDim; ++j) d.lam[j][i] = lam[j];
  for (int a = 0; a < sim::kNumActuators; ++a) {
    sim.stuck_mask[a][i] = 0.0;
    sim.stuck_value[a][i] = 0.0;
  }
  for (int f = 0; f < kFailableSurfaces; ++f) {
    if (lam[lam_fail(f)] != 0.0) {
      const sim::ActuatorIndex a = actuator_index(f);
      sim.stuck_mask[a][i] = 1.0;
      sim.stuck_value[a][i] = lam[lam_val(f)] * m.ac.actuator_max(a);
    }
  }
}

}  // namespace hyperrl::env::flight
