// Reference (double precision, unoptimised) evaluation of an actor snapshot: the equations of
// snapshot.h written as directly as possible, for tests and analysis. Paper §III-A.
#include "hyperrl/nn/snapshot.h"

#include <cmath>

namespace hyperrl::nn {

namespace {

// y = W x + b in double.
std::vector<double> dense(const Dense& d, const std::vector<double>& x) {
  std::vector<double> y(d.out());
  for (int o = 0; o < d.out(); ++o) {
    double s = d.b.empty() ? 0.0 : d.b[o];
    for (int i = 0; i < d.in(); ++i) s += static_cast<double>(d.w.at(o, i)) * x[i];
    y[o] = s;
  }
  return y;
}

void tanh_inplace(std::vector<double>& x) {
  for (double& v : x) v = std::tanh(v);
}

}  // namespace

std::vector<double> ActorSnapshot::conditioning(const float* lam) const {
  if (kind == "mlp") return {};
  std::vector<double> z(lam, lam + dims.lam);
  for (const Dense& t : trunk) {
    z = dense(t, z);
    tanh_inplace(z);
  }
  return dense(head, z);
}

void squash_actions(const std::string& squash, float* a, int64_t count) {
  if (squash != "tanh") return;
  for (int64_t i = 0; i < count; ++i) a[i] = std::tanh(a[i]);
}

void ActorSnapshot::forward_reference(const float* obs, const float* lam, double* out) const {
  std::vector<double> h(obs, obs + dims.obs);
  if (kind == "mlp" && dims.lam > 0) h.insert(h.end(), lam, lam + dims.lam);
  const std::vector<double> c = conditioning(lam);
  const size_t hidden_layers = main.size() - 1;
  size_t offset = 0;
  for (size_t l = 0; l < hidden_layers; ++l) {
    std::vector<double> z = dense(main[l], h);
    const int width = main[l].out();
    if (kind == "film") {
      // s = 1 + 0.1 p_scale, t = 0.1 p_shift.
      for (int o = 0; o < width; ++o)
        z[o] = (1.0 + 0.1 * c[offset + o]) * z[o] + 0.1 * c[offset + width + o];
      offset += 2 * width;
    } else if (kind == "lora") {
      // z += U diag(r) Vᵀ h with r = c / n_r.
      const Matrix& u = lora_u[l];
      const Matrix& v = lora_v[l];
      std::vector<double> t(rank, 0.0);
      for (int k = 0; k < rank; ++k) {
        for (int i = 0; i < v.rows; ++i) t[k] += static_cast<double>(v.at(i, k)) * h[i];
        t[k] *= c[offset + k] / rank;
      }
      for (int o = 0; o < width; ++o)
        for (int k = 0; k < rank; ++k) z[o] += static_cast<double>(u.at(o, k)) * t[k];
      offset += rank;
    }
    tanh_inplace(z);
    h = std::move(z);
  }
  const std::vector<double> a = dense(main.back(), h);
  for (int o = 0; o < dims.act; ++o) out[o] = a[o];
}

}  // namespace hyperrl::nn
