// The PPO update on two threads: the BLAS two threads share (core/blas.h) against the process's
// own, and the learner's parameters after an update on 1 and 2 threads, bit for bit, for every
// fused architecture. Tagged [nn]: CTest runs these in torch.nn's process, on the serial OpenBLAS
// that install_deps selects and users run (torch.rl's process runs the thread-safe build).
#include <torch/torch.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "hyperrl/core/blas.h"
#include "hyperrl/core/rng.h"
#include "hyperrl/core/thread_pool.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fused.h"
#include "hyperrl/rl/ppo.h"

using namespace hyperrl;

namespace {

// Column-major C = op(A) op(B) through f, for `t` = "NN", "NT", "TN" or "TT".
std::vector<float> gemm(Sgemm f, const char* t, int m, int n, int k, const std::vector<float>& a,
                        const std::vector<float>& b) {
  std::vector<float> c(static_cast<size_t>(m) * n);
  const int lda = t[0] == 'N' ? m : k, ldb = t[1] == 'N' ? k : n;
  const float one = 1.0f, zero = 0.0f;
  f(&t[0], &t[1], &m, &n, &k, &one, a.data(), &lda, b.data(), &ldb, &zero, c.data(), &m);
  return c;
}

std::vector<float> normal(size_t n, std::mt19937& rng) {
  std::normal_distribution<float> d;
  std::vector<float> v(n);
  for (float& x : v) x = d(rng);
  return v;
}

// Whether this process must find a BLAS two threads may share: install_deps installs the pthread
// OpenBLAS beside the serial one (sanitizer builds open none).
bool shared_blas_expected() {
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  return false;
#else
  const BlasInfo b = blas_info();
  const std::string dir = b.library.substr(0, b.library.rfind('/'));
  return b.config.rfind("OpenBLAS", 0) == 0 &&
         std::filesystem::exists(dir.substr(0, dir.rfind('/')) +
                                 "/openblas-pthread/libopenblas.so.0");
#endif
}

}  // namespace

TEST_CASE("the BLAS two threads share computes the process's GEMMs, also two at once", "[nn]") {
  std::string why;
  const Sgemm shared = concurrent_sgemm(&why);
  INFO("BLAS: " << describe_blas() << "; " << why);
  if (shared_blas_expected()) REQUIRE(shared != nullptr);
  if (!shared) return;
  const Sgemm own = process_sgemm();
  std::mt19937 rng(3);
  // shapes of a minibatch's GEMMs (batch 1024 and 256, widths 64, 38, 4, 1, ranks 8..64) and odd
  // ones, none of them the probe's
  const int shapes[][3] = {{64, 256, 38}, {1, 1024, 64}, {64, 64, 256}, {8, 1000, 64},
                           {48, 333, 64}, {256, 32, 6},  {5, 7, 3}};
  for (const auto& s : shapes)
    for (const char* t : {"NN", "NT", "TN", "TT"}) {
      INFO(s[0] << "x" << s[1] << "x" << s[2] << " " << t);
      const auto a = normal(static_cast<size_t>(s[0]) * s[2], rng);
      const auto b = normal(static_cast<size_t>(s[2]) * s[1], rng);
      CHECK(gemm(shared, t, s[0], s[1], s[2], a, b) == gemm(own, t, s[0], s[1], s[2], a, b));
    }
  // two threads in it at once, each against its sequential result
  const auto a1 = normal(64 * 64, rng), b1 = normal(64 * 1024, rng);
  const auto a2 = normal(38 * 64, rng), b2 = normal(1024 * 38, rng);  // Aᵀ and Bᵀ stored
  const auto r1 = gemm(shared, "NN", 64, 1024, 64, a1, b1);
  const auto r2 = gemm(shared, "TT", 64, 1024, 38, a2, b2);
  int wrong[2] = {0, 0};
  std::thread other([&] {
    for (int i = 0; i < 400; ++i) wrong[0] += gemm(shared, "NN", 64, 1024, 64, a1, b1) != r1;
  });
  for (int i = 0; i < 400; ++i) wrong[1] += gemm(shared, "TT", 64, 1024, 38, a2, b2) != r2;
  other.join();
  CHECK(wrong[0] == 0);
  CHECK(wrong[1] == 0);
}

TEST_CASE("the update on two threads gives the one-thread parameters, bit for bit", "[nn]") {
  const nn::Dims dims{env::kObsDim, env::kLamDim, env::kActDim};
  const int64_t S = 600;  // two minibatches of 256 and one of 88 per epoch
  torch::manual_seed(21);
  rl::RolloutTensors d;
  d.obs = torch::rand({S, dims.obs}) * 2 - 1;
  d.lam = torch::zeros({S, dims.lam});
  for (int64_t i = 0; i < S; ++i) d.lam[i][(i % 3) * 2] = static_cast<float>(i % 5) / 4.0f - 0.5f;
  d.actions = torch::randn({S, dims.act}) * 0.4;
  d.old_values = torch::randn({S});
  d.advantages = torch::randn({S}) * 2 + 0.3;
  d.returns = d.advantages + d.old_values;
  struct Arch {
    const char* kind;
    int rank;
    bool hc;
  };
  for (const Arch a : {Arch{"mlp", 16, false}, Arch{"film", 16, true}, Arch{"lora", 64, false},
                       Arch{"lora", 16, true}}) {
    nn::ModelConfig mc;
    mc.kind = a.kind;
    mc.lora_rank = a.rank;
    mc.hyper_critic = a.hc;
    mc.lora_zero_u = false;
    INFO(nn::architecture_name(mc));
    std::vector<std::shared_ptr<nn::ActorCriticImpl>> m;
    for (int k = 0; k < 2; ++k) {
      torch::manual_seed(5);
      m.push_back(nn::make_actor_critic(mc, dims));
    }
    {
      torch::NoGradGuard ng;
      d.old_log_prob = m[0]->evaluate(d.obs, d.lam, d.actions).log_prob + torch::randn({S}) * 0.05;
    }
    std::vector<torch::Tensor> init;
    for (const auto& p : m[0]->parameters()) init.push_back(p.detach().clone());
    rl::PpoConfig c;
    c.batch_size = 256;
    c.n_epochs = 3;
    c.lr = 3e-3;
    rl::PpoLearner one(m[0], c, nullptr, {}, 1), two(m[1], c, nullptr, {}, 2);
    CHECK(one.threads() == 1);
    // else the comparison below would be one thread against one
    if (shared_blas_expected()) REQUIRE(two.threads() == 2);
    const auto permute = [](uint64_t seed) {
      return [rng = Rng(seed, 0)](int64_t n) mutable { return rl::random_permutation(n, rng); };
    };
    for (int u = 0; u < 2; ++u) {
      const rl::UpdateStats s1 = one.update(d, 1.0, permute(u)),
                            s2 = two.update(d, 1.0, permute(u));
      CHECK(s1.loss == s2.loss);
      CHECK(s1.approx_kl == s2.approx_kl);
    }
    const auto p1 = m[0]->parameters(), p2 = m[1]->parameters();
    REQUIRE(p1.size() == p2.size());
    int moved = 0;
    for (size_t i = 0; i < p1.size(); ++i) {
      CHECK(torch::equal(p1[i], p2[i]));
      moved += !torch::equal(p1[i], init[i]);
    }
    CHECK(moved == static_cast<int>(p1.size()));  // every parameter took part in the update
  }
}
