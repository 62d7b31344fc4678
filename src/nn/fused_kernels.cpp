// Elementwise kernels of the fused update (fused_kernels.h): plain loops the compiler vectorises
// with the SIMD flags this TU gets (src/nn/CMakeLists.txt); FMA contraction stays off, so results
// do not depend on which loop body (vector or remainder) an entry falls in.
#include "fused_kernels.h"

#include "fast_tanh.h"

namespace hyperrl::nn::fused_kernels {

void tanh_forward(float* h, const float* z, int64_t n) {
#pragma omp simd
  for (int64_t i = 0; i < n; ++i) h[i] = fast_tanh(z[i]);
}

void tanh_backward(float* g, const float* x, int64_t n) {
#pragma omp simd
  for (int64_t i = 0; i < n; ++i) g[i] = g[i] * (1.0f - x[i] * x[i]);
}

void film_forward(float* h, const float* z, const float* mod, const int64_t* row, int64_t B,
                  int64_t H, int64_t M, int64_t off) {
  for (int64_t i = 0; i < B; ++i) {
    const float* s = mod + (row ? row[i] : i) * M + off;
    const float* t = s + H;
    const float* zi = z + i * H;
    float* hi = h + i * H;
#pragma omp simd
    for (int64_t j = 0; j < H; ++j) hi[j] = fast_tanh(t[j] + s[j] * zi[j]);
  }
}

void film_backward(float* gz, float* gmod, const float* gu, const float* z, const float* mod,
                   const int64_t* row, int64_t B, int64_t H, int64_t M, int64_t off) {
  for (int64_t i = 0; i < B; ++i) {
    const int64_t r = row ? row[i] : i;
    const float* s = mod + r * M + off;
    float* gs = gmod + r * M + off;
    float* gt = gs + H;
    const float* g = gu + i * H;
    const float* zi = z + i * H;
    float* gzi = gz + i * H;
    if (row) {
#pragma omp simd
      for (int64_t j = 0; j < H; ++j) {
        gs[j] += g[j] * zi[j];
        gt[j] += g[j];
        gzi[j] = g[j] * s[j];
      }
    } else {
#pragma omp simd
      for (int64_t j = 0; j < H; ++j) {
        gs[j] = g[j] * zi[j];
        gt[j] = g[j];
        gzi[j] = g[j] * s[j];
      }
    }
  }
}

void lora_forward(float* m, const float* q, const float* mod, const int64_t* row, int64_t B,
                  int64_t R, int64_t M, int64_t off) {
  for (int64_t i = 0; i < B; ++i) {
    const float* r = mod + (row ? row[i] : i) * M + off;
#pragma omp simd
    for (int64_t k = 0; k < R; ++k) m[i * R + k] = q[i * R + k] * r[k];
  }
}

void lora_backward(float* gq, float* gmod, const float* gm, const float* q, const float* mod,
                   const int64_t* row, int64_t B, int64_t R, int64_t M, int64_t off) {
  for (int64_t i = 0; i < B; ++i) {
    const int64_t d = row ? row[i] : i;
    const float* r = mod + d * M + off;
    float* gr = gmod + d * M + off;
    if (row) {
#pragma omp simd
      for (int64_t k = 0; k < R; ++k) {
        gr[k] += gm[i * R + k] * q[i * R + k];
        gq[i * R + k] = gm[i * R + k] * r[k];
      }
    } else {
#pragma omp simd
      for (int64_t k = 0; k < R; ++k) {
        gr[k] = gm[i * R + k] * q[i * R + k];
        gq[i * R + k] = gm[i * R + k] * r[k];
      }
    }
  }
}

void head_forward(float* mod, const float* p, const float* offset, bool film, float scale,
                  int64_t D, int64_t M) {
  for (int64_t i = 0; i < D; ++i) {
    const float* pi = p + i * M;
    float* mi = mod + i * M;
    if (film) {
#pragma omp simd
      for (int64_t j = 0; j < M; ++j) mi[j] = pi[j] * scale + offset[j];
    } else {
#pragma omp simd
      for (int64_t j = 0; j < M; ++j) mi[j] = pi[j] / scale;
    }
  }
}

void head_backward(float* g, bool film, float scale, int64_t n) {
  if (film) {
#pragma omp simd
    for (int64_t i = 0; i < n; ++i) g[i] = g[i] * scale;
  } else {
#pragma omp simd
    for (int64_t i = 0; i < n; ++i) g[i] = g[i] / scale;
  }
}

}  // namespace hyperrl::nn::fused_kernels
