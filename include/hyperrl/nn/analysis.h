// Sensitivity analysis of an actor (paper §V-C, after Scaman & Virmaux 2018): the Lipschitz upper
// bound as the product of the spectral norms of the (conditioned) weight matrices; tanh is
// 1-Lipschitz. Exact SVD in double; the header is torch-free.
#pragma once

#include <vector>

#include "hyperrl/nn/snapshot.h"

namespace hyperrl::nn {

/// Per-layer spectral norms and their product at one λ.
struct LipschitzBound {
  std::vector<double> layer_norms;  // ‖effective W_l‖₂ for every main layer, hidden then output
  double bound = 0.0;               // product of layer_norms
};

/// Bound of obs -> action mean at failure vector `lam` (size dims.lam; ignored for mlp, whose first
/// layer acts on [obs, lam] and is taken whole). Effective matrices: FiLM diag(1 + 0.1 c_scale_l)
/// W_l; LoRA W_l + U_l diag(r_l) V_lᵀ. Exact: largest singular value by LAPACK's SVD (double).
LipschitzBound lipschitz_bound(const ActorSnapshot& actor, const std::vector<float>& lam);

/// The largest bound over a set of failure vectors, and which one attains it.
struct WorstLipschitz {
  LipschitzBound bound;    // at the worst λ
  std::vector<float> lam;  // that λ
};
WorstLipschitz worst_lipschitz_bound(const ActorSnapshot& actor,
                                     const std::vector<std::vector<float>>& lams);

/// Effective main-layer matrices at `lam` (row-major [out, in]), as used by lipschitz_bound.
std::vector<Matrix> effective_weights(const ActorSnapshot& actor, const std::vector<float>& lam);

/// Largest singular value of `m` by power iteration on mᵀm from a fixed start vector (an
/// independent estimator for tests; converges from below).
double power_iteration_norm(const Matrix& m, int iterations = 500);

}  // namespace hyperrl::nn
