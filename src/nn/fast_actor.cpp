// Hand-written actor forward (plain C++, auto-vectorised; this TU gets ${HYPERRL_SIMD_FLAGS}).
// Weights are stored input-major (Wᵀ, [in, out]) so every layer is a sequence of axpy updates over
// a register-resident block of outputs; up to kGroup rows share each weight load. tanh is Eigen's
// rational approximation (generic_fast_tanh_float), written out so it vectorises here.
// Equations: snapshot.h (paper §III-A).
#include "hyperrl/nn/fast_actor.h"

#include <algorithm>
#include <cstring>
#include <stdexcept>

#include "fast_tanh.h"
#include "hyperrl/core/error.h"

namespace hyperrl::nn {

namespace {

constexpr int kGroup = 4;  // rows evaluated together (share weight loads)
constexpr int kCacheCapacity =
    256;  // distinct λ rows remembered between calls (flutter λ is continuous)

enum class Kind { kMlp, kFilm, kLora };

// One dense layer, input-major.
struct Layer {
  int in = 0, out = 0;
  std::vector<float> wt;  // [in, out] = Wᵀ
  std::vector<float> b;   // [out]
  std::vector<float> vt;  // lora: V [in, r]
  std::vector<float> ut;  // lora: Uᵀ [r, out]
};

std::vector<float> transpose(const Matrix& m) {
  std::vector<float> t(static_cast<size_t>(m.rows) * m.cols);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c) t[static_cast<size_t>(c) * m.rows + r] = m.at(r, c);
  return t;
}

Layer make_layer(const Dense& d) {
  Layer l;
  l.in = d.in();
  l.out = d.out();
  l.wt = transpose(d.w);
  l.b = d.b.empty() ? std::vector<float>(l.out, 0.0f) : d.b;
  return l;
}

inline void tanh_inplace(float* z, int n) {
#pragma omp simd
  for (int i = 0; i < n; ++i) z[i] = fast_tanh(z[i]);
}

// y[s][0:BO] += Σ_i x[s][i] · wt[i, 0:BO] for NS rows, accumulators in registers.
template <int NS, int BO>
inline void acc_block(const float* const* x, int n, const float* wt, int stride, float* const* y) {
  float acc[NS][BO];
  for (int s = 0; s < NS; ++s)
    for (int o = 0; o < BO; ++o) acc[s][o] = y[s][o];
  for (int i = 0; i < n; ++i) {
    const float* w = wt + static_cast<size_t>(i) * stride;
    for (int s = 0; s < NS; ++s) {
      const float xs = x[s][i];
#pragma omp simd
      for (int o = 0; o < BO; ++o) acc[s][o] += xs * w[o];
    }
  }
  for (int s = 0; s < NS; ++s)
    for (int o = 0; o < BO; ++o) y[s][o] = acc[s][o];
}

// y[s][0:out] += Σ_i x[s][i] · wt[i, 0:out], in output blocks.
template <int NS>
void acc_dense(const float* const* x, int n, const float* wt, int out, float* const* y) {
  constexpr int kBig = NS == 1 ? 64 : 32;
  float* yy[NS];
  auto at = [&](int o) {
    for (int s = 0; s < NS; ++s) yy[s] = y[s] + o;
    return static_cast<float* const*>(yy);
  };
  int o = 0;
  for (; o + kBig <= out; o += kBig) acc_block<NS, kBig>(x, n, wt + o, out, at(o));
  for (; o + 16 <= out; o += 16) acc_block<NS, 16>(x, n, wt + o, out, at(o));
  for (; o + 4 <= out; o += 4) acc_block<NS, 4>(x, n, wt + o, out, at(o));
  for (; o < out; ++o) acc_block<NS, 1>(x, n, wt + o, out, at(o));
}

}  // namespace

struct FastActor::Weights {
  Dims dims;
  Kind kind = Kind::kMlp;
  int rank = 0;
  int max_width = 0;               // widest layer output (scratch size)
  int cond_dim = 0;                // modulation entries per λ
  std::vector<Layer> main;         // hidden layers then the action head
  std::vector<Layer> trunk;        // hypernetwork trunk
  Layer head;                      // hypernetwork head
  std::vector<float> film_offset;  // [cond_dim]: 1 at scale entries, 0 at shift entries
};

struct FastActor::Impl {
  std::shared_ptr<const Weights> w;
  // Scratch, per row of a group.
  std::vector<float> h[kGroup], z[kGroup], t[kGroup];
  std::vector<float> hyper_a, hyper_b;
  // λ -> modulation cache: entries [kCacheCapacity], found through an open-addressing table over
  // the key's bits; emptied (between row groups) when full.
  std::vector<float> keys, values;
  std::vector<int> table;  // [kTableSize] entry index or -1
  int cached = 0;

  static constexpr int kTableSize = 4 * kCacheCapacity;  // power of two

  explicit Impl(std::shared_ptr<const Weights> weights) : w(std::move(weights)) {
    const int width = std::max(w->max_width, 1);
    for (int s = 0; s < kGroup; ++s) {
      h[s].assign(width, 0.0f);
      z[s].assign(width, 0.0f);
      t[s].assign(std::max(w->rank, 1), 0.0f);
    }
    const int hw = std::max(w->trunk.empty() ? 1 : w->trunk[0].out, 1);
    hyper_a.assign(hw, 0.0f);
    hyper_b.assign(hw, 0.0f);
    keys.assign(static_cast<size_t>(kCacheCapacity) * std::max(w->dims.lam, 1), 0.0f);
    values.assign(static_cast<size_t>(kCacheCapacity) * std::max(w->cond_dim, 1), 0.0f);
    table.assign(kTableSize, -1);
  }

  // Makes room for `n` new cache entries (call before looking up a row group).
  void reserve(int n) {
    if (cached + n <= kCacheCapacity) return;
    cached = 0;
    std::fill(table.begin(), table.end(), -1);
  }

  // One dense layer of the hypernetwork (single row): out = W in + b.
  void dense1(const Layer& l, const float* in, float* out) {
    std::copy(l.b.begin(), l.b.end(), out);
    const float* x[1] = {in};
    float* y[1] = {out};
    acc_dense<1>(x, l.in, l.wt.data(), l.out, y);
  }

  // The modulation (film: [1 + 0.1 p_scale, 0.1 p_shift] per layer; lora: p / n_r) of one λ row.
  const float* modulation(const float* lam) {
    const int nl = w->dims.lam, nc = w->cond_dim;
    const size_t key_bytes = sizeof(float) * nl;
    uint64_t hash = 1469598103934665603ull;  // FNV-1a over the key's bits
    for (int j = 0; j < nl; ++j) {
      uint32_t bits;
      std::memcpy(&bits, lam + j, 4);
      hash = (hash ^ bits) * 1099511628211ull;
    }
    int slot = static_cast<int>(hash & (kTableSize - 1));
    for (; table[slot] >= 0; slot = (slot + 1) & (kTableSize - 1)) {
      const int e = table[slot];
      if (std::memcmp(&keys[static_cast<size_t>(e) * nl], lam, key_bytes) == 0)
        return &values[static_cast<size_t>(e) * nc];
    }
    const int e = cached++;  // reserve() guarantees room
    table[slot] = e;
    std::memcpy(&keys[static_cast<size_t>(e) * nl], lam, key_bytes);
    // Trunk: two tanh layers, then the head.
    const float* in = lam;
    float* bufs[2] = {hyper_a.data(), hyper_b.data()};
    int which = 0;
    for (const Layer& l : w->trunk) {
      dense1(l, in, bufs[which]);
      tanh_inplace(bufs[which], l.out);
      in = bufs[which];
      which ^= 1;
    }
    float* v = &values[static_cast<size_t>(e) * nc];
    dense1(w->head, in, v);
    if (w->kind == Kind::kFilm) {
      for (int k = 0; k < nc; ++k) v[k] = 0.1f * v[k] + w->film_offset[k];
    } else {
      const float r = static_cast<float>(w->rank);
      for (int k = 0; k < nc; ++k) v[k] = v[k] / r;
    }
    return v;
  }

  // NS rows: obs/lam row pointers in, action rows out.
  template <int NS>
  void rows(const float* const* obs, const float* const* lam, float* const* out) {
    const Weights& W = *w;
    const float* mod[NS] = {};
    if (W.kind != Kind::kMlp) {
      reserve(NS);  // no eviction while this group holds pointers into the cache
      for (int s = 0; s < NS; ++s) mod[s] = modulation(lam[s]);
    }
    const float* x[NS];
    float* zp[NS];
    float* hp[NS];
    float* tp[NS];
    for (int s = 0; s < NS; ++s) {
      x[s] = obs[s];
      zp[s] = z[s].data();
      hp[s] = h[s].data();
      tp[s] = t[s].data();
    }
    const int hidden = static_cast<int>(W.main.size()) - 1;
    int offset = 0;
    for (int l = 0; l < hidden; ++l) {
      const Layer& L = W.main[l];
      for (int s = 0; s < NS; ++s) std::copy(L.b.begin(), L.b.end(), zp[s]);
      if (l == 0 && W.kind == Kind::kMlp && W.dims.lam > 0) {
        // First MLP layer acts on [obs, lam]: two input segments.
        acc_dense<NS>(x, W.dims.obs, L.wt.data(), L.out, zp);
        acc_dense<NS>(lam, W.dims.lam, L.wt.data() + static_cast<size_t>(W.dims.obs) * L.out, L.out,
                      zp);
      } else {
        acc_dense<NS>(x, L.in, L.wt.data(), L.out, zp);
      }
      if (W.kind == Kind::kFilm) {
        // z = s ⊙ z + t.
        for (int s = 0; s < NS; ++s) {
          const float* sc = mod[s] + offset;
          const float* sh = sc + L.out;
          float* zz = zp[s];
#pragma omp simd
          for (int o = 0; o < L.out; ++o) zz[o] = zz[o] * sc[o] + sh[o];
        }
        offset += 2 * L.out;
      } else if (W.kind == Kind::kLora) {
        // z += ((h V) ⊙ r) Uᵀ.
        for (int s = 0; s < NS; ++s) std::fill(tp[s], tp[s] + W.rank, 0.0f);
        acc_dense<NS>(x, L.in, L.vt.data(), W.rank, tp);
        for (int s = 0; s < NS; ++s) {
          const float* r = mod[s] + offset;
          for (int k = 0; k < W.rank; ++k) tp[s][k] *= r[k];
        }
        acc_dense<NS>(tp, W.rank, L.ut.data(), L.out, zp);
        offset += W.rank;
      }
      for (int s = 0; s < NS; ++s) {
        tanh_inplace(zp[s], L.out);
        std::swap(zp[s], hp[s]);
        x[s] = hp[s];
      }
    }
    const Layer& O = W.main.back();
    for (int s = 0; s < NS; ++s) std::copy(O.b.begin(), O.b.end(), out[s]);
    acc_dense<NS>(x, O.in, O.wt.data(), O.out, out);
  }
};

FastActor::FastActor() = default;
FastActor::FastActor(const ActorSnapshot& snapshot) { set_weights(snapshot); }
FastActor::FastActor(const FastActor& other)
    : impl_(other.impl_ ? std::make_unique<Impl>(other.impl_->w) : nullptr) {}
FastActor& FastActor::operator=(const FastActor& other) {
  if (this != &other) impl_ = other.impl_ ? std::make_unique<Impl>(other.impl_->w) : nullptr;
  return *this;
}
FastActor::FastActor(FastActor&&) noexcept = default;
FastActor& FastActor::operator=(FastActor&&) noexcept = default;
FastActor::~FastActor() = default;

void FastActor::set_weights(const ActorSnapshot& s) {
  auto w = std::make_shared<Weights>();
  w->dims = s.dims;
  if (s.kind == "mlp")
    w->kind = Kind::kMlp;
  else if (s.kind == "film")
    w->kind = Kind::kFilm;
  else if (s.kind == "lora")
    w->kind = Kind::kLora;
  else
    throw Error("FastActor: unknown actor kind '" + s.kind + "'");
  if (s.main.size() < 2) throw Error("FastActor: the snapshot has no hidden layer");
  w->rank = w->kind == Kind::kLora ? s.rank : 0;
  for (size_t l = 0; l < s.main.size(); ++l) {
    Layer layer = make_layer(s.main[l]);
    if (w->kind == Kind::kLora && l + 1 < s.main.size()) {
      layer.vt = s.lora_v[l].data;        // V [in, r] is already input-major
      layer.ut = transpose(s.lora_u[l]);  // U [out, r] -> Uᵀ [r, out]
    }
    w->max_width = std::max(w->max_width, layer.out);
    if (w->kind == Kind::kFilm && l + 1 < s.main.size()) {
      w->film_offset.insert(w->film_offset.end(), layer.out, 1.0f);
      w->film_offset.insert(w->film_offset.end(), layer.out, 0.0f);
    }
    w->main.push_back(std::move(layer));
  }
  const int first_in = w->kind == Kind::kMlp ? s.dims.obs + s.dims.lam : s.dims.obs;
  if (w->main.front().in != first_in || w->main.back().out != s.dims.act)
    throw Error("FastActor: snapshot layer sizes do not match its dims");
  if (w->kind != Kind::kMlp) {
    for (const Dense& d : s.trunk) w->trunk.push_back(make_layer(d));
    w->head = make_layer(s.head);
    w->cond_dim = w->head.out;
  }
  impl_ = std::make_unique<Impl>(std::move(w));
}

const Dims& FastActor::dims() const {
  if (!impl_) throw Error("FastActor: no weights set");
  return impl_->w->dims;
}

void FastActor::forward(const float* obs, const float* lam, int batch, float* out) {
  if (!impl_) throw Error("FastActor: no weights set");
  const Dims& d = impl_->w->dims;
  if (d.lam > 0 && lam == nullptr && batch > 0) throw Error("FastActor: this actor needs λ rows");
  int b = 0;
  const float* o[kGroup];
  const float* l[kGroup];
  float* a[kGroup];
  auto point = [&](int s, int row) {
    o[s] = obs + static_cast<size_t>(row) * d.obs;
    l[s] = d.lam > 0 ? lam + static_cast<size_t>(row) * d.lam : nullptr;
    a[s] = out + static_cast<size_t>(row) * d.act;
  };
  for (; b + kGroup <= batch; b += kGroup) {
    for (int s = 0; s < kGroup; ++s) point(s, b + s);
    impl_->rows<kGroup>(o, l, a);
  }
  for (; b < batch; ++b) {
    point(0, b);
    impl_->rows<1>(o, l, a);
  }
}

}  // namespace hyperrl::nn
