// The body-to-NED rotation R_Ib of ZYX Euler angles (docs/model.md §1 Airframe and equations of
// motion), built from the cosines and sines of φ, θ, ψ, and its application to vectors. Inline and
// branch-free, so the batched kernels of sim and env can call it inside `omp simd` loops; every
// product and sum is written once, in one order, so every caller gets the same bits.
#pragma once

#define HYPERRL_ROT_INLINE inline __attribute__((always_inline))

namespace hyperrl::sim {

/// R_Ib (body -> NED) from cf = cos φ, sf = sin φ, ct = cos θ, st = sin θ, cp = cos ψ, sp = sin ψ;
/// R[3 * row + col], rows = NED axes.
HYPERRL_ROT_INLINE void rot_ned_from_body(double cf, double sf, double ct, double st, double cp,
                                          double sp, double* R) {
  R[0] = ct * cp;
  R[1] = sf * st * cp - cf * sp;
  R[2] = cf * st * cp + sf * sp;
  R[3] = ct * sp;
  R[4] = sf * st * sp + cf * cp;
  R[5] = cf * st * sp - sf * cp;
  R[6] = -st;
  R[7] = sf * ct;
  R[8] = cf * ct;
}

/// out = R v (NED from body), each row summed left to right.
HYPERRL_ROT_INLINE void ned_from_body(const double* R, const double* v, double* out) {
  out[0] = R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
  out[1] = R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
  out[2] = R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

/// out = base + R v, summed base first, then left to right (e.g. steady wind + rotated gust).
HYPERRL_ROT_INLINE void ned_from_body_plus(const double* base, const double* R, const double* v,
                                           double* out) {
  out[0] = base[0] + R[0] * v[0] + R[1] * v[1] + R[2] * v[2];
  out[1] = base[1] + R[3] * v[0] + R[4] * v[1] + R[5] * v[2];
  out[2] = base[2] + R[6] * v[0] + R[7] * v[1] + R[8] * v[2];
}

/// out = Rᵀ v (body from NED), each component summed left to right.
HYPERRL_ROT_INLINE void body_from_ned(const double* R, const double* v, double* out) {
  out[0] = R[0] * v[0] + R[3] * v[1] + R[6] * v[2];
  out[1] = R[1] * v[0] + R[4] * v[1] + R[7] * v[2];
  out[2] = R[2] * v[0] + R[5] * v[1] + R[8] * v[2];
}

}  // namespace hyperrl::sim
