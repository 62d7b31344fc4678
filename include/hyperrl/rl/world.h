// A data-parallel world of training processes on PyTorch's c10d: a TCPStore rendezvous at the
// master (rank 0 serves it) and a Gloo process group for the collectives (docs/distributed.md).
// Where a process sits comes from torchrun's variables (RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR,
// MASTER_PORT), from SLURM's inside an srun step (SLURM_PROCID, SLURM_STEP_NUM_TASKS or
// SLURM_NTASKS, SLURM_LOCALID, the master from SLURM_JOB_NODELIST), or from flags. A world of one
// is no world: every collective is the identity and nothing is connected.
#pragma once

#include <torch/types.h>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace hyperrl::rl {

/// Where this process sits in its world and how to reach the others.
struct WorldSpec {
  int rank = 0;
  int size = 1;
  int local_rank = 0;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  double timeout_s = 300.0;  // rendezvous and every collective; a rank silent longer ends the run
  std::string source = "single process";  // what set it: "torchrun variables", "SLURM", "flags"

  /// "rank 1 of 2 (SLURM; master node01:29731)".
  std::string describe() const;
};

/// The spec from the environment: torchrun's variables if RANK and WORLD_SIZE are set, else
/// SLURM's inside an srun step (SLURM_STEP_ID set), else a single process. HYPERRL_DIST_TIMEOUT
/// (seconds) sets the timeout. Throws hyperrl::Error naming the variable on a malformed value.
/// `getenv` is injectable for tests.
WorldSpec world_from_environment(const std::function<const char*(const char*)>& getenv = {});

/// The first host of a SLURM host list ("node[07-09,12],gpu1" -> "node07").
std::string first_slurm_host(const std::string& nodelist);

/// This process's rows of a batch of `total` rows split evenly over the world: rows
/// [base, base + rows). Throws hyperrl::Error when `total` is not a multiple of the world size.
struct RowShare {
  int64_t base = 0;
  int64_t rows = 0;
  int64_t total = 0;
};
RowShare row_share(int64_t total, int rank, int size, const std::string& what = "ppo.n_envs");

/// A connected world. Collectives are blocking, run on every rank in the same order, and throw
/// hyperrl::Error naming the operation when another rank has exited or stays silent past the
/// timeout.
class World {
 public:
  /// A world of one (no connection).
  World();
  /// Connects to the others: rank 0 serves the rendezvous on master_port; every rank joins the
  /// Gloo group (GLOO_SOCKET_IFNAME names the interface; default: loopback for a loopback master,
  /// else the interface of this host's name).
  explicit World(const WorldSpec& spec);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  int rank() const { return spec_.rank; }
  int size() const { return spec_.size; }
  bool single() const { return spec_.size == 1; }
  const WorldSpec& spec() const { return spec_; }

  /// In place: the element-wise sum over ranks (float32 or float64, contiguous).
  void allreduce_sum(torch::Tensor& t, const char* what);
  /// In place: rank `root`'s values on every rank.
  void broadcast(torch::Tensor& t, int root, const char* what);
  /// The sum of `x` over the ranks (float64).
  double sum(double x, const char* what);
  /// True on every rank when `flag` is true on any.
  bool any(bool flag, const char* what);
  /// Every rank's bytes, in rank order.
  std::vector<std::string> allgather(const std::string& bytes, const char* what);
  /// Every rank's `text` (the resolved configuration, say) against rank 0's: when any differs,
  /// throws hyperrl::Error on every rank, naming the first rank r that does and `diff(rank 0's,
  /// rank r's, r)` (one all-gather; a world of one agrees with itself).
  void require_agreement(
      const std::string& text, const char* what,
      const std::function<std::string(const std::string&, const std::string&, int)>& diff);
  /// Waits for every rank.
  void barrier(const char* what);
  /// Wall seconds spent in collectives so far (the transfer and any wait for a slower rank).
  double collective_seconds() const { return seconds_; }

 private:
  struct Impl;
  WorldSpec spec_;
  std::unique_ptr<Impl> impl_;
  double seconds_ = 0.0;
};

}  // namespace hyperrl::rl
