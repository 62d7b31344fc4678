// Scalar single-aircraft dynamics (docs/model.md §1 Airframe and equations of motion) on top of the
// shared inline equations.
#include "hyperrl/sim/dynamics.h"

#include <cmath>

#include "model_impl.h"

namespace hyperrl::sim {
namespace {

using detail::ScalarMath;

void keep_factors(const StuckSet& s, double* keep) {
  for (int a = 0; a < kNumActuators; ++a) keep[a] = s.stuck[a] ? 0.0 : 1.0;
}

void rotation(const StateVector& X, double* R) {
  rot_ned_from_body(std::cos(X[kPhi]), std::sin(X[kPhi]), std::cos(X[kTheta]), std::sin(X[kTheta]),
                    std::cos(X[kPsi]), std::sin(X[kPsi]), R);
}

void fill_air(const detail::Aux& a, AirData* air) {
  if (!air) return;
  air->airspeed = a.Va;
  air->alpha = a.alpha;
  air->beta = a.beta;
  air->qbar = a.qbar;
  air->thrust = a.T;
  air->torque = a.Q;
  air->Jinv = a.Jinv;
  air->sigma = a.sigma;
  for (int i = 0; i < 6; ++i) air->C_aero[i] = a.C[i];
}

}  // namespace

ForcesMoments forces_moments(const Aircraft& ac, const StateVector& X, const Vec3& wind_ned,
                             const CoeffVector& delta_C, AirData* air) {
  double R[9];
  rotation(X, R);
  ForcesMoments fm;
  detail::Aux aux;
  detail::forces_moments<ScalarMath>(ac, X.data(), wind_ned.data(), delta_C.data(), R,
                                     fm.force.data(), fm.moment.data(), aux);
  fill_air(aux, air);
  return fm;
}

Command clip_command(const Aircraft& ac, const Command& c) {
  const AircraftParams& p = ac.p;
  return {detail::sat(c[kCmdE], -p.dE_max, p.dE_max), detail::sat(c[kCmdA], -p.dA_max, p.dA_max),
          detail::sat(c[kCmdR], -p.dR_max, p.dR_max), detail::sat(c[kCmdN], p.n_min, p.n_max)};
}

StateVector derivatives(const Aircraft& ac, const StateVector& X, const Command& cmd,
                        const StepInputs& in, AirData* air) {
  const Command cc = clip_command(ac, cmd);
  double keep[kNumActuators];
  keep_factors(in.stuck, keep);
  StateVector Xd;
  detail::Aux aux;
  detail::derivs<ScalarMath>(ac, X.data(), cc.data(), in.wind_ned.data(), in.delta_C.data(), keep,
                             Xd.data(), aux);
  fill_air(aux, air);
  return Xd;
}

void apply_stuck(StateVector& X, const StuckSet& stuck) {
  for (int a = 0; a < kNumActuators; ++a)
    if (stuck.stuck[a]) X[kDE + a] = stuck.value[a];
}

StateVector rk4_step(const Aircraft& ac, const StateVector& X0, const Command& cmd,
                     const StepInputs& in, double dt) {
  StateVector X = X0;
  apply_stuck(X, in.stuck);
  const Command cc = clip_command(ac, cmd);
  double keep[kNumActuators];
  keep_factors(in.stuck, keep);
  detail::rk4<ScalarMath>(ac, X.data(), cc.data(), in.wind_ned.data(), in.delta_C.data(), keep, dt);
  return X;
}

StateVector rk4_step_delayed(const Aircraft& ac, const StateVector& X0, const Command& prev_cmd,
                             const Command& cmd, const StepInputs& in, double dt, double delay) {
  StateVector X = X0;
  apply_stuck(X, in.stuck);
  const Command cp = clip_command(ac, prev_cmd), cc = clip_command(ac, cmd);
  double keep[kNumActuators];
  keep_factors(in.stuck, keep);
  const double d = detail::sat(delay, 0.0, dt);
  detail::rk4<ScalarMath>(ac, X.data(), cp.data(), in.wind_ned.data(), in.delta_C.data(), keep, d);
  detail::rk4<ScalarMath>(ac, X.data(), cc.data(), in.wind_ned.data(), in.delta_C.data(), keep,
                          dt - d);
  return X;
}

std::array<Vec3, 3> rotation_ned_from_body(double phi, double theta, double psi) {
  double R[9];
  rot_ned_from_body(std::cos(phi), std::sin(phi), std::cos(theta), std::sin(theta), std::cos(psi),
                    std::sin(psi), R);
  return {{{R[0], R[1], R[2]}, {R[3], R[4], R[5]}, {R[6], R[7], R[8]}}};
}

Vec3 specific_force(const Aircraft& ac, const StateVector& X, const Vec3& wind_ned,
                    const CoeffVector& delta_C) {
  const ForcesMoments fm = forces_moments(ac, X, wind_ned, delta_C);
  return {fm.force[0] / ac.p.mass, fm.force[1] / ac.p.mass, fm.force[2] / ac.p.mass};
}

Vec3 velocity_ned(const StateVector& X) {
  double R[9];
  rotation(X, R);
  Vec3 v;
  ned_from_body(R, &X[kU], v.data());
  return v;
}

}  // namespace hyperrl::sim
