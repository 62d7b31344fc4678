// Internal to src/env: the libmvec-mapped maths of core/vmath.h behind short names, plus
// branch-free helpers shared by the env kernels.
// Compiled with HYPERRL_SIMD_FLAGS (-fopenmp-simd -fno-math-errno, never -ffast-math).
#pragma once

#include <cstdint>

#include "hyperrl/core/vmath.h"
#include "hyperrl/env/batch_rng.h"

#define HYPERRL_ENV_INLINE inline __attribute__((always_inline))

namespace hyperrl::env::vm {

constexpr double kPi = 3.141592653589793;
constexpr double kTwoPi = 6.283185307179586;

/// sin x and cos x from one reduction (core/vmath.h; within 1–2 ulp of glibc's pair)
HYPERRL_ENV_INLINE void sincos(double x, double& s, double& c) { vmath::sincos(x, s, c); }
HYPERRL_ENV_INLINE double exp(double x) { return hyperrl_vexp(x); }
HYPERRL_ENV_INLINE double log(double x) { return hyperrl_vlog(x); }
HYPERRL_ENV_INLINE double atan2(double y, double x) { return hyperrl_vatan2(y, x); }
HYPERRL_ENV_INLINE double sqrt(double x) { return __builtin_sqrt(x); }
HYPERRL_ENV_INLINE double fabs(double x) { return __builtin_fabs(x); }
HYPERRL_ENV_INLINE double floor(double x) { return __builtin_floor(x); }
HYPERRL_ENV_INLINE double clip(double x, double lo, double hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}
HYPERRL_ENV_INLINE double min(double a, double b) { return a < b ? a : b; }
HYPERRL_ENV_INLINE double max(double a, double b) { return a > b ? a : b; }
/// Round to nearest (even) for |x| < 2^51 by the 1.5·2^52 trick: floor/rint only vectorise under
/// -fno-trapping-math, which the simulator does not use.
HYPERRL_ENV_INLINE double round_nearest(double x) {
  const double big = 6755399441055744.0;  // 1.5 * 2^52
  return (x + big) - big;
}
/// Wraps an angle to [-π, π] (|a| < 2^50 rad).
HYPERRL_ENV_INLINE double wrap(double a) { return a - kTwoPi * round_nearest(a * (1.0 / kTwoPi)); }
/// x / scale clipped to [-1, 1], as a 0/1 blend (exact for finite x; a compare-select here
/// defeats GCC's if-conversion). Non-finite x gives NaN: the caller terminates such rows.
HYPERRL_ENV_INLINE float obs_clip(double x, double inv_scale) {
  const double v = x * inv_scale;
  const double over = v > 1.0 ? 1.0 : 0.0, under = v < -1.0 ? 1.0 : 0.0;
  return static_cast<float>(over - under + (1.0 - over - under) * v);
}

/// Two independent standard normals from two words (Box–Muller, both branches).
HYPERRL_ENV_INLINE void normal_pair(RngWords& w, double& n1, double& n2) {
  const double u1 = 1.0 - rng_uniform(w);  // (0, 1]
  const double u2 = rng_uniform(w);
  const double r = sqrt(-2.0 * log(u1));
  const double a = kTwoPi * u2;
  double s, c;
  sincos(a, s, c);
  n1 = r * c;
  n2 = r * s;
}

}  // namespace hyperrl::env::vm
