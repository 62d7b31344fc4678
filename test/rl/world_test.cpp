// The data-parallel world (rl/world.h): where a process sits (torchrun, SLURM, host lists), the
// split of the rows and episodes, the Gloo collectives between two ranks in one process (threads
// over loopback), a lost rank as an error, and the PPO update of a 2-rank world against one
// learner over the whole rollout: uneven minibatches (a rank with no sample in one), the world-wide
// KL stop, value clipping. The CLI test (test/cli/distributed.sh) runs real processes.
#include "hyperrl/rl/world.h"

#include <netinet/in.h>
#include <sys/socket.h>
#include <torch/torch.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <map>
#include <thread>

#include "hyperrl/core/blas.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/episode_set.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/rl/ppo.h"

using namespace hyperrl;

namespace {

// getenv over a map
std::function<const char*(const char*)> env_of(const std::map<std::string, std::string>& m) {
  return [m](const char* k) -> const char* {
    const auto it = m.find(k);
    return it == m.end() ? nullptr : it->second.c_str();
  };
}

int free_port() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  REQUIRE(::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0);
  socklen_t len = sizeof a;
  ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(fd);
  return ntohs(a.sin_port);
}

rl::WorldSpec spec(int rank, int port, double timeout_s = 20) {
  rl::WorldSpec s;
  s.rank = rank;
  s.size = 2;
  s.master_port = port;
  s.timeout_s = timeout_s;
  s.source = "test";
  return s;
}

// Runs f(world) on two ranks in two threads; rethrows the first failure.
void two_ranks(const std::function<void(rl::World&)>& f, double timeout_s = 20) {
  const int port = free_port();
  std::exception_ptr err[2];
  std::thread t[2];
  for (int r = 0; r < 2; ++r)
    t[r] = std::thread([&, r] {
      try {
        rl::World w(spec(r, port, timeout_s));
        f(w);
      } catch (...) {
        err[r] = std::current_exception();
      }
    });
  for (auto& x : t) x.join();
  for (auto& e : err)
    if (e) std::rethrow_exception(e);
}

// Two ranks in one process run their GEMMs at the same time. Debian's serial OpenBLAS (the selected
// libblas.so.3) is built without locking and is not safe for that: concurrent GEMMs corrupt each
// other's buffers (the concurrency test below fails 3-9 of 80 updates with it). CTest runs torch.rl
// on the pthread build with one thread (test/CMakeLists.txt), which is.
void require_thread_safe_blas() {
  const BlasInfo b = blas_info();
  INFO("BLAS: " << describe_blas());
  REQUIRE_FALSE(b.config.find("SINGLE_THREADED") != std::string::npos);
}

}  // namespace

TEST_CASE("world: torchrun's and SLURM's variables", "[rl]") {
  SECTION("none: a single process") {
    const rl::WorldSpec s = rl::world_from_environment(env_of({}));
    CHECK(s.size == 1);
    CHECK(s.rank == 0);
  }
  SECTION("torchrun") {
    const rl::WorldSpec s = rl::world_from_environment(env_of({{"RANK", "3"},
                                                               {"WORLD_SIZE", "4"},
                                                               {"LOCAL_RANK", "1"},
                                                               {"MASTER_ADDR", "n7"},
                                                               {"MASTER_PORT", "1234"},
                                                               {"HYPERRL_DIST_TIMEOUT", "12.5"}}));
    CHECK(s.rank == 3);
    CHECK(s.size == 4);
    CHECK(s.local_rank == 1);
    CHECK(s.master_addr == "n7");
    CHECK(s.master_port == 1234);
    CHECK(s.timeout_s == 12.5);
    CHECK(s.source == "torchrun variables");
  }
  SECTION("SLURM inside an srun step: the master is the first node, the port from the job id") {
    const rl::WorldSpec s =
        rl::world_from_environment(env_of({{"SLURM_STEP_ID", "0"},
                                           {"SLURM_PROCID", "1"},
                                           {"SLURM_STEP_NUM_TASKS", "2"},
                                           {"SLURM_NTASKS", "8"},
                                           {"SLURM_LOCALID", "1"},
                                           {"SLURM_JOB_NODELIST", "gpu[003-004]"},
                                           {"SLURM_JOB_ID", "123456"}}));
    CHECK(s.rank == 1);
    CHECK(s.size == 2);  // the step's tasks, not the allocation's
    CHECK(s.local_rank == 1);
    CHECK(s.master_addr == "gpu003");
    CHECK(s.master_port == 29500 + 123456 % 10000);
  }
  SECTION("a batch script's own shell (no step) is one process") {
    const rl::WorldSpec s = rl::world_from_environment(
        env_of({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "4"}, {"SLURM_JOB_NODELIST", "n1"}}));
    CHECK(s.size == 1);
  }
  SECTION("malformed values name the variable") {
    CHECK_THROWS_WITH(rl::world_from_environment(env_of({{"RANK", "x"}, {"WORLD_SIZE", "2"}})),
                      Catch::Contains("RANK='x'"));
    CHECK_THROWS_WITH(rl::world_from_environment(env_of({{"RANK", "2"}, {"WORLD_SIZE", "2"}})),
                      Catch::Contains("RANK='2' is not an integer in [0, 1]"));
    CHECK_THROWS_WITH(rl::world_from_environment(env_of({{"RANK", "0"}})),
                      Catch::Contains("must be set together"));
    CHECK_THROWS_WITH(rl::world_from_environment(
                          env_of({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "70000"}})),
                      Catch::Contains("MASTER_PORT='70000'"));
    CHECK_THROWS_WITH(rl::world_from_environment(env_of({{"HYPERRL_DIST_TIMEOUT", "-1"}})),
                      Catch::Contains("HYPERRL_DIST_TIMEOUT"));
  }
}

TEST_CASE("world: the first host of a SLURM node list", "[rl]") {
  CHECK(rl::first_slurm_host("node[07-09,12],gpu1") == "node07");
  CHECK(rl::first_slurm_host("gpu1,gpu2") == "gpu1");
  CHECK(rl::first_slurm_host("a[3]") == "a3");
  CHECK(rl::first_slurm_host("n[1-2]-ib,m4") == "n1-ib");
  CHECK(rl::first_slurm_host("single") == "single");
  CHECK_THROWS_AS(rl::first_slurm_host("bad[1-2"), Error);
}

TEST_CASE("world: rows and episodes split over the ranks as in the whole batch", "[rl]") {
  const rl::RowShare s = rl::row_share(16, 1, 4);
  CHECK(s.base == 4);
  CHECK(s.rows == 4);
  CHECK(s.total == 16);
  CHECK_THROWS_WITH(rl::row_share(16, 0, 3), Catch::Contains("does not split evenly over 3"));
  const env::EpisodeSet whole{env::Protocol::kTrain, 5, 10, 40};
  for (int64_t base : {0, 3})
    for (int64_t r = 0; r < 3; ++r)
      for (int64_t j = 0; j < 4; ++j)
        CHECK(whole.shard(base, 6).episode_of(r, j, 3) == whole.episode_of(base + r, j, 6));
  CHECK(whole.past_end(50));
  CHECK_FALSE(whole.past_end(49));
}

TEST_CASE("world: Gloo collectives between two ranks", "[rl]") {
  two_ranks([](rl::World& w) {
    const int r = w.rank();
    torch::Tensor a = torch::tensor({1.0 + r, 10.0 * r}, torch::kFloat64);
    w.allreduce_sum(a, "test all-reduce");
    CHECK(a[0].item<double>() == 3.0);
    CHECK(a[1].item<double>() == 10.0);
    torch::Tensor b = torch::full({3}, static_cast<float>(r + 5));
    w.broadcast(b, 1, "test broadcast");
    CHECK(b.sum().item<float>() == 18.0f);
    // different sizes, one empty
    const auto all = w.allgather(r == 0 ? std::string() : std::string("rank one\0x", 10), "gather");
    REQUIRE(all.size() == 2);
    CHECK(all[0].empty());
    CHECK(all[1] == std::string("rank one\0x", 10));
    CHECK(w.any(r == 1, "any"));
    CHECK_FALSE(w.any(false, "any"));
    w.barrier("barrier");
  });
}

TEST_CASE("world: a rank that leaves is an error naming the collective on the other", "[rl]") {
  std::string message;
  two_ranks(
      [&](rl::World& w) {
        torch::Tensor a = torch::ones({4});
        w.allreduce_sum(a, "the first all-reduce");
        if (w.rank() == 1) return;  // its World closes its connections
        try {
          w.allreduce_sum(a, "the gradient all-reduce");
        } catch (const Error& e) {
          message = e.what();
        }
      },
      5);
  CHECK_THAT(message, Catch::Contains("rank 0 of 2") &&
                          Catch::Contains("the gradient all-reduce") &&
                          Catch::Contains("another rank exited or did not answer within 5 s"));
}

namespace {

std::shared_ptr<nn::ActorCriticImpl> model(const nn::Dims& dims) {
  torch::manual_seed(3);
  nn::ModelConfig m;
  m.hidden = {16, 16};
  return nn::make_actor_critic(m, dims);
}

// A rollout of T steps x 4 rows with fixed random content (the old log-probabilities the initial
// model's, perturbed), and rank r's rows [2r, 2r + 2) of it.
rl::RolloutTensors rollout(int64_t T, int64_t od, int64_t ad, int rank = -1) {
  const int64_t N = 4;
  auto m = model({static_cast<int>(od), 0, static_cast<int>(ad)});
  torch::manual_seed(11);
  rl::RolloutTensors d;
  d.obs = torch::randn({T, N, od});
  d.actions = torch::randn({T, N, ad});
  {
    torch::NoGradGuard ng;
    d.old_log_prob = m->evaluate(d.obs.reshape({T * N, od}), {}, d.actions.reshape({T * N, ad}))
                         .log_prob.reshape({T, N}) +
                     torch::randn({T, N}) * 0.05;
  }
  d.old_values = torch::randn({T, N});
  d.advantages = torch::randn({T, N}) * 3 + 0.5;
  d.returns = d.advantages + d.old_values;
  const auto rows = [&](torch::Tensor t) {
    t = rank < 0 ? t : t.narrow(1, 2 * rank, 2);
    return t.reshape({-1, t.dim() == 3 ? t.size(2) : 1}).squeeze(-1).contiguous();
  };
  d.obs = rows(d.obs);
  d.actions = rows(d.actions);
  d.old_log_prob = rows(d.old_log_prob);
  d.old_values = rows(d.old_values);
  d.advantages = rows(d.advantages);
  d.returns = rows(d.returns);
  return d;
}

}  // namespace

TEST_CASE("world: a 2-rank PPO update is the single learner's over the whole rollout", "[rl]") {
  require_thread_safe_blas();
  const int64_t T = 6, od = 5, ad = 2;
  const nn::Dims dims{static_cast<int>(od), 0, static_cast<int>(ad)};
  rl::PpoConfig c;
  c.batch_size = 5;  // 24 samples: minibatches 5, 5, 5, 5, 4, uneven over the ranks
  c.n_epochs = 4;
  c.lr = 3e-3;
  // The first epoch takes rank 0's 12 samples first (rows 0-1 of each step): its first two
  // minibatches hold no sample of rank 1 and its last two none of rank 0. Then random orders.
  const auto perm = [] {
    return [rng = Rng(9, 0), epoch = 0](int64_t n) mutable {
      if (epoch++ > 0) return rl::random_permutation(n, rng);
      std::vector<int64_t> p;
      for (int half = 0; half < 2; ++half)
        for (int64_t g = 0; g < n; ++g)
          if ((g % 4 >= 2) == (half == 1)) p.push_back(g);
      return p;
    };
  };
  const rl::RolloutTensors whole = rollout(T, od, ad),
                           part[2] = {rollout(T, od, ad, 0), rollout(T, od, ad, 1)};
  for (const double target_kl : {0.0, 0.004}) {
    for (const double clip_vf : {0.0, 0.1}) {
      CAPTURE(target_kl, clip_vf);
      c.target_kl = target_kl;
      c.clip_range_vf = clip_vf;
      auto one = model(dims);
      rl::PpoLearner single(one, c);
      const rl::UpdateStats s1 = single.update(whole, 1.0, perm());
      // the ranks' models are made here: torch's generator is global, the threads would race on it
      std::shared_ptr<nn::ActorCriticImpl> m[2] = {model(dims), model(dims)};
      rl::UpdateStats st[2];
      two_ranks([&](rl::World& w) {
        const int r = w.rank();
        rl::PpoLearner learner(m[r], c, std::shared_ptr<rl::World>(&w, [](rl::World*) {}),
                               rl::row_share(4, r, 2));
        st[r] = learner.update(part[r], 1.0, perm());
      });
      CHECK(st[0].minibatch_steps == s1.minibatch_steps);
      CHECK(st[1].minibatch_steps == s1.minibatch_steps);
      CHECK(st[0].early_stopped == s1.early_stopped);
      if (target_kl > 0) {  // the stop is exercised, after some steps
        CHECK(s1.early_stopped);
        CHECK(s1.minibatch_steps > 0);
      }
      CAPTURE(s1.minibatch_steps);
      CHECK(st[0].approx_kl == Approx(s1.approx_kl).epsilon(1e-4));
      CHECK(st[1].value_loss == Approx(s1.value_loss).epsilon(1e-4));
      CHECK(st[0].clip_fraction == Approx(s1.clip_fraction).margin(1e-9));
      CHECK(st[0].policy_gradient_loss == Approx(s1.policy_gradient_loss).margin(1e-6));
      const auto ref = one->parameters(), p0 = m[0]->parameters(), p1 = m[1]->parameters();
      double worst = 0, between = 0;
      for (size_t i = 0; i < ref.size(); ++i) {
        worst = std::max(worst, (p0[i] - ref[i]).abs().max().item<double>());

        between = std::max(between, (p0[i] - p1[i]).abs().max().item<double>());
      }
      CHECK(worst < 1e-5);
      CHECK(between == 0.0);  // the ranks hold the same parameters, bit for bit
    }
  }
}

namespace {
// `m` after one update on `data` (minibatches of 8, 3 epochs, lr 1e-2, a fixed permutation
// stream), with what `tweak` sets of the config.
// max over parameters of max |a − b|
double max_parameter_difference(nn::ActorCriticImpl& a, nn::ActorCriticImpl& b) {
  const auto pa = a.parameters(), pb = b.parameters();
  double worst = 0;
  for (size_t i = 0; i < pa.size(); ++i)
    worst = std::max(worst, (pa[i] - pb[i]).abs().max().item<double>());
  return worst;
}

template <class Tweak>
std::shared_ptr<nn::ActorCriticImpl> small_update(std::shared_ptr<nn::ActorCriticImpl> m,
                                                  const rl::RolloutTensors& data, bool fused,
                                                  Tweak tweak) {
  rl::PpoConfig c;
  c.batch_size = 8;
  c.n_epochs = 3;
  c.lr = 1e-2;
  c.fused_update = fused;
  tweak(c);
  rl::PpoLearner(m, c).update(
      data, 1.0, [rng = Rng(9, 0)](int64_t n) mutable { return rl::random_permutation(n, rng); });
  return m;
}
}  // namespace

TEST_CASE("the bounds loss: the fused and autograd updates agree and pull a saturated mean back",
          "[rl]") {
  const int64_t T = 6, od = 5, ad = 2;
  const nn::Dims dims{static_cast<int>(od), 0, static_cast<int>(ad)};
  const rl::RolloutTensors data = rollout(T, od, ad);
  const auto saturated = [&] {  // the action mean pushed to about +2.5 and −2 (beyond the clip)
    auto m = model(dims);
    torch::NoGradGuard ng;
    for (auto& p : m->named_parameters())
      if (p.key().rfind("actor", 0) == 0 && p.key().find("bias") != std::string::npos &&
          p.value().numel() == ad)
        p.value().add_(torch::tensor({2.5f, -2.0f}));
    return m;
  };
  const auto update = [&](bool fused, double coef) {
    return small_update(saturated(), data, fused, [&](rl::PpoConfig& c) { c.bound_coef = coef; });
  };
  const auto f = update(true, 1.0), a = update(false, 1.0), off = update(true, 0.0);
  CHECK(max_parameter_difference(*f, *a) < 1e-5);  // the hand-written gradient is autograd's
  torch::NoGradGuard ng;
  const auto mean_of = [&](const std::shared_ptr<nn::ActorCriticImpl>& m) {
    return m->evaluate(data.obs, {}, data.actions).mean;
  };
  const double b0 = rl::bound_loss(mean_of(saturated())).mean().item<double>();
  const double b_off = rl::bound_loss(mean_of(off)).mean().item<double>();
  const double b_on = rl::bound_loss(mean_of(f)).mean().item<double>();
  CHECK(b0 > 1.0);
  CHECK(b_on < 0.7 * b_off);  // the term pulls the means back towards [−1, 1]
}

TEST_CASE("CAPS: the fused and autograd updates agree and the means move towards their neighbours",
          "[rl]") {
  const int64_t T = 6, N = 4, od = 5, ad = 2;
  const nn::Dims dims{static_cast<int>(od), 0, static_cast<int>(ad)};
  rl::RolloutTensors data = rollout(T, od, ad);
  // the step after each sample of row i (k = t N + i): sample k + N; the last step's neighbour is
  // a fresh observation marked invalid, and so are a few episode ends
  torch::manual_seed(21);
  data.next_obs = torch::cat({data.obs.narrow(0, N, (T - 1) * N), torch::randn({N, od})});
  data.next_valid = torch::ones({T * N});
  data.next_valid.narrow(0, (T - 1) * N, N).zero_();
  data.next_valid[5] = 0.0f;
  data.next_valid[13] = 0.0f;
  const auto update = [&](bool fused, double temporal, double spatial) {
    auto m = model(dims);
    torch::manual_seed(5);  // the spatial term's perturbations
    return small_update(m, data, fused, [&](rl::PpoConfig& c) {
      c.caps_temporal = temporal;
      c.caps_spatial = spatial;
      c.caps_sigma = 0.3;
    });
  };
  const auto f = update(true, 2.0, 2.0), a = update(false, 2.0, 2.0);
  CHECK(max_parameter_difference(*f, *a) <
        1e-5);  // the hand-written gradient plus CAPS' is autograd's
  torch::NoGradGuard ng;
  const auto temporal_gap = [&](const std::shared_ptr<nn::ActorCriticImpl>& m) {
    const torch::Tensor d =
        rl::caps_distance(m->action_mean(data.obs, {}), m->action_mean(data.next_obs, {}));
    return (d * data.next_valid).sum().item<double>() / data.next_valid.sum().item<double>();
  };
  const double off = temporal_gap(update(true, 0.0, 0.0)),
               on = temporal_gap(update(true, 10.0, 0.0));
  CHECK(on < 0.7 * off);
  // the distance's closed form, and its gradient defined where the two means coincide
  const torch::Tensor x = torch::tensor({{3.0f, 4.0f}, {1.0f, 1.0f}});
  const torch::Tensor d = rl::caps_distance(x, torch::tensor({{0.0f, 0.0f}, {1.0f, 1.0f}}));
  CHECK(d[0].item<double>() == Approx(5.0));
  CHECK(d[1].item<double>() == Approx(1e-6).margin(1e-9));
}

TEST_CASE("two learners in two threads of one process give the sequential result", "[rl]") {
  require_thread_safe_blas();
  const int64_t T = 6, od = 5, ad = 2;
  const nn::Dims dims{static_cast<int>(od), 0, static_cast<int>(ad)};
  const rl::RolloutTensors data = rollout(T, od, ad);
  for (const bool fused : {true, false}) {
    CAPTURE(fused);
    rl::PpoConfig c;
    c.batch_size = 5;
    c.n_epochs = 4;
    c.lr = 3e-3;
    c.clip_range_vf = 0.1;
    c.fused_update = fused;
    const auto perm = [] {
      return [rng = Rng(9, 0)](int64_t n) mutable { return rl::random_permutation(n, rng); };
    };
    auto ref = model(dims);
    rl::PpoLearner(ref, c).update(data, 1.0, perm());
    int differ = 0;
    for (int round = 0; round < 10; ++round) {
      std::shared_ptr<nn::ActorCriticImpl> m[2] = {model(dims), model(dims)};
      std::thread t[2];
      for (int r = 0; r < 2; ++r)
        t[r] = std::thread([&, r] { rl::PpoLearner(m[r], c).update(data, 1.0, perm()); });
      for (auto& x : t) x.join();
      for (const auto& mr : m) {
        const auto a = ref->parameters(), b = mr->parameters();
        for (size_t i = 0; i < a.size(); ++i)
          if (!torch::equal(a[i], b[i])) {
            ++differ;
            break;
          }
      }
    }
    CHECK(differ == 0);
  }
}
