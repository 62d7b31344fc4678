// How smooth one episode's surface command is (docs/model.md §8 Termination and episode metrics):
// the RMS of its step-to-step rate, and the share of its variance that a second-order Butterworth
// high-pass at kSmoothnessCutoffHz passes. Plain data: the flight env keeps one per surface and
// row inside its checkpointed row record; EpisodeInfo's rate_rms_* and hf_share_* are its results.
#pragma once

#include <cmath>
#include <cstdint>

namespace hyperrl::env {

/// The frequency above which a command's variance counts as rough, Hz: above the path-tracking
/// loops' bandwidth (the classical autopilot's fastest loop, roll, closes at 1.6 Hz), below the
/// servo's corner (1 / 2π τ = 3.2 Hz) and the 12.5 Hz Nyquist rate of a 25 Hz step.
constexpr double kSmoothnessCutoffHz = 2.0;

/// The high-pass y = b0 x + b1 x₋₁ + b2 x₋₂ − a1 y₋₁ − a2 y₋₂: the analogue second-order
/// Butterworth at `cutoff_hz` by the bilinear transform, prewarped so that |H| = 1/√2 there.
struct HighPass {
  double b[3], a[2];
  HighPass(double dt, double cutoff_hz) {
    const double K = std::tan(M_PI * cutoff_hz * dt), r2 = std::sqrt(2.0);
    const double norm = 1.0 / (1.0 + r2 * K + K * K);
    b[0] = norm, b[1] = -2.0 * norm, b[2] = norm;
    a[0] = 2.0 * (K * K - 1.0) * norm;
    a[1] = (1.0 - r2 * K + K * K) * norm;
  }
};

/// Running sums of one command series u_1, u_2, ... (one value per step).
class CommandSmoothness {
 public:
  void add(double u, const HighPass& f) {
    if (n_ == 0) {  // the filter starts at rest on the first command: no start transient
      x1_ = x2_ = u;
    } else {
      sdd_ += (u - prev_) * (u - prev_);
    }
    const double y = f.b[0] * u + f.b[1] * x1_ + f.b[2] * x2_ - f.a[0] * y1_ - f.a[1] * y2_;
    x2_ = x1_, x1_ = u, y2_ = y1_, y1_ = y;
    prev_ = u;
    su_ += u, suu_ += u * u, syy_ += y * y;
    ++n_;
  }
  /// RMS of (u_k − u_{k−1}) / dt over the steps after the first, units/s; NaN before two steps.
  double rate_rms(double dt) const {
    return n_ > 1 ? std::sqrt(sdd_ / static_cast<double>(n_ - 1)) / dt : NAN;
  }
  /// Σ y² / Σ (u − ū)²: the share of the series' variance above the cutoff (NaN when empty, 0 for
  /// a command that never moves by more than a micro-radian RMS).
  double hf_share() const {
    if (n_ == 0) return NAN;
    const double n = static_cast<double>(n_), var = suu_ - su_ * su_ / n;
    return var > 1e-12 * n ? syy_ / var : 0.0;
  }
  int64_t count() const { return n_; }

 private:
  double prev_ = 0, sdd_ = 0, su_ = 0, suu_ = 0, syy_ = 0;
  double x1_ = 0, x2_ = 0, y1_ = 0, y2_ = 0;
  int64_t n_ = 0;
};

}  // namespace hyperrl::env
