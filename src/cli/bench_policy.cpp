// `hyperrl bench policy`: actor-forward latency (µs per call) of the C++ torch module, the exported
// TorchScript module, the hand-written FastActor and the C99 export (compiled here with the
// system's C compiler and loaded with dlopen; one call per row), per architecture and batch size,
// plus the cost of a PPO-style forward+backward with and without running the hypernetwork once per
// distinct λ. Median of several timed trials (numbers, not tests).
#include <dlfcn.h>
#include <torch/script.h>
#include <torch/torch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <sstream>

#include "commands.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/export/c_source.h"
#include "hyperrl/export/metadata.h"
#include "hyperrl/export/torchscript.h"
#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/nn/fast_actor.h"

namespace hyperrl::cli {

namespace {

// Median over `trials` of the mean µs per call, each trial at least `min_s` long.
double time_us(const std::function<void()>& fn, int trials, double min_s = 0.05) {
  using clock = std::chrono::steady_clock;
  fn();  // warm-up
  int64_t iters = 1;
  for (;;) {  // calibrate
    const auto t0 = clock::now();
    for (int64_t i = 0; i < iters; ++i) fn();
    const double s = std::chrono::duration<double>(clock::now() - t0).count();
    if (s >= min_s / 4 || iters > (int64_t{1} << 30)) {
      iters = std::max<int64_t>(1, static_cast<int64_t>(iters * min_s / std::max(s, 1e-9)));
      break;
    }
    iters *= 4;
  }
  std::vector<double> us;
  for (int t = 0; t < trials; ++t) {
    const auto t0 = clock::now();
    for (int64_t i = 0; i < iters; ++i) fn();
    us.push_back(std::chrono::duration<double, std::micro>(clock::now() - t0).count() / iters);
  }
  return median(us);
}

nn::ModelConfig parse_arch(const std::string& a) {
  nn::ModelConfig c;
  std::string s = a;
  if (s.size() > 3 && s.compare(s.size() - 3, 3, "_hc") == 0) {
    c.hyper_critic = true;
    s.resize(s.size() - 3);
  }
  if (s == "mlp" || s == "film") {
    c.kind = s;
  } else if (s.rfind("lora", 0) == 0 && s.size() > 4) {
    c.kind = "lora";
    c.lora_rank = std::stoi(s.substr(4));
  } else {
    throw Error("bench policy: unknown architecture '" + a +
                "' (mlp, film, film_hc, lora16, lora16_hc, ...)");
  }
  return c;
}

// The C export of `snap` built as a shared object with `cc` and loaded; null (with a note on
// stderr) when there is no compiler or the build fails.
using CAct = int (*)(const float*, const float*, float*);
CAct load_c_export(const nn::ActorSnapshot& snap, const exporter::ExportMetadata& meta,
                   const std::string& cc, const std::string& dir, const std::string& prefix) {
  exporter::export_c(snap, meta, dir, prefix, "bench");
  const std::string so = dir + "/" + prefix + ".so";
  const std::string cmd = cc + " -std=c99 -O2 -shared -fPIC -o '" + so + "' '" + dir + "/" +
                          prefix + ".c' -lm 2> '" + dir + "/" + prefix + ".log'";
  if (std::system(cmd.c_str()) != 0) {
    std::fprintf(stderr, "bench policy: '%s' failed; no C column\n", cmd.c_str());
    return nullptr;
  }
  void* h = ::dlopen(so.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (!h) return nullptr;
  return reinterpret_cast<CAct>(::dlsym(h, (prefix + "_act").c_str()));
}

}  // namespace

void add_bench_policy_command(CLI::App& app) {
  struct Opts {
    std::vector<std::string> archs = {"mlp",       "film",   "film_hc", "lora16",
                                      "lora16_hc", "lora32", "lora64"};
    std::vector<int> batches = {1, 64, 1024};
    int train_batch = 2048;
    int trials = 5;
    std::string cc = "cc";
  };
  auto o = std::make_shared<Opts>();
  auto* sub = bench_command(app)->add_subcommand(
      "policy",
      "Actor forward latency: torch module vs TorchScript vs FastActor; λ-dedup in training");
  sub->add_option("--arch", o->archs, "architectures")->delimiter(',')->capture_default_str();
  sub->add_option("--batch", o->batches, "batch sizes of the forward timings")
      ->delimiter(',')
      ->capture_default_str();
  sub->add_option("--train-batch", o->train_batch,
                  "minibatch of the forward+backward timing (0: skip)")
      ->capture_default_str();
  sub->add_option("--cc", o->cc, "C compiler of the C-export column (built -std=c99 -O2)")
      ->capture_default_str();
  sub->add_option("--trials", o->trials, "timed trials; the median is reported")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  on_run(sub, [o] {
    at::set_num_threads(1);
    torch::manual_seed(0);
    const env::TaskSpec spec = env::flight_task_spec("");  // the default flight task
    const nn::Dims dims{spec.obs_dim(), spec.lam_dim(), spec.act_dim()};
    const auto grid = spec.failure_grid();
    auto inputs = [&](int64_t b) {
      torch::Tensor obs = torch::rand({b, dims.obs}) * 2 - 1;
      torch::Tensor lam = torch::zeros({b, dims.lam});
      for (int64_t i = 0; i < b; ++i)
        lam[i] = torch::tensor(grid[static_cast<size_t>(i * 7) % grid.size()]);
      return std::make_pair(obs, lam);
    };
    std::printf("actor forward, µs per call (1 torch thread; median of %d trials)\n", o->trials);
    std::printf("%-11s %6s %12s %12s %12s %12s %12s\n", "arch", "batch", "torch", "torch-nodup",
                "torchscript", "FastActor", "C export");
    const std::string cdir =
        (std::filesystem::temp_directory_path() / ("hyperrl_bench_c_" + std::to_string(::getpid())))
            .string();
    for (const auto& a : o->archs) {
      const nn::ModelConfig cfg = parse_arch(a);
      nn::ModelConfig nodup_cfg = cfg;
      nodup_cfg.dedup_lambda = false;
      auto model = nn::make_actor_critic(cfg, dims);
      auto nodup = nn::make_actor_critic(nodup_cfg, dims);
      {
        torch::NoGradGuard g;
        auto src = model->named_parameters();
        for (auto& p : nodup->named_parameters()) p.value().copy_(src[p.key()]);
      }
      model->eval();
      nodup->eval();
      const nn::ActorSnapshot snap = model->actor_snapshot();
      torch::jit::Module ts = exporter::build_torchscript(snap, exporter::task_metadata(spec));
      nn::FastActor fast(snap);
      const CAct c_act = load_c_export(snap, exporter::task_metadata(spec), o->cc, cdir,
                                       "bench_" + std::to_string(&a - o->archs.data()));
      for (int b : o->batches) {
        const auto [obs, lam] = inputs(b);
        torch::Tensor out = torch::empty({b, dims.act});
        c10::InferenceMode guard;
        const double t_mod = time_us([&] { model->action_mean(obs, lam); }, o->trials);
        const double t_nodup = cfg.kind == "mlp" || b < cfg.dedup_min_batch
                                   ? t_mod
                                   : time_us([&] { nodup->action_mean(obs, lam); }, o->trials);
        std::vector<c10::IValue> args{obs, lam};
        const double t_ts = time_us([&] { ts.forward(args); }, o->trials);
        const double t_fast = time_us(
            [&] {
              fast.forward(obs.data_ptr<float>(), lam.data_ptr<float>(), b, out.data_ptr<float>());
            },
            o->trials);
        const float *po = obs.data_ptr<float>(), *pl = lam.data_ptr<float>();
        float* pa = out.data_ptr<float>();
        const double t_c =
            c_act ? time_us(
                        [&] {
                          for (int i = 0; i < b; ++i)
                            c_act(po + i * dims.obs, pl + i * dims.lam, pa + i * dims.act);
                        },
                        o->trials)
                  : NAN;
        std::printf("%-11s %6d %12.2f %12.2f %12.2f %12.2f %12.2f\n", a.c_str(), b, t_mod, t_nodup,
                    t_ts, t_fast, t_c);
      }
      if (o->train_batch > 0 && cfg.kind != "mlp") {
        const auto [obs, lam] = inputs(o->train_batch);
        const torch::Tensor act = torch::randn({o->train_batch, dims.act});
        model->train();
        nodup->train();
        auto step = [&](nn::ActorCriticImpl& m) {
          m.zero_grad();
          const nn::Evaluation e = m.evaluate(obs, lam, act);
          (e.log_prob.mean() + e.value.pow(2).mean()).backward();
        };
        const double t_d = time_us([&] { step(*model); }, o->trials);
        const double t_n = time_us([&] { step(*nodup); }, o->trials);
        std::printf(
            "%-11s %6d forward+backward (evaluate), ms: dedup %.3f, no dedup %.3f (%.2fx)\n",
            a.c_str(), o->train_batch, t_d / 1000, t_n / 1000, t_n / t_d);
      }
    }
    std::error_code ec;
    std::filesystem::remove_all(cdir, ec);
    return 0;
  });
}

}  // namespace hyperrl::cli
