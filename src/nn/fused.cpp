// The fused forward + backward of the actor-critics (fused.h). Per main network, with x_0 the input
// and m the modulation rows (FiLM: [s_0, t_0, s_1, t_1, ...]; LoRA: [r_0, r_1, ...]):
//   z_l = x_l W_lᵀ + b_l (+ ((x_l V_l) ⊙ r_l) U_lᵀ for LoRA),  x_{l+1} = tanh(s_l ⊙ z_l + t_l)
//   (FiLM) or tanh(z_l),  out = x_L W_Lᵀ + b_L;
// backward with g_u = g_x ⊙ (1 − x_{l+1}²): FiLM g_s = g_u ⊙ z, g_t = g_u, g_z = g_u ⊙ s; LoRA
// g_U = g_zᵀ (q ⊙ r), g_r = (g_z U) ⊙ q, g_q = (g_z U) ⊙ r, g_V = x_lᵀ g_q; then g_W = g_zᵀ x_l,
// g_b = Σ g_z, g_x_l = g_z W_l (+ g_q V_lᵀ). The hypernetwork (trunk, heads) runs once per
// distinct λ row when the model would (the main networks read and accumulate through the sample →
// row map), and the trunk sums the actor head's and the critic head's gradients. GEMMs go to the
// BLAS autograd uses (sgemm_ called directly when the process has loaded it, else through ATen)
// into buffers kept between minibatches; tanh is the fast rational form FastActor uses. With a
// pool of two or more threads and a BLAS two threads may share (core/blas.h), the actor and the
// critic run their forward and backward at the same time, each on its own buffers: the same
// operations in the same order as on one thread, so the result does not depend on the count.
#include "hyperrl/nn/fused.h"

#include <torch/torch.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <map>
#include <thread>

#include "fused_kernels.h"
#include "hyperrl/core/blas.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/thread_pool.h"

namespace hyperrl::nn {

namespace {

enum class Mode { kPlain, kFilm, kLora };

// A tensor of shape {rows, cols} reusing `t`'s storage (grown when needed).
torch::Tensor& shaped(torch::Tensor& t, int64_t rows, int64_t cols) {
  if (!t.defined()) t = torch::empty({rows, cols});
  t.resize_({rows, cols});
  return t;
}

// The .grad of parameter p, allocated when undefined.
torch::Tensor& grad_of(torch::Tensor& p) {
  if (!p.grad().defined()) p.mutable_grad() = torch::empty_like(p);
  return p.mutable_grad();
}

// Row-major C [M, N] = op(A) op(B) + beta C, with op(A) [M, K], op(B) [K, N] and each matrix's
// row length lda, ldb, ldc (column-major BLAS computes Cᵀ = op(B)ᵀ op(A)ᵀ).
void gemm(Sgemm f, bool ta, bool tb, int64_t M, int64_t N, int64_t K, const float* A, int64_t lda,
          const float* B, int64_t ldb, float beta, float* C, int64_t ldc) {
  const char ca = ta ? 'T' : 'N', cb = tb ? 'T' : 'N';
  const int m = static_cast<int>(N), n = static_cast<int>(M), k = static_cast<int>(K);
  const int la = static_cast<int>(lda), lb = static_cast<int>(ldb), lc = static_cast<int>(ldc);
  const float one = 1.0f;
  f(&cb, &ca, &m, &n, &k, &one, B, &lb, A, &la, &beta, C, &lc);
}

// C = op(A) op(B) (beta 0: C shaped here) or C += op(A) op(B) (beta 1) for contiguous A and B,
// through the BLAS `f` called directly (at a minibatch's sizes ATen's dispatch per GEMM is a large
// part of a small GEMM's time), or through ATen without one.
void mm(Sgemm f, torch::Tensor& C, const torch::Tensor& A, bool ta, const torch::Tensor& B, bool tb,
        float beta) {
  const int64_t M = A.size(ta ? 1 : 0), K = A.size(ta ? 0 : 1), N = B.size(tb ? 0 : 1);
  if (beta == 0.0f) shaped(C, M, N);
  if (!f || M == 0) {
    const torch::Tensor a = ta ? A.t() : A, b = tb ? B.t() : B;
    if (beta == 0.0f)
      at::mm_out(C, a, b);
    else
      C.addmm_(a, b);
    return;
  }
  gemm(f, ta, tb, M, N, K, A.data_ptr<float>(), A.size(1), B.data_ptr<float>(), B.size(1), beta,
       C.data_ptr<float>(), N);
}

// y = x Wᵀ + b into y.
void linear(Sgemm f, torch::Tensor& y, const torch::Tensor& x, const torch::Tensor& w,
            const torch::Tensor& b) {
  const int64_t B = x.size(0), out = w.size(0);
  shaped(y, B, out);
  if (!f || B == 0) {
    at::addmm_out(y, b, x, w.t());
    return;
  }
  float* yd = y.data_ptr<float>();
  const float* bd = b.data_ptr<float>();
  for (int64_t i = 0; i < B; ++i) std::copy(bd, bd + out, yd + i * out);
  mm(f, y, x, false, w, true, 1.0f);
}

// dW = gᵀ x, db = Σ_rows g into the parameters' .grad.
void linear_grads(Sgemm f, torch::Tensor& w, torch::Tensor& b, const torch::Tensor& g,
                  const torch::Tensor& x) {
  const int64_t B = g.size(0), out = g.size(1);
  if (!f || B == 0) {
    at::mm_out(grad_of(w), g.t(), x);
    at::sum_out(grad_of(b), g, {0});
    return;
  }
  mm(f, grad_of(w), g, true, x, false, 0.0f);
  const float* gd = g.data_ptr<float>();
  float* db = grad_of(b).data_ptr<float>();
  std::fill(db, db + out, 0.0f);
  for (int64_t i = 0; i < B; ++i) {
    const float* gi = gd + i * out;
    for (int64_t j = 0; j < out; ++j) db[j] += gi[j];
  }
}

namespace k = fused_kernels;

struct Lin {
  torch::Tensor w, b;  // the module's parameters [out, in], [out]
};

// One main network (plain, FiLM or LoRA) and the activations of its last forward.
struct Net {
  Sgemm f = nullptr;  // the BLAS its GEMMs call (null: ATen)
  Mode mode = Mode::kPlain;
  int64_t rank = 0;
  std::vector<int64_t> width;   // hidden widths
  std::vector<int64_t> offset;  // per hidden layer: its first modulation column
  int64_t mod_dim = 0;
  std::vector<Lin> layers;          // hidden layers then the output layer
  std::vector<torch::Tensor> u, v;  // LoRA U_l [width_l, r], V_l [in_l, r]
  torch::Tensor x;                  // input of the last forward [B, in]
  std::vector<torch::Tensor> z, h;  // z_l, x_{l+1} = tanh(...)
  std::vector<torch::Tensor> q, m;  // LoRA: x_l V_l, q ⊙ r_l
  torch::Tensor out;                // [B, out]
  // backward: dL/dout, per hidden layer g_u (g_x of its output, then through tanh), FiLM's g_z
  // and LoRA's g_q; LoRA's scratch g_z U
  torch::Tensor g_out;
  std::vector<torch::Tensor> gu, gzf, gq;
  torch::Tensor gm;

  size_t hidden() const { return width.size(); }

  // mod: [rows, mod_dim] modulation; row: sample -> its row (null: sample i uses row i).
  void forward(const torch::Tensor& input, const torch::Tensor& mod, const int64_t* row) {
    x = input;
    const int64_t B = input.size(0);
    const float* md = mod.defined() ? mod.data_ptr<float>() : nullptr;
    const int64_t M = mod_dim;
    const torch::Tensor* at = &x;
    for (size_t l = 0; l < hidden(); ++l) {
      const int64_t H = width[l];
      linear(f, z[l], *at, layers[l].w, layers[l].b);
      if (mode == Mode::kLora) {
        mm(f, q[l], *at, false, v[l], false, 0.0f);
        k::lora_forward(shaped(m[l], B, rank).data_ptr<float>(), q[l].data_ptr<float>(), md, row, B,
                        rank, M, offset[l]);
        mm(f, z[l], m[l], false, u[l], true, 1.0f);
      }
      shaped(h[l], B, H);
      float* hd = h[l].data_ptr<float>();
      const float* zd = z[l].data_ptr<float>();
      if (mode == Mode::kFilm)
        k::film_forward(hd, zd, md, row, B, H, M, offset[l]);
      else
        k::tanh_forward(hd, zd, B * H);
      at = &h[l];
    }
    linear(f, out, *at, layers.back().w, layers.back().b);
  }

  // The backward in two parts: chain() carries dL/dout [B, out] down through the layers (and, for
  // FiLM/LoRA, writes dL/dmod into gmod [rows, mod_dim]: every column written (row null), or added
  // to rows the caller zeroed (row)), keeping every layer's gradients; the weight gradients that
  // need nothing further down are tasks, run after it in any order and on any thread.
  void chain(const torch::Tensor& gout, const torch::Tensor& mod, const int64_t* row,
             torch::Tensor* gmod) {
    const int64_t B = x.size(0);
    const int64_t M = mod_dim;
    const float* md = mod.defined() ? mod.data_ptr<float>() : nullptr;
    float* gmd = gmod ? gmod->data_ptr<float>() : nullptr;
    const size_t L = hidden();
    g_out = gout;
    mm(f, gu[L - 1], gout, false, layers[L].w, false, 0.0f);
    for (size_t l = L; l-- > 0;) {
      const int64_t H = width[l];
      k::tanh_backward(gu[l].data_ptr<float>(), h[l].data_ptr<float>(), B * H);  // g_x -> g_u
      if (mode == Mode::kFilm) {
        k::film_backward(shaped(gzf[l], B, H).data_ptr<float>(), gmd, gu[l].data_ptr<float>(),
                         z[l].data_ptr<float>(), md, row, B, H, M, offset[l]);
      } else if (mode == Mode::kLora) {
        mm(f, gm, gu[l], false, u[l], false, 0.0f);
        k::lora_backward(shaped(gq[l], B, rank).data_ptr<float>(), gmd, gm.data_ptr<float>(),
                         q[l].data_ptr<float>(), md, row, B, rank, M, offset[l]);
      }
      if (l > 0) {
        mm(f, gu[l - 1], g_z(l), false, layers[l].w, false, 0.0f);
        if (mode == Mode::kLora) mm(f, gu[l - 1], gq[l], false, v[l], true, 1.0f);
      }
    }
  }
  // g_z of hidden layer l: FiLM's, else g_u itself
  const torch::Tensor& g_z(size_t l) const { return mode == Mode::kFilm ? gzf[l] : gu[l]; }
  // The weight-gradient tasks: 0 the output layer's W and b; then per hidden layer its W and b
  // and, for LoRA, U and V.
  int tasks() const { return 1 + static_cast<int>(hidden()) * (mode == Mode::kLora ? 3 : 1); }
  void task(int t) {
    const size_t L = hidden();
    if (t == 0) {
      linear_grads(f, layers[L].w, layers[L].b, g_out, h[L - 1]);
      return;
    }
    const int per = mode == Mode::kLora ? 3 : 1;
    const size_t l = static_cast<size_t>((t - 1) / per);
    const torch::Tensor& xin = l == 0 ? x : h[l - 1];
    switch ((t - 1) % per) {
      case 0:
        linear_grads(f, layers[l].w, layers[l].b, g_z(l), xin);
        break;
      case 1:
        mm(f, grad_of(u[l]), gu[l], true, m[l], false, 0.0f);
        break;
      default:
        mm(f, grad_of(v[l]), xin, true, gq[l], false, 0.0f);
    }
  }
};

// The hypernetwork: trunk and the heads of the conditioned networks, on λ's distinct rows.
struct Hyper {
  Sgemm f = nullptr;
  Lin t0, t1;
  struct Head {
    Lin lin;
    Mode mode = Mode::kFilm;
    float scale = 0.1f;         // FiLM 0.1, LoRA 1 / n_r
    std::vector<float> offset;  // FiLM: 1 at scale entries, 0 at shift entries
    torch::Tensor p, mod;       // head output, modulation [distinct rows, M]
  };
  std::vector<Head> heads;  // actor, then the critic's with +HC
  bool dedup_enabled = true;
  int64_t dedup_min_batch = 64;
  bool dedup = false;
  torch::Tensor first, inverse, rows, rows_buf, y0, zl, gz, gy;  // rows: rows_buf or the input

  void forward(const torch::Tensor& lam) {
    const int64_t B = lam.size(0);
    dedup = dedup_enabled && B >= dedup_min_batch && distinct_lambda_rows(lam, first, inverse);
    if (dedup) {
      rows = at::index_select_out(shaped(rows_buf, first.size(0), lam.size(1)), lam, 0, first);
    } else {
      rows = lam;
    }
    linear(f, y0, rows, t0.w, t0.b);
    k::tanh_forward(y0.data_ptr<float>(), y0.data_ptr<float>(), y0.numel());
    linear(f, zl, y0, t1.w, t1.b);
    k::tanh_forward(zl.data_ptr<float>(), zl.data_ptr<float>(), zl.numel());
    const int64_t D = rows.size(0);
    for (Head& hd : heads) {
      linear(f, hd.p, zl, hd.lin.w, hd.lin.b);
      const int64_t M = hd.p.size(1);
      k::head_forward(shaped(hd.mod, D, M).data_ptr<float>(), hd.p.data_ptr<float>(),
                      hd.offset.data(), hd.mode == Mode::kFilm, hd.scale, D, M);
    }
  }

  /// Sample -> modulation row of the last forward (null: one row per sample). The main networks
  /// read and accumulate through it, so no [B, M] copy of the modulation is made.
  const int64_t* row() const { return dedup ? inverse.data_ptr<int64_t>() : nullptr; }

  // gmods[k]: dL/dmod [D, M_k] of head k on the distinct rows (overwritten: dL/dp).
  void backward(const std::vector<torch::Tensor*>& gmods) {
    const int64_t D = rows.size(0);
    for (size_t k = 0; k < heads.size(); ++k) {
      Head& hd = heads[k];
      const int64_t M = hd.p.size(1);
      torch::Tensor& g = *gmods[k];
      // dL/dp = dL/dmod · (0.1 | 1 / n_r), in place
      k::head_backward(g.data_ptr<float>(), hd.mode == Mode::kFilm, hd.scale, D * M);
      linear_grads(f, hd.lin.w, hd.lin.b, g, zl);
      mm(f, gz, g, false, hd.lin.w, false, k == 0 ? 0.0f : 1.0f);
    }
    k::tanh_backward(gz.data_ptr<float>(), zl.data_ptr<float>(), gz.numel());
    linear_grads(f, t1.w, t1.b, gz, y0);
    mm(f, gy, gz, false, t1.w, false, 0.0f);
    k::tanh_backward(gy.data_ptr<float>(), y0.data_ptr<float>(), gy.numel());
    linear_grads(f, t0.w, t0.b, gy, rows);
  }
};

}  // namespace

std::string fused_unsupported_reason(const ActorCriticImpl& model) {
  if (model.config().spectral_norm) return "spectral normalisation is not fused";
  return "";
}

struct FusedActorCritic::Impl {
  ThreadPool* pool = nullptr;  // non-null: the actor and the critic run in parallel
  Dims dims;
  bool hyper = false, hyper_critic = false;
  Net actor, critic;
  Hyper hn;
  torch::Tensor log_std;
  torch::Tensor input, input_buf;  // [obs, λ] for the networks that take it (input_buf's or obs)
  torch::Tensor value;             // [B] view of critic.out
  torch::Tensor g_mod_a, g_mod_c, g_value2;

  // actor() then critic(), or both at once on the pool.
  template <class A, class C>
  void both(const A& actor_part, const C& critic_part) {
    if (!pool) {
      actor_part();
      critic_part();
      return;
    }
    pool->parallel_for(2, [&](int, size_t b, size_t e) {
      torch::NoGradGuard ng;  // thread-local: the pool's thread has none of its own
      for (size_t i = b; i < e; ++i) i == 0 ? actor_part() : critic_part();
    });
  }
};

int FusedActorCritic::threads() const { return impl_->pool ? impl_->pool->size() : 1; }

FusedActorCritic::FusedActorCritic(ActorCriticImpl& model, ThreadPool* pool)
    : impl_(std::make_unique<Impl>()) {
  const std::string why = fused_unsupported_reason(model);
  if (!why.empty()) throw Error("fused update: " + why);
  Impl& s = *impl_;
  // one BLAS for every GEMM of the pass; concurrent_sgemm() computes what process_sgemm() does
  const Sgemm shared = pool && pool->size() > 1 ? concurrent_sgemm() : nullptr;
  const Sgemm f = shared ? shared : process_sgemm();
  s.pool = shared ? pool : nullptr;
  s.actor.f = s.critic.f = s.hn.f = f;
  const ModelConfig& cfg = model.config();
  s.dims = model.dims();
  s.hyper = cfg.kind != "mlp";
  s.hyper_critic = s.hyper && cfg.hyper_critic;
  std::map<std::string, torch::Tensor> p;
  for (auto& kv : model.named_parameters()) p[kv.key()] = kv.value();
  auto get = [&](const std::string& name) {
    const auto it = p.find(name);
    if (it == p.end()) throw Error("fused update: the model has no parameter '" + name + "'");
    return it->second;
  };
  auto bind = [&](Net& n, const std::string& prefix, Mode mode) {
    n.mode = mode;
    n.rank = mode == Mode::kLora ? cfg.lora_rank : 0;
    int64_t off = 0;
    for (size_t l = 0; l < cfg.hidden.size(); ++l) {
      const std::string i = std::to_string(l);
      n.width.push_back(cfg.hidden[l]);
      n.offset.push_back(off);
      off += mode == Mode::kFilm ? 2 * cfg.hidden[l] : mode == Mode::kLora ? n.rank : 0;
      n.layers.push_back({get(prefix + ".l" + i + ".weight"), get(prefix + ".l" + i + ".bias")});
      if (mode == Mode::kLora) {
        n.u.push_back(get(prefix + ".lora_u" + i));
        n.v.push_back(get(prefix + ".lora_v" + i));
      }
    }
    n.mod_dim = off;
    n.layers.push_back({get(prefix + ".out.weight"), get(prefix + ".out.bias")});
    for (auto* t : {&n.z, &n.h, &n.q, &n.m, &n.gu, &n.gzf, &n.gq}) t->resize(n.hidden());
  };
  const Mode cond = cfg.kind == "film"   ? Mode::kFilm
                    : cfg.kind == "lora" ? Mode::kLora
                                         : Mode::kPlain;
  bind(s.actor, "actor", cond);
  bind(s.critic, "critic", s.hyper_critic ? cond : Mode::kPlain);
  s.log_std = get("log_std");
  if (s.hyper) {
    s.hn.t0 = {get("trunk.l0.weight"), get("trunk.l0.bias")};
    s.hn.t1 = {get("trunk.l1.weight"), get("trunk.l1.bias")};
    s.hn.dedup_enabled = cfg.dedup_lambda;
    s.hn.dedup_min_batch = cfg.dedup_min_batch;
    auto head = [&](const std::string& name, const Net& n) {
      Hyper::Head h;
      h.lin = {get(name + ".weight"), get(name + ".bias")};
      h.mode = n.mode;
      h.scale = n.mode == Mode::kFilm ? 0.1f : static_cast<float>(n.rank);
      if (n.mode == Mode::kFilm)
        for (int64_t w : n.width) {
          h.offset.insert(h.offset.end(), w, 1.0f);
          h.offset.insert(h.offset.end(), w, 0.0f);
        }
      return h;
    };
    s.hn.heads.push_back(head("actor_head", s.actor));
    if (s.hyper_critic) s.hn.heads.push_back(head("critic_head", s.critic));
  }
}

FusedActorCritic::~FusedActorCritic() = default;

void FusedActorCritic::forward(const torch::Tensor& obs, const torch::Tensor& lam) {
  torch::NoGradGuard ng;
  Impl& s = *impl_;
  TORCH_CHECK(obs.dim() == 2 && obs.size(1) == s.dims.obs && obs.is_contiguous() &&
                  obs.scalar_type() == torch::kFloat32,
              "fused forward: obs must be contiguous float [B, ", s.dims.obs, "]");
  if (s.dims.lam > 0)
    TORCH_CHECK(lam.defined() && lam.dim() == 2 && lam.size(0) == obs.size(0) &&
                    lam.size(1) == s.dims.lam && lam.is_contiguous() &&
                    lam.scalar_type() == torch::kFloat32,
                "fused forward: lam must be contiguous float [B, ", s.dims.lam, "]");
  const bool joined_actor = !s.hyper, joined_critic = !s.hyper_critic;
  if ((joined_actor || joined_critic) && s.dims.lam > 0)
    s.input = at::cat_out(shaped(s.input_buf, obs.size(0), s.dims.obs + s.dims.lam), {obs, lam}, 1);
  else
    s.input = obs;
  if (s.hyper) s.hn.forward(lam);
  const torch::Tensor none;
  const int64_t* row = s.hyper ? s.hn.row() : nullptr;
  s.both(
      [&] {
        s.actor.forward(joined_actor ? s.input : obs, s.hyper ? s.hn.heads[0].mod : none, row);
      },
      [&] {
        s.critic.forward(joined_critic ? s.input : obs, s.hyper_critic ? s.hn.heads[1].mod : none,
                         row);
      });
  s.value = s.critic.out.view({-1});
}

const torch::Tensor& FusedActorCritic::mean() const { return impl_->actor.out; }
const torch::Tensor& FusedActorCritic::value() const { return impl_->value; }

void FusedActorCritic::backward(const torch::Tensor& g_mean, const torch::Tensor& g_value,
                                const torch::Tensor& g_log_std) {
  torch::NoGradGuard ng;
  Impl& s = *impl_;
  const int64_t B = s.actor.x.size(0);
  TORCH_CHECK(g_mean.sizes() == s.actor.out.sizes() && g_value.numel() == B &&
                  g_log_std.numel() == s.dims.act,
              "fused backward: gradient shapes differ from the last forward's outputs");
  const torch::Tensor gv = g_value.reshape({B, 1});
  torch::Tensor* ga = nullptr;
  torch::Tensor* gc = nullptr;
  // dL/dmod on the hypernetwork's rows: one per sample, or λ's distinct rows accumulated
  const int64_t* row = s.hyper ? s.hn.row() : nullptr;
  const int64_t D = s.hyper ? s.hn.rows.size(0) : B;
  if (s.hyper) ga = &shaped(s.g_mod_a, D, s.actor.mod_dim);
  if (s.hyper_critic) gc = &shaped(s.g_mod_c, D, s.critic.mod_dim);
  if (row) {
    if (ga) ga->zero_();
    if (gc) gc->zero_();
  }
  const torch::Tensor none;
  const auto actor_chain = [&] {
    s.actor.chain(g_mean, s.hyper ? s.hn.heads[0].mod : none, row, ga);
  };
  const auto critic_chain = [&] {
    s.critic.chain(gv, s.hyper_critic ? s.hn.heads[1].mod : none, row, gc);
  };
  if (!s.pool) {
    actor_chain();
    critic_chain();
    for (Net* n : {&s.actor, &s.critic})
      for (int t = 0; t < n->tasks(); ++t) n->task(t);
  } else {
    // Lane k runs its network's chain, then takes weight-gradient tasks, its own network's first,
    // then the other's once that chain is done: each task is the same computation on either lane.
    Net* nets[2] = {&s.actor, &s.critic};
    std::atomic<int> next[2] = {0, 0};
    std::atomic<bool> chained[2] = {false, false};
    s.pool->parallel_for(2, [&](int, size_t b, size_t e) {
      torch::NoGradGuard ng;
      for (size_t k = b; k < e; ++k) {
        {
          // set even when the chain throws, so that the other lane never waits forever (the pool
          // rethrows the failure once both lanes are back)
          struct Done {
            std::atomic<bool>& flag;
            ~Done() { flag.store(true, std::memory_order_release); }
          } done{chained[k]};
          k == 0 ? actor_chain() : critic_chain();
        }
        for (const size_t j : {k, 1 - k}) {
          while (!chained[j].load(std::memory_order_acquire)) std::this_thread::yield();
          for (int t; (t = next[j]++) < nets[j]->tasks();) nets[j]->task(t);
        }
      }
    });
  }
  if (s.hyper) {
    std::vector<torch::Tensor*> g = {ga};
    if (gc) g.push_back(gc);
    s.hn.backward(g);
  }
  grad_of(s.log_std).copy_(g_log_std.reshape({s.dims.act}));
}

}  // namespace hyperrl::nn
