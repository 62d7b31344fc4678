// Dryden turbulence against MIL-F-8785C: published scales (docs/model.md §3), the closed-form
// transition matrix, variance, autocorrelation R_u(τ) = σ_u² e^{−Vτ/L_u} and Welch PSDs vs the
// analytic spectra.
#include "hyperrl/env/dryden.h"

#include <catch2/catch.hpp>
#include <cmath>
#include <complex>
#include <vector>

#include "hyperrl/env/batch_rng.h"

using namespace hyperrl;
using namespace hyperrl::env;

namespace {

/// A batch of independent Dryden streams run with the env's own kernel.
struct Batch {
  std::size_t n;
  std::vector<double> a[8];
  std::vector<uint64_t> s[4];
  DrydenLanes lanes;
  RngLanes rng;
  explicit Batch(std::size_t rows, const DrydenDiscrete& d, uint64_t seed) : n(rows) {
    for (auto& v : a) v.assign(rows, 0.0);
    for (auto& v : s) v.assign(rows, 0);
    lanes.xu = a[0].data();
    lanes.xv[0] = a[1].data();
    lanes.xv[1] = a[2].data();
    lanes.xw[0] = a[3].data();
    lanes.xw[1] = a[4].data();
    for (int k = 0; k < 3; ++k) lanes.gust[k] = a[5 + k].data();
    for (int k = 0; k < 4; ++k) rng.s[k] = s[k].data();
    for (std::size_t i = 0; i < rows; ++i) {
      Rng r(seed, i);
      dryden_init_row(d, lanes, i, r);
      rng.set(i, r);
    }
  }
  void step(const DrydenDiscrete& d) { dryden_step(d, lanes, rng, 0, n); }
  double gust(int c, std::size_t i) const { return a[5 + c][i]; }
};

/// Radix-2 FFT (in place).
void fft(std::vector<std::complex<double>>& x) {
  const std::size_t n = x.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(x[i], x[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const double ang = -2.0 * M_PI / static_cast<double>(len);
    const std::complex<double> wl(std::cos(ang), std::sin(ang));
    for (std::size_t i = 0; i < n; i += len) {
      std::complex<double> w(1.0);
      for (std::size_t k = 0; k < len / 2; ++k) {
        const auto u = x[i + k], v = x[i + k + len / 2] * w;
        x[i + k] = u + v;
        x[i + k + len / 2] = u - v;
        w *= wl;
      }
    }
  }
}

}  // namespace

TEST_CASE("Dryden scales match MIL-F-8785C low altitude at W20 = 30 kt, h = 50 m", "[unit]") {
  const DrydenScales s = mil8785c_low_altitude(30.0, 50.0);
  // docs/model.md §3: σ_w = 1.543, σ_u = σ_v = 2.46 m/s, L_u = L_v = 202 m, L_w = 50 m
  CHECK(s.sigma_w == Approx(1.543).margin(1e-3));
  CHECK(s.sigma_u == Approx(2.46).margin(5e-3));
  CHECK(s.sigma_v == Approx(2.46).margin(5e-3));
  CHECK(s.L_u == Approx(202.0).margin(1.0));
  CHECK(s.L_w == Approx(50.0));
}

TEST_CASE("Van Loan transition matches the closed-form exponential of the Dryden filter",
          "[unit]") {
  const double V = 21.0, L = 50.0, dt = 0.04, a = V / L;
  const SecondOrderFilter f = discretise_second_order(1.5, L, V, dt);
  // e^{At} for A = [[0,1],[-a²,-2a]] (double eigenvalue -a): e^{-at}[[1+at, t],[-a²t, 1-at]]
  const double e = std::exp(-a * dt);
  CHECK(f.Phi[0][0] == Approx(e * (1 + a * dt)).epsilon(1e-12));
  CHECK(f.Phi[0][1] == Approx(e * dt).epsilon(1e-12));
  CHECK(f.Phi[1][0] == Approx(-e * a * a * dt).epsilon(1e-12));
  CHECK(f.Phi[1][1] == Approx(e * (1 - a * dt)).epsilon(1e-12));
  // stationary covariance P = diag(1/(4a³), 1/(4a)) must satisfy P = Φ P Φᵀ + Q
  const double P[2] = {1 / (4 * a * a * a), 1 / (4 * a)};
  double Q[2][2];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) Q[i][j] = f.Lq[i][0] * f.Lq[j][0] + f.Lq[i][1] * f.Lq[j][1];
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double lhs = (i == j ? P[i] : 0.0);
      const double rhs =
          f.Phi[i][0] * P[0] * f.Phi[j][0] + f.Phi[i][1] * P[1] * f.Phi[j][1] + Q[i][j];
      CHECK(rhs == Approx(lhs).margin(1e-9 * P[0]));
    }
}

TEST_CASE("Dryden variance is within 2% per channel over long runs", "[property]") {
  DrydenConfig cfg;
  const DrydenDiscrete d = DrydenDiscrete::make(cfg, 21.0, 0.04);
  Batch b(4096, d, 11);
  double sum[3] = {0, 0, 0}, sq[3] = {0, 0, 0};
  const int steps = 3000;
  std::size_t n = 0;
  for (int k = 0; k < steps; ++k) {
    b.step(d);
    for (std::size_t i = 0; i < b.n; ++i)
      for (int c = 0; c < 3; ++c) {
        const double g = b.gust(c, i);
        sum[c] += g;
        sq[c] += g * g;
      }
    n += b.n;
  }
  const double sig[3] = {d.scales.sigma_u, d.scales.sigma_v, d.scales.sigma_w};
  for (int c = 0; c < 3; ++c) {
    const double var = sq[c] / n - (sum[c] / n) * (sum[c] / n);
    INFO("channel " << c << " sigma " << std::sqrt(var) << " expected " << sig[c]);
    CHECK(std::fabs(var / (sig[c] * sig[c]) - 1.0) < 0.02);
  }
}

TEST_CASE("Dryden u autocorrelation is sigma_u^2 exp(-V tau / L_u)", "[property]") {
  DrydenConfig cfg;
  const DrydenDiscrete d = DrydenDiscrete::make(cfg, 21.0, 0.04);
  Batch b(2048, d, 5);
  const int lags[] = {25, 125, 250, 500};  // 1, 5, 10, 20 s
  const int steps = 2000;
  std::vector<std::vector<double>> hist(steps, std::vector<double>(b.n));
  for (int k = 0; k < steps; ++k) {
    b.step(d);
    for (std::size_t i = 0; i < b.n; ++i) hist[k][i] = b.gust(0, i);
  }
  const double s2 = d.scales.sigma_u * d.scales.sigma_u;
  for (int lag : lags) {
    double acc = 0;
    std::size_t n = 0;
    for (int k = 0; k + lag < steps; k += 10)
      for (std::size_t i = 0; i < b.n; ++i, ++n) acc += hist[k][i] * hist[k + lag][i];
    const double rho = acc / n / s2;
    const double expect = std::exp(-21.0 * lag * 0.04 / d.scales.L_u);
    INFO("lag " << lag * 0.04 << " s: rho " << rho << " expected " << expect);
    CHECK(std::fabs(rho - expect) < 0.03);
  }
}

TEST_CASE("Dryden Welch PSDs match the analytic MIL-F-8785C spectra", "[golden]") {
  DrydenConfig cfg;
  const double V = 21.0, dt = 0.04, fs = 1.0 / dt;
  const DrydenDiscrete d = DrydenDiscrete::make(cfg, V, dt);
  const std::size_t seg = 4096, hop = seg / 2;
  const std::size_t rows = 64, steps = seg * 8;
  Batch b(rows, d, 3);
  std::vector<std::vector<double>> x(3, std::vector<double>(rows * steps));
  for (std::size_t k = 0; k < steps; ++k) {
    b.step(d);
    for (std::size_t i = 0; i < rows; ++i)
      for (int c = 0; c < 3; ++c) x[c][i * steps + k] = b.gust(c, i);
  }
  // Welch: Hann window, 50 % overlap, one-sided density (units²/Hz)
  std::vector<double> w(seg);
  double wss = 0;
  for (std::size_t j = 0; j < seg; ++j) {
    w[j] = 0.5 - 0.5 * std::cos(2 * M_PI * j / seg);
    wss += w[j] * w[j];
  }
  for (int c = 0; c < 3; ++c) {
    std::vector<double> psd(seg / 2 + 1, 0.0);
    int count = 0;
    for (std::size_t i = 0; i < rows; ++i)
      for (std::size_t s0 = 0; s0 + seg <= steps; s0 += hop, ++count) {
        std::vector<std::complex<double>> buf(seg);
        for (std::size_t j = 0; j < seg; ++j) buf[j] = w[j] * x[c][i * steps + s0 + j];
        fft(buf);
        for (std::size_t f = 0; f <= seg / 2; ++f)
          psd[f] += (f == 0 || f == seg / 2 ? 1.0 : 2.0) * std::norm(buf[f]) / (fs * wss);
      }
    for (double& p : psd) p /= count;
    // compare over octave bands from 0.02 Hz to 2 Hz
    for (double f_lo = 0.02; f_lo < 2.0; f_lo *= 2) {
      double est = 0, ref = 0;
      int nb = 0;
      for (std::size_t f = 1; f < seg / 2; ++f) {
        const double fr = f * fs / seg;
        if (fr < f_lo || fr >= 2 * f_lo) continue;
        est += psd[f];
        ref += c == 0 ? dryden_psd_u(d.scales, V, fr)
                      : (c == 1 ? dryden_psd_v(d.scales, V, fr) : dryden_psd_w(d.scales, V, fr));
        ++nb;
      }
      INFO("channel " << c << " band " << f_lo << " Hz: welch " << est / nb << " analytic "
                      << ref / nb);
      CHECK(std::fabs(est / ref - 1.0) < 0.1);
    }
  }
}

TEST_CASE("Batched random lanes reproduce hyperrl::Rng exactly", "[unit]") {
  uint64_t s[4][3];
  RngLanes lanes;
  for (int k = 0; k < 4; ++k) lanes.s[k] = s[k];
  for (std::size_t i = 0; i < 3; ++i) lanes.set(i, Rng(9, i));
  for (std::size_t i = 0; i < 3; ++i) {
    Rng ref(9, i);
    RngWords w = lanes.load(i);
    for (int j = 0; j < 100; ++j) {
      REQUIRE(rng_next(w) == ref.next_u64());
      REQUIRE(rng_uniform(w) == ref.uniform());
    }
  }
}
