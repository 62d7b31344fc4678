// An experiment file: the sections a `hyperrl train` run reads, composed into one typed struct.
// Plain C++ (no torch), so the CLI can validate a file without building a model.
#pragma once

#include <string>

#include "hyperrl/config/config.h"

namespace hyperrl::rl {

/// `run:` section: identity, seeding and threads of one training run.
struct RunConfig {
  std::string name = "quick";      // run name; the run directory is out_dir/name
  std::string out_dir = "runs";    // parent folder of run directories
  int64_t seed = 1;                // run seed: env episodes, network init and sampling derive from it
  int threads = 2;                 // environment worker threads (1..64)
  int torch_threads = 1;           // torch intra-op threads (1..64); never oversubscribe with workers

  void visit(config::Visitor& v) {
    v.field("name", name, config::non_empty());
    v.field("out_dir", out_dir, config::non_empty());
    v.field("seed", seed, config::non_negative());
    v.field("threads", threads, config::range(1, 64));
    v.field("torch_threads", torch_threads, config::range(1, 64));
  }
};

/// The whole experiment file.
struct ExperimentConfig {
  RunConfig run;

  void visit(config::Visitor& v) { v.section("run", run); }
};

}  // namespace hyperrl::rl
