// Uses the installed package: flies the CZ-150 surrogate at its level trim for 10 s with the scalar
// simulator (the trim must hold), then loads a shipped policy from its weights file and checks that
// its action mean equals the shipped TorchScript actor's on the same inputs.
#include <torch/script.h>

#include <cmath>
#include <cstdio>
#include <string>

#include "hyperrl/nn/actor_critic.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/dynamics.h"
#include "hyperrl/sim/trim.h"

int main() {
  using namespace hyperrl;
  const std::string data = HYPERRL_DATA;
  const sim::Aircraft ac = sim::load_aircraft(data + "/configs/aircraft/cz150_surrogate.yaml");
  const sim::TrimResult trim = sim::solve_trim(ac, sim::TrimRequest{});
  sim::StateVector x = trim.x;
  for (int k = 0; k < 250; ++k) x = sim::rk4_step(ac, x, trim.cmd, sim::StepInputs{}, 0.04);
  const double climb = -(x[sim::kPd] - trim.x[sim::kPd]), along = x[sim::kPn];
  std::printf("trim at 21 m/s held for 10 s: %.3f m along, altitude change %.2e m\n", along, climb);
  if (std::fabs(along - 210.0) > 1e-3 || std::fabs(climb) > 1e-3) return 1;

  const nn::LoadedPolicy p = nn::load_policy(data + "/models/film_hc.weights");
  torch::jit::script::Module ts = torch::jit::load(data + "/models/film_hc.pt");
  torch::manual_seed(3);
  const torch::Tensor obs = torch::rand({8, p.dims.obs}) * 2 - 1;
  torch::Tensor lam = torch::zeros({8, p.dims.lam});
  lam.index_put_({torch::indexing::Slice(4), 4}, 1.0);   // rows 4-7: rudder failed ...
  lam.index_put_({torch::indexing::Slice(4), 5}, 0.25);  // ... stuck at 0.25
  torch::NoGradGuard no_grad;
  const torch::Tensor a = p.model->action_mean(obs, lam);
  const torch::Tensor b = ts.forward({obs, lam}).toTensor();
  const double diff = (a - b).abs().max().item<double>();
  std::printf("%s: weights vs TorchScript action mean, max |difference| %.3g\n",
              p.config.kind.c_str(), diff);
  return diff <= 1e-5 ? 0 : 1;
}
