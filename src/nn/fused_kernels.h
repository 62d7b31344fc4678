// The elementwise parts of the fused update (fused.cpp), in plain C++ so that they are compiled
// with the SIMD flags (fused_kernels.cpp) while fused.cpp, which calls ATen, is not. Row-major
// float buffers; `mod` rows are M wide and a layer's part starts at column `off`. `row` (may be
// null) maps sample i to its modulation row (λ's distinct rows, nn::distinct_lambda_rows); null:
// row i. With a map the backward ADDS into gmod's rows (the caller zeroes them) in sample order,
// the same sums in the same order as index_add_ over a per-sample gradient. Internal to src/nn.
#pragma once

#include <cstdint>

namespace hyperrl::nn::fused_kernels {

/// h = tanh(z) (the fast form of fast_tanh.h), n entries; h may be z.
void tanh_forward(float* h, const float* z, int64_t n);
/// g = g ⊙ (1 − x²): tanh's derivative at its output x, n entries.
void tanh_backward(float* g, const float* x, int64_t n);
/// FiLM: h = tanh(t + s ⊙ z), s = mod[:, off : off + H], t = mod[:, off + H : off + 2H].
void film_forward(float* h, const float* z, const float* mod, const int64_t* row, int64_t B,
                  int64_t H, int64_t M, int64_t off);
/// FiLM backward from gu = dL/d(t + s ⊙ z): dL/ds = gu ⊙ z and dL/dt = gu into gmod's columns,
/// dL/dz = gu ⊙ s into gz.
void film_backward(float* gz, float* gmod, const float* gu, const float* z, const float* mod,
                   const int64_t* row, int64_t B, int64_t H, int64_t M, int64_t off);
/// LoRA: m = q ⊙ r, r = mod[:, off : off + R].
void lora_forward(float* m, const float* q, const float* mod, const int64_t* row, int64_t B,
                  int64_t R, int64_t M, int64_t off);
/// LoRA backward from gm = dL/dm: dL/dr = gm ⊙ q into gmod's columns, dL/dq = gm ⊙ r into gq.
void lora_backward(float* gq, float* gmod, const float* gm, const float* q, const float* mod,
                   const int64_t* row, int64_t B, int64_t R, int64_t M, int64_t off);
/// Head output p [D, M] to modulation: FiLM p · scale + offset[j]; LoRA p / scale.
void head_forward(float* mod, const float* p, const float* offset, bool film, float scale,
                  int64_t D, int64_t M);
/// dL/dp from dL/dmod in place: FiLM · scale, LoRA / scale.
void head_backward(float* g, bool film, float scale, int64_t n);

}  // namespace hyperrl::nn::fused_kernels
