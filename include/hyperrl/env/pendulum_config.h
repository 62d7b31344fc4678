// The `pendulum:` config section (plain config data, apart from the env so that an experiment
// config can compose it without the environment).
#pragma once

namespace hyperrl::config {
class Visitor;
}

namespace hyperrl::env {

/// YAML section `pendulum:` (used when run.task = pendulum).
struct PendulumConfig {
  int max_steps = 200;  // time limit, steps (gym's TimeLimit for Pendulum-v1)
  double g = 10.0;      // gravity, m/s² (gym default 10.0)

  void visit(config::Visitor& v);
};

}  // namespace hyperrl::env
