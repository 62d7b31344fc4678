// glibc's scalar maths under distinct names, declared with their libmvec vector variants, for the
// batched kernels of sim and env (docs/build_and_speed.md §1): the simd attribute lets GCC call
// libmvec inside `omp simd` loops; call them only from translation units compiled with
// HYPERRL_SIMD_FLAGS (-fopenmp-simd -fno-math-errno; never -ffast-math, which breaks NaN
// detection). sin and cos are not among them: vmath::sincos below, plain C++, computes both from
// one reduction, inline.
#pragma once

extern "C" {
#define HYPERRL_VMATH __attribute__((simd("notinbranch"), const, nothrow, leaf))
HYPERRL_VMATH double hyperrl_vexp(double) __asm__("exp");
HYPERRL_VMATH double hyperrl_vlog(double) __asm__("log");
HYPERRL_VMATH double hyperrl_vasin(double) __asm__("asin");
HYPERRL_VMATH double hyperrl_vatan2(double, double) __asm__("atan2");
#undef HYPERRL_VMATH
}

#include <cstdint>

namespace hyperrl::vmath {

/// sin x and cos x together, branch-free and inlinable so that an `omp simd` loop vectorises it
/// without a call: one Cody–Waite reduction x = kπ/2 + r (|r| ≤ π/4; π/2 split in a 33-bit head
/// and its tail, so k·head is exact for |k| < 2^20) and fdlibm's minimax polynomials for sin and
/// cos on [−π/4, π/4] (Sun Microsystems' __kernel_sin / __kernel_cos coefficients), the quadrant
/// applied as exact 0/1 blends and ±1 factors. Within 2 ulp of glibc for |x| ≤ 1e5 rad (tested);
/// NaN and ±inf give NaN. One reduction instead of two calls is what makes it pay: libmvec has no
/// vector sincos that GCC calls on its own.
inline __attribute__((always_inline)) void sincos(double x, double& s, double& c) {
  constexpr double kInvPio2 = 6.36619772367581382433e-01;  // 2/π
  constexpr double kPio2Hi = 1.57079632673412561417e+00;   // first 33 bits of π/2
  constexpr double kPio2Lo = 6.07710050650619224932e-11;   // π/2 − kPio2Hi
  constexpr double kBig = 6755399441055744.0;              // 1.5·2^52: rounds to an integer
  const double t = x * kInvPio2 + kBig;
  const double k = t - kBig;                           // nearest integer to 2x/π
  const uint64_t q = __builtin_bit_cast(uint64_t, t);  // its low bits: k mod 4
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const double z = r * r;
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  const double sr = r + (z * r) * (S1 + z * ps);
  const double pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double cr = 1.0 - (0.5 * z - z * pc);
  // quadrant k mod 4: sin = [sr, cr, −sr, −cr], cos = [cr, −sr, −cr, sr]
  const double odd = static_cast<double>(q & 1u);
  const double neg_s = static_cast<double>((q >> 1) & 1u);
  const double neg_c = static_cast<double>(((q + 1u) >> 1) & 1u);
  s = (odd * cr + (1.0 - odd) * sr) * (1.0 - 2.0 * neg_s);
  c = (odd * sr + (1.0 - odd) * cr) * (1.0 - 2.0 * neg_c);
}

}  // namespace hyperrl::vmath
