// Structure-of-arrays random streams for the batched environment: one xoshiro256++ generator per
// row (the same algorithm and seeding as hyperrl::Rng, so a row's stream is a hyperrl::Rng), with
// branch-free inline draws that GCC vectorises across rows inside `omp simd` loops. Every draw
// consumes a fixed number of 64-bit words: uniform 1, normal pair 2.
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstring>

#include "hyperrl/core/rng.h"

namespace hyperrl::env {

/// Four state words of one generator (a row's lane of an RngLanes).
struct RngWords {
  uint64_t s0, s1, s2, s3;
};

/// One generator per row: s[k][row] is word k of that row's xoshiro256++ state.
struct RngLanes {
  uint64_t* s[4] = {nullptr, nullptr, nullptr, nullptr};

  /// Copies a scalar generator's state into row `row`.
  void set(std::size_t row, const Rng& r) const {
    const uint64_t* st = r.state();
    for (int k = 0; k < 4; ++k) s[k][row] = st[k];
  }
  /// The generator of row `row` as a scalar hyperrl::Rng.
  Rng get(std::size_t row) const {
    Rng r;
    uint64_t st[4] = {s[0][row], s[1][row], s[2][row], s[3][row]};
    r.set_state(st);
    return r;
  }
  RngWords load(std::size_t row) const { return {s[0][row], s[1][row], s[2][row], s[3][row]}; }
  void store(std::size_t row, const RngWords& w) const {
    s[0][row] = w.s0;
    s[1][row] = w.s1;
    s[2][row] = w.s2;
    s[3][row] = w.s3;
  }
};

/// xoshiro256++ step, identical to hyperrl::Rng::next_u64.
inline uint64_t rng_next(RngWords& w) {
  const uint64_t result = ((w.s0 + w.s3) << 23 | (w.s0 + w.s3) >> 41) + w.s0;
  const uint64_t t = w.s1 << 17;
  w.s2 ^= w.s0;
  w.s3 ^= w.s1;
  w.s1 ^= w.s2;
  w.s0 ^= w.s3;
  w.s2 ^= t;
  w.s3 = (w.s3 << 45) | (w.s3 >> 19);
  return result;
}

/// Uniform in [0, 1) with 53 bits, identical to hyperrl::Rng::uniform.
inline double rng_uniform(RngWords& w) {
  return static_cast<double>(static_cast<int64_t>(rng_next(w) >> 11)) * 0x1.0p-53;
}

}  // namespace hyperrl::env
