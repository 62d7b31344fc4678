// Lipschitz upper bound of an actor: product of the spectral norms of its effective weight matrices
// at a given λ (paper §V-C, Scaman & Virmaux 2018; tanh is 1-Lipschitz). Everything in double; the
// norms are exact (LAPACK SVD through ATen).
#include "hyperrl/nn/analysis.h"

#include <ATen/ATen.h>

#include <cmath>

#include "hyperrl/core/error.h"

namespace hyperrl::nn {

namespace {

at::Tensor to_tensor(const Matrix& m) {
  return at::from_blob(const_cast<float*>(m.data.data()), {m.rows, m.cols}, at::kFloat)
      .to(at::kDouble);
}

Matrix to_matrix(const at::Tensor& t) {
  const at::Tensor c = t.to(at::kFloat).contiguous();
  Matrix m;
  m.rows = static_cast<int>(c.size(0));
  m.cols = static_cast<int>(c.size(1));
  m.data.assign(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
  return m;
}

double spectral_norm(const at::Tensor& m) {
  if (m.numel() == 0) return 0.0;
  return at::linalg_svdvals(m).max().item<double>();
}

// Effective matrices in double (kept in double so the bound is not rounded to float).
std::vector<at::Tensor> effective(const ActorSnapshot& a, const std::vector<float>& lam) {
  if (a.kind != "mlp" && static_cast<int>(lam.size()) != a.dims.lam)
    throw Error("lipschitz_bound: λ has " + std::to_string(lam.size()) +
                " entries, the actor expects " + std::to_string(a.dims.lam));
  const std::vector<double> c = a.conditioning(lam.data());
  std::vector<at::Tensor> out;
  size_t offset = 0;
  for (size_t l = 0; l < a.main.size(); ++l) {
    at::Tensor w = to_tensor(a.main[l].w);
    const int64_t rows = w.size(0);
    const bool hidden = l + 1 < a.main.size();
    if (hidden && a.kind == "film") {
      // diag(1 + 0.1 p_scale) W; the shift does not change the Jacobian.
      std::vector<double> s(static_cast<size_t>(rows));
      for (int64_t o = 0; o < rows; ++o) s[o] = 1.0 + 0.1 * c[offset + o];
      w = w * at::tensor(s, at::kDouble).unsqueeze(1);
      offset += 2 * static_cast<size_t>(rows);
    } else if (hidden && a.kind == "lora") {
      // W + U diag(r) Vᵀ with r = c / n_r.
      std::vector<double> r(static_cast<size_t>(a.rank));
      for (int k = 0; k < a.rank; ++k) r[k] = c[offset + k] / a.rank;
      const at::Tensor u = to_tensor(a.lora_u[l]) * at::tensor(r, at::kDouble).unsqueeze(0);
      w = w + u.mm(to_tensor(a.lora_v[l]).t());
      offset += static_cast<size_t>(a.rank);
    }
    out.push_back(w);
  }
  return out;
}

}  // namespace

std::vector<Matrix> effective_weights(const ActorSnapshot& actor, const std::vector<float>& lam) {
  std::vector<Matrix> out;
  for (const auto& w : effective(actor, lam)) out.push_back(to_matrix(w));
  return out;
}

LipschitzBound lipschitz_bound(const ActorSnapshot& actor, const std::vector<float>& lam) {
  LipschitzBound b;
  b.bound = 1.0;
  for (const auto& w : effective(actor, lam)) {
    b.layer_norms.push_back(spectral_norm(w));
    b.bound *= b.layer_norms.back();
  }
  return b;
}

WorstLipschitz worst_lipschitz_bound(const ActorSnapshot& actor,
                                     const std::vector<std::vector<float>>& lams) {
  if (lams.empty()) throw Error("worst_lipschitz_bound: no failure vectors given");
  WorstLipschitz worst;
  worst.bound.bound = -1.0;
  for (const auto& lam : lams) {
    LipschitzBound b = lipschitz_bound(actor, lam);
    if (b.bound > worst.bound.bound) {
      worst.bound = std::move(b);
      worst.lam = lam;
    }
  }
  return worst;
}

double power_iteration_norm(const Matrix& m, int iterations) {
  // Plain loops in double, independent of the SVD path above.
  const int rows = m.rows, cols = m.cols;
  if (rows == 0 || cols == 0) return 0.0;
  std::vector<double> v(cols), u(rows);
  // A fixed, generic start vector (a plain LCG), so the result is reproducible.
  uint64_t s = 0x9E3779B97F4A7C15ull;
  for (double& x : v) {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    x = static_cast<double>(s >> 11) / 9007199254740992.0 - 0.5;
  }
  auto normalize = [](std::vector<double>& x) {
    double n = 0.0;
    for (double e : x) n += e * e;
    n = std::sqrt(n);
    if (n > 0.0)
      for (double& e : x) e /= n;
    return n;
  };
  normalize(v);
  double sigma = 0.0;
  for (int it = 0; it <= iterations; ++it) {
    for (int r = 0; r < rows; ++r) {  // u = A v
      double acc = 0.0;
      for (int c = 0; c < cols; ++c) acc += static_cast<double>(m.at(r, c)) * v[c];
      u[r] = acc;
    }
    sigma = normalize(u);
    if (sigma == 0.0 || it == iterations) break;
    for (int c = 0; c < cols; ++c) {  // v = Aᵀ u
      double acc = 0.0;
      for (int r = 0; r < rows; ++r) acc += static_cast<double>(m.at(r, c)) * u[r];
      v[c] = acc;
    }
    normalize(v);
  }
  return sigma;
}

}  // namespace hyperrl::nn
