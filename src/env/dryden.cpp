// Dryden turbulence (MIL-F-8785C low altitude): scales, analytic spectra, exact discretisation via
// Van Loan (C. F. Van Loan, "Computing integrals involving the matrix exponential", IEEE TAC 1978)
// and the batched, vectorised step.
#include "hyperrl/env/dryden.h"

#include <cmath>
#include <string>

// Eigen's AVX-512 GEMM kernels (instantiated here by the 4x4 matrix exponential) trip GCC 12's
// -Wmaybe-uninitialized inside the intrinsics headers; the warning is spurious.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <unsupported/Eigen/MatrixFunctions>

#include "hyperrl/core/error.h"
#include "vmath.h"

namespace hyperrl::env {
namespace {
constexpr double kFt = 0.3048;          // m per ft
constexpr double kKt = 0.514444444444;  // m/s per kt
constexpr double kPi = 3.141592653589793;
}  // namespace

DrydenScales mil8785c_low_altitude(double w20_kt, double altitude_m) {
  const double h_ft = altitude_m / kFt;
  const double base = 0.177 + 0.000823 * h_ft;
  DrydenScales s;
  s.sigma_w = 0.1 * w20_kt * kKt;
  s.sigma_u = s.sigma_v = s.sigma_w / std::pow(base, 0.4);
  s.L_u = s.L_v = h_ft / std::pow(base, 1.2) * kFt;
  s.L_w = altitude_m;
  return s;
}

double dryden_psd_u(const DrydenScales& s, double V, double f_hz) {
  // Φ_u(Ω) = σ² (2L/π) / (1 + (LΩ)²)
  const double Om = 2.0 * kPi * f_hz / V;
  const double phi = s.sigma_u * s.sigma_u * (2.0 * s.L_u / kPi) / (1.0 + s.L_u * s.L_u * Om * Om);
  return 2.0 * kPi / V * phi;
}

namespace {
/// Φ(Ω) = σ² (L/π) (1 + 3(LΩ)²) / (1 + (LΩ)²)², mapped to Hz.
double psd_second(double sigma, double L, double V, double f_hz) {
  const double Om = 2.0 * kPi * f_hz / V;
  const double x = L * L * Om * Om;
  const double phi = sigma * sigma * (L / kPi) * (1.0 + 3.0 * x) / ((1.0 + x) * (1.0 + x));
  return 2.0 * kPi / V * phi;
}
}  // namespace

double dryden_psd_v(const DrydenScales& s, double V, double f_hz, bool second_order) {
  if (second_order) return psd_second(s.sigma_v, s.L_v, V, f_hz);
  DrydenScales t = s;
  t.sigma_u = s.sigma_v;
  t.L_u = s.L_v;
  return dryden_psd_u(t, V, f_hz);
}

double dryden_psd_w(const DrydenScales& s, double V, double f_hz) {
  return psd_second(s.sigma_w, s.L_w, V, f_hz);
}

SecondOrderFilter discretise_second_order(double sigma, double L, double V, double dt) {
  if (!(L > 0) || !(V > 0) || !(dt > 0))
    throw Error("Dryden: scale length, airspeed and dt must be > 0");
  const double a = V / L;
  Eigen::Matrix2d A;
  A << 0.0, 1.0, -a * a, -2.0 * a;
  Eigen::Vector2d B(0.0, 1.0);
  // Van Loan: expm([[-A, BBᵀ], [0, Aᵀ]] dt) = [[·, F12], [0, F22]]; Φ = F22ᵀ, Q = Φ F12
  Eigen::Matrix4d M = Eigen::Matrix4d::Zero();
  M.block<2, 2>(0, 0) = -A * dt;
  M.block<2, 2>(0, 2) = B * B.transpose() * dt;
  M.block<2, 2>(2, 2) = A.transpose() * dt;
  const Eigen::Matrix4d E = M.exp();
  const Eigen::Matrix2d Phi = E.block<2, 2>(2, 2).transpose();
  Eigen::Matrix2d Q = Phi * E.block<2, 2>(0, 2);
  Q = 0.5 * (Q + Q.transpose());
  Eigen::LLT<Eigen::Matrix2d> llt(Q);
  if (llt.info() != Eigen::Success)
    throw Error("Dryden: step noise covariance not positive definite");
  const Eigen::Matrix2d Lq = llt.matrixL();
  SecondOrderFilter f;
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      f.Phi[i][j] = Phi(i, j);
      f.Lq[i][j] = Lq(i, j);
    }
  const double k = sigma * std::sqrt(3.0 * a);
  f.C[0] = k * a / std::sqrt(3.0);
  f.C[1] = k;
  // stationary covariance of the realisation: diag(1/(4a³), 1/(4a))
  f.P0[0][0] = std::sqrt(1.0 / (4.0 * a * a * a));
  f.P0[1][1] = std::sqrt(1.0 / (4.0 * a));
  return f;
}

DrydenDiscrete DrydenDiscrete::make(const DrydenConfig& cfg, double V, double dt) {
  DrydenDiscrete d;
  d.scales = mil8785c_low_altitude(cfg.w20_kt, cfg.altitude_m);
  d.V = V;
  d.dt = dt;
  d.v_second_order = cfg.v_model == "second_order";
  d.a_u = std::exp(-V * dt / d.scales.L_u);
  d.b_u = d.scales.sigma_u * std::sqrt(1.0 - d.a_u * d.a_u);
  d.a_v = std::exp(-V * dt / d.scales.L_v);
  d.b_v = d.scales.sigma_v * std::sqrt(1.0 - d.a_v * d.a_v);
  d.v = discretise_second_order(d.scales.sigma_v, d.scales.L_v, V, dt);
  d.w = discretise_second_order(d.scales.sigma_w, d.scales.L_w, V, dt);
  return d;
}

void dryden_step(const DrydenDiscrete& d, const DrydenLanes& x, const RngLanes& rng,
                 std::size_t begin, std::size_t end) {
  const double au = d.a_u, bu = d.b_u;
  const double av = d.a_v, bv = d.b_v;
  const bool v2 = d.v_second_order;
  const SecondOrderFilter fv = d.v, fw = d.w;
  double* __restrict xu = x.xu;
  double* __restrict xv0 = x.xv[0];
  double* __restrict xv1 = x.xv[1];
  double* __restrict xw0 = x.xw[0];
  double* __restrict xw1 = x.xw[1];
  double* __restrict gu = x.gust[0];
  double* __restrict gv = x.gust[1];
  double* __restrict gw = x.gust[2];
  uint64_t* __restrict s0 = rng.s[0];
  uint64_t* __restrict s1 = rng.s[1];
  uint64_t* __restrict s2 = rng.s[2];
  uint64_t* __restrict s3 = rng.s[3];
  // the order choice is uniform over the batch: two loops without a branch inside
  if (v2) {
#pragma omp simd
    for (std::size_t i = begin; i < end; ++i) {
      RngWords w{s0[i], s1[i], s2[i], s3[i]};
      double n0, n1, n2, n3, n4, n5;
      vm::normal_pair(w, n0, n1);
      vm::normal_pair(w, n2, n3);
      vm::normal_pair(w, n4, n5);
      s0[i] = w.s0, s1[i] = w.s1, s2[i] = w.s2, s3[i] = w.s3;
      const double u = au * xu[i] + bu * n0;
      const double v0 = fv.Phi[0][0] * xv0[i] + fv.Phi[0][1] * xv1[i] + fv.Lq[0][0] * n1;
      const double v1 =
          fv.Phi[1][0] * xv0[i] + fv.Phi[1][1] * xv1[i] + fv.Lq[1][0] * n1 + fv.Lq[1][1] * n2;
      const double w0 = fw.Phi[0][0] * xw0[i] + fw.Phi[0][1] * xw1[i] + fw.Lq[0][0] * n3;
      const double w1 =
          fw.Phi[1][0] * xw0[i] + fw.Phi[1][1] * xw1[i] + fw.Lq[1][0] * n3 + fw.Lq[1][1] * n4;
      (void)n5;
      xu[i] = u;
      xv0[i] = v0;
      xv1[i] = v1;
      xw0[i] = w0;
      xw1[i] = w1;
      gu[i] = u;
      gv[i] = fv.C[0] * v0 + fv.C[1] * v1;
      gw[i] = fw.C[0] * w0 + fw.C[1] * w1;
    }
  } else {
#pragma omp simd
    for (std::size_t i = begin; i < end; ++i) {
      RngWords w{s0[i], s1[i], s2[i], s3[i]};
      double n0, n1, n2, n3, n4, n5;
      vm::normal_pair(w, n0, n1);
      vm::normal_pair(w, n2, n3);
      vm::normal_pair(w, n4, n5);
      s0[i] = w.s0, s1[i] = w.s1, s2[i] = w.s2, s3[i] = w.s3;
      const double u = au * xu[i] + bu * n0;
      const double v0 = av * xv0[i] + bv * n1;
      const double w0 = fw.Phi[0][0] * xw0[i] + fw.Phi[0][1] * xw1[i] + fw.Lq[0][0] * n3;
      const double w1 =
          fw.Phi[1][0] * xw0[i] + fw.Phi[1][1] * xw1[i] + fw.Lq[1][0] * n3 + fw.Lq[1][1] * n4;
      (void)n2;
      (void)n5;
      xu[i] = u;
      xv0[i] = v0;
      xv1[i] = 0.0;
      xw0[i] = w0;
      xw1[i] = w1;
      gu[i] = u;
      gv[i] = v0;
      gw[i] = fw.C[0] * w0 + fw.C[1] * w1;
    }
  }
}

void dryden_init_row(const DrydenDiscrete& d, const DrydenLanes& x, std::size_t i, Rng& rng) {
  const double n0 = rng.normal(), n1 = rng.normal(), n2 = rng.normal(), n3 = rng.normal(),
               n4 = rng.normal();
  x.xu[i] = d.scales.sigma_u * n0;
  if (d.v_second_order) {
    x.xv[0][i] = d.v.P0[0][0] * n1;
    x.xv[1][i] = d.v.P0[1][0] * n1 + d.v.P0[1][1] * n2;
    x.gust[1][i] = d.v.C[0] * x.xv[0][i] + d.v.C[1] * x.xv[1][i];
  } else {
    x.xv[0][i] = d.scales.sigma_v * n1;
    x.xv[1][i] = 0.0;
    x.gust[1][i] = x.xv[0][i];
  }
  x.xw[0][i] = d.w.P0[0][0] * n3;
  x.xw[1][i] = d.w.P0[1][0] * n3 + d.w.P0[1][1] * n4;
  x.gust[0][i] = x.xu[i];
  x.gust[2][i] = d.w.C[0] * x.xw[0][i] + d.w.C[1] * x.xw[1][i];
}

void dryden_zero(const DrydenLanes& x, std::size_t begin, std::size_t end) {
  for (std::size_t i = begin; i < end; ++i) {
    x.xu[i] = x.xv[0][i] = x.xv[1][i] = x.xw[0][i] = x.xw[1][i] = 0.0;
    x.gust[0][i] = x.gust[1][i] = x.gust[2][i] = 0.0;
  }
}

DrydenSeries dryden_series(const EnvConfig& cfg, uint64_t seed, int64_t steps) {
  if (steps < 0) throw Error("dryden_series: steps must be >= 0, got " + std::to_string(steps));
  DrydenSeries out{DrydenDiscrete::make(cfg.dryden, cfg.path.airspeed_mps, cfg.dt), {}};
  double st[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  uint64_t w[4];
  DrydenLanes lanes;
  lanes.xu = &st[0];
  lanes.xv[0] = &st[1];
  lanes.xv[1] = &st[2];
  lanes.xw[0] = &st[3];
  lanes.xw[1] = &st[4];
  for (int k = 0; k < 3; ++k) lanes.gust[k] = &st[5 + k];
  RngLanes rng;
  for (int k = 0; k < 4; ++k) rng.s[k] = &w[k];
  Rng r(seed, 0);
  dryden_init_row(out.filter, lanes, 0, r);
  rng.set(0, r);
  out.gust.reserve(static_cast<std::size_t>(steps + 1) * 3);
  for (int64_t k = 0; k <= steps; ++k) {
    out.gust.insert(out.gust.end(), {st[5], st[6], st[7]});
    dryden_step(out.filter, lanes, rng, 0, 1);
  }
  return out;
}

}  // namespace hyperrl::env
