// tanh as Eigen 3.4's rational approximation (generic_fast_tanh_float, clamp at ±7.9988), written
// out so that it vectorises in the loops that call it (a few float ulps from std::tanh): the
// rollout forward (fast_actor.cpp) and the fused update (fused.cpp) use the same function. Internal
// to src/nn; in an anonymous namespace so that each TU keeps its own copy (they are compiled with
// different flags).
#pragma once

#include <algorithm>
#include <cmath>

namespace hyperrl::nn {
namespace {

inline float fast_tanh(float a) {
  const float x = std::min(std::max(a, -7.99881172180175781f), 7.99881172180175781f);
  const float x2 = x * x;
  float p = x2 * -2.76076847742355e-16f + 2.00018790482477e-13f;
  p = x2 * p + -8.60467152213735e-11f;
  p = x2 * p + 5.12229709037114e-08f;
  p = x2 * p + 1.48572235717979e-05f;
  p = x2 * p + 6.37261928875436e-04f;
  p = x2 * p + 4.89352455891786e-03f;
  p = x * p;
  float q = x2 * 1.19825839466702e-06f + 1.18534705686654e-04f;
  q = x2 * q + 2.26843463243900e-03f;
  q = x2 * q + 4.89352518554385e-03f;
  const float r = p / q;
  return std::abs(a) < 0.0004f ? a : r;
}

}  // namespace
}  // namespace hyperrl::nn
