// The world of a data-parallel run: where this process sits (torchrun, SLURM, flags) and the c10d
// Gloo collectives, wrapped so that a lost rank is a hyperrl::Error naming the operation.
#include "hyperrl/rl/world.h"

#include <torch/torch.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <thread>

#include "hyperrl/core/error.h"

#ifdef HYPERRL_WITH_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#endif

namespace hyperrl::rl {

namespace {

const char* env_of(const std::function<const char*(const char*)>& getenv, const char* name) {
  const char* v = getenv ? getenv(name) : std::getenv(name);
  return (v != nullptr && *v != '\0') ? v : nullptr;
}

int64_t parse_int(const char* name, const char* v, int64_t lo, int64_t hi) {
  char* end = nullptr;
  errno = 0;
  const long long x = std::strtoll(v, &end, 10);
  if (errno != 0 || end == v || *end != '\0' || x < lo || x > hi)
    throw Error(std::string("distributed: ") + name + "='" + v + "' is not an integer in [" +
                std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return x;
}

double parse_seconds(const char* name, const char* v) {
  char* end = nullptr;
  const double x = std::strtod(v, &end);
  if (end == v || *end != '\0' || !(x > 0) || x > 86400)
    throw Error(std::string("distributed: ") + name + "='" + v +
                "' is not a number of seconds in (0, 86400]");
  return x;
}

std::string first_line(const std::string& s) { return s.substr(0, s.find('\n')); }

}  // namespace

std::string WorldSpec::describe() const {
  if (size == 1) return "a single process";
  return "rank " + std::to_string(rank) + " of " + std::to_string(size) + " (" + source +
         "; master " + master_addr + ":" + std::to_string(master_port) + ")";
}

std::string first_slurm_host(const std::string& nodelist) {
  // the first entry: up to the first comma outside brackets
  std::size_t end = 0;
  int depth = 0;
  for (; end < nodelist.size(); ++end) {
    const char c = nodelist[end];
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (c == ',' && depth == 0) break;
  }
  const std::string entry = nodelist.substr(0, end);
  const std::size_t open = entry.find('[');
  if (open == std::string::npos) return entry;
  const std::size_t close = entry.find(']', open);
  if (close == std::string::npos)
    throw Error("distributed: malformed SLURM node list '" + nodelist + "'");
  // the first number of the first range, its zero padding kept ("[07-09,12]" -> "07")
  const std::string ranges = entry.substr(open + 1, close - open - 1);
  const std::size_t stop = ranges.find_first_of("-,");
  return entry.substr(0, open) + ranges.substr(0, stop) + entry.substr(close + 1);
}

WorldSpec world_from_environment(const std::function<const char*(const char*)>& getenv) {
  WorldSpec s;
  const auto var = [&](const char* name) { return env_of(getenv, name); };
  constexpr int64_t kMaxRanks = 1 << 20;
  if (var("RANK") != nullptr || var("WORLD_SIZE") != nullptr) {
    if (var("RANK") == nullptr || var("WORLD_SIZE") == nullptr)
      throw Error("distributed: RANK and WORLD_SIZE must be set together (torchrun's variables)");
    s.source = "torchrun variables";
    s.size = static_cast<int>(parse_int("WORLD_SIZE", var("WORLD_SIZE"), 1, kMaxRanks));
    s.rank = static_cast<int>(parse_int("RANK", var("RANK"), 0, s.size - 1));
    if (const char* v = var("LOCAL_RANK"))
      s.local_rank = static_cast<int>(parse_int("LOCAL_RANK", v, 0, kMaxRanks));
    if (const char* v = var("MASTER_ADDR")) s.master_addr = v;
    if (const char* v = var("MASTER_PORT"))
      s.master_port = static_cast<int>(parse_int("MASTER_PORT", v, 1, 65535));
  } else if (var("SLURM_STEP_ID") != nullptr && var("SLURM_PROCID") != nullptr) {
    // inside an srun step; a batch script's own shell (no step) is one process
    s.source = "SLURM";
    const char* n = var("SLURM_STEP_NUM_TASKS") ? var("SLURM_STEP_NUM_TASKS") : var("SLURM_NTASKS");
    if (n == nullptr)
      throw Error(
          "distributed: SLURM_PROCID is set but neither SLURM_STEP_NUM_TASKS nor SLURM_NTASKS");
    s.size = static_cast<int>(parse_int("SLURM_STEP_NUM_TASKS", n, 1, kMaxRanks));
    s.rank = static_cast<int>(parse_int("SLURM_PROCID", var("SLURM_PROCID"), 0, s.size - 1));
    if (const char* v = var("SLURM_LOCALID"))
      s.local_rank = static_cast<int>(parse_int("SLURM_LOCALID", v, 0, kMaxRanks));
    if (const char* v = var("MASTER_ADDR")) {
      s.master_addr = v;
    } else {
      const char* list = var("SLURM_STEP_NODELIST");
      if (list == nullptr) list = var("SLURM_JOB_NODELIST");
      if (list == nullptr) list = var("SLURM_NODELIST");
      if (list == nullptr && s.size > 1)
        throw Error(
            "distributed: SLURM gives no node list (SLURM_JOB_NODELIST) and MASTER_ADDR is not "
            "set");
      if (list != nullptr) s.master_addr = first_slurm_host(list);
    }
    if (const char* v = var("MASTER_PORT")) {
      s.master_port = static_cast<int>(parse_int("MASTER_PORT", v, 1, 65535));
    } else if (const char* id = var("SLURM_JOB_ID")) {
      // one port per job, so that two jobs sharing a node do not meet
      s.master_port = 29500 + static_cast<int>(parse_int("SLURM_JOB_ID", id, 0, INT64_MAX) % 10000);
    }
  }
  if (const char* v = var("HYPERRL_DIST_TIMEOUT"))
    s.timeout_s = parse_seconds("HYPERRL_DIST_TIMEOUT", v);
  return s;
}

RowShare row_share(int64_t total, int rank, int size, const std::string& what) {
  if (size < 1 || rank < 0 || rank >= size)
    throw Error("distributed: rank " + std::to_string(rank) + " is not in a world of " +
                std::to_string(size));
  if (total % size != 0)
    throw Error(what + " = " + std::to_string(total) + " does not split evenly over " +
                std::to_string(size) + " ranks: make it a multiple of the world size");
  RowShare r;
  r.total = total;
  r.rows = total / size;
  r.base = rank * r.rows;
  return r;
}

#ifdef HYPERRL_WITH_GLOO

namespace {

std::string seconds(const WorldSpec& s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g s", s.timeout_s);
  return buf;
}

std::vector<uint8_t> bytes_of(const std::string& s) { return {s.begin(), s.end()}; }

/// The world assembles within one timeout from the first rank's start: every rank reports at the
/// store; rank 0 waits for all of them and posts the verdict, which the others wait for. A rank
/// that never came is named on every rank that did ("rank 1 of 2 did not join within 5 s").
void roll_call(c10d::Store& store, const WorldSpec& spec) {
  using clock = std::chrono::steady_clock;
  const auto deadline = clock::now() + std::chrono::duration_cast<clock::duration>(
                                           std::chrono::duration<double>(spec.timeout_s));
  const std::string verdict_key = "hyperrl/world";
  try {
    store.set("hyperrl/joined/" + std::to_string(spec.rank), bytes_of("1"));
    std::string verdict;
    if (spec.rank == 0) {
      std::vector<int> missing;
      for (;;) {
        missing.clear();
        for (int r = 1; r < spec.size; ++r)
          if (!store.check({"hyperrl/joined/" + std::to_string(r)})) missing.push_back(r);
        if (missing.empty() || clock::now() >= deadline) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
      }
      for (std::size_t k = 0; k < missing.size(); ++k)
        verdict += (k ? ", " : "") + std::to_string(missing[k]);
      store.set(verdict_key, bytes_of(verdict.empty() ? "ok" : verdict));
      // the store lives in this process: give the others time to read the verdict
      if (!verdict.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    } else {
      const auto left =
          std::chrono::duration_cast<std::chrono::milliseconds>(deadline - clock::now());
      store.wait({verdict_key}, std::max(left, std::chrono::milliseconds(1)));
      const std::vector<uint8_t> v = store.get(verdict_key);
      verdict.assign(v.begin(), v.end());
      if (verdict == "ok") verdict.clear();
    }
    if (!verdict.empty())
      throw Error("distributed: " + spec.describe() + ": rank" +
                  (verdict.find(',') != std::string::npos ? "s " : " ") + verdict + " of " +
                  std::to_string(spec.size) + " did not join within " + seconds(spec) +
                  " (started? the same MASTER_ADDR and MASTER_PORT?)");
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error("distributed: " + spec.describe() + ": rank 0 gave no roll call within " +
                seconds(spec) + " (did it exit? see its log): " + first_line(e.what()));
  }
}

}  // namespace

struct World::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> pg;
};

#else

struct World::Impl {};

#endif

World::World() = default;
World::~World() = default;

World::World(const WorldSpec& spec) : spec_(spec) {
  if (spec.size < 1 || spec.rank < 0 || spec.rank >= spec.size)
    throw Error("distributed: rank " + std::to_string(spec.rank) + " is not in a world of " +
                std::to_string(spec.size));
  if (spec.size == 1) return;
#ifdef HYPERRL_WITH_GLOO
  impl_ = std::make_unique<Impl>();
  const auto timeout = std::chrono::milliseconds(static_cast<int64_t>(spec.timeout_s * 1000.0));
  try {
    c10d::TCPStoreOptions so;
    so.port = static_cast<uint16_t>(spec.master_port);
    so.isServer = spec.rank == 0;
    so.numWorkers = static_cast<std::size_t>(spec.size);
    so.waitWorkers = false;  // the roll call below names who is missing
    so.timeout = timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(spec.master_addr, so);
  } catch (const std::exception& e) {
    throw Error("distributed: " + spec.describe() + ": the rendezvous at " + spec.master_addr +
                ":" + std::to_string(spec.master_port) + " failed within " + seconds(spec) + " (" +
                (spec.rank == 0 ? "is the port in use? set MASTER_PORT" : "is rank 0 running?") +
                "): " + first_line(e.what()));
  }
  roll_call(*impl_->store, spec);
  try {
    auto opts = c10d::ProcessGroupGloo::Options::create(timeout);
    const char* ifname = std::getenv("GLOO_SOCKET_IFNAME");
    const bool loopback = spec.master_addr == "localhost" || spec.master_addr.rfind("127.", 0) == 0;
    if (ifname != nullptr && *ifname != '\0')
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(ifname));
    else if (loopback)
      opts->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      opts->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    opts->threads = 1;  // collectives are issued one at a time
    impl_->pg =
        c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, spec.rank, spec.size, opts);
  } catch (const std::exception& e) {
    throw Error("distributed: " + spec.describe() +
                ": joining the Gloo group failed: " + first_line(e.what()));
  }
#else
  throw Error(
      "distributed: this hyperrl was built without Gloo (libgloo-dev missing at configure time); "
      "a world of " +
      std::to_string(spec.size) + " ranks needs it: run tools/install_deps.sh and rebuild");
#endif
}

namespace {
// Adds the wall time of its scope to a counter.
struct Timed {
  double& total;
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  ~Timed() {
    total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
};
[[noreturn]] void lost(const WorldSpec& s, const char* what, const std::exception& e) {
  throw Error("distributed: " + s.describe() + ": " + what +
              " failed: another rank exited or did not answer within " +
              std::to_string(static_cast<int64_t>(s.timeout_s)) +
              " s (see that rank's log): " + first_line(e.what()));
}
}  // namespace

void World::allreduce_sum(torch::Tensor& t, const char* what) {
  if (single()) return;
#ifdef HYPERRL_WITH_GLOO
  Timed timed{seconds_};
  try {
    std::vector<at::Tensor> v{t};
    impl_->pg->allreduce(v)->wait();
  } catch (const std::exception& e) {
    lost(spec_, what, e);
  }
#else
  (void)t;
  (void)what;
#endif
}

void World::broadcast(torch::Tensor& t, int root, const char* what) {
  if (single()) return;
#ifdef HYPERRL_WITH_GLOO
  Timed timed{seconds_};
  try {
    std::vector<at::Tensor> v{t};
    c10d::BroadcastOptions o;
    o.rootRank = root;
    impl_->pg->broadcast(v, o)->wait();
  } catch (const std::exception& e) {
    lost(spec_, what, e);
  }
#else
  (void)t;
  (void)root;
  (void)what;
#endif
}

double World::sum(double x, const char* what) {
  if (single()) return x;
  torch::Tensor t = torch::tensor({x}, torch::kFloat64);
  allreduce_sum(t, what);
  return t.item<double>();
}

bool World::any(bool flag, const char* what) {
  if (single()) return flag;
  torch::Tensor t = torch::tensor({flag ? 1.0 : 0.0}, torch::kFloat64);
  allreduce_sum(t, what);
  return t.item<double>() > 0.0;
}

std::vector<std::string> World::allgather(const std::string& bytes, const char* what) {
  if (single()) return {bytes};
  torch::Tensor sizes = torch::zeros({size()}, torch::kFloat64);
  sizes[rank()] = static_cast<double>(bytes.size());
  allreduce_sum(sizes, what);
  std::vector<int64_t> n(static_cast<std::size_t>(size()));
  for (int r = 0; r < size(); ++r) n[r] = static_cast<int64_t>(sizes[r].item<double>());
  const int64_t max = std::max<int64_t>(1, *std::max_element(n.begin(), n.end()));
  torch::Tensor mine = torch::zeros({max}, torch::kUInt8);
  if (!bytes.empty()) std::memcpy(mine.data_ptr<uint8_t>(), bytes.data(), bytes.size());
  std::vector<std::string> out(static_cast<std::size_t>(size()));
#ifdef HYPERRL_WITH_GLOO
  Timed timed{seconds_};
  try {
    std::vector<std::vector<at::Tensor>> outputs(1);
    for (int r = 0; r < size(); ++r) outputs[0].push_back(torch::empty({max}, torch::kUInt8));
    std::vector<at::Tensor> inputs{mine};
    impl_->pg->allgather(outputs, inputs)->wait();
    for (int r = 0; r < size(); ++r)
      out[r].assign(reinterpret_cast<const char*>(outputs[0][r].data_ptr<uint8_t>()),
                    static_cast<std::size_t>(n[r]));
  } catch (const std::exception& e) {
    lost(spec_, what, e);
  }
#endif
  return out;
}

void World::require_agreement(
    const std::string& text, const char* what,
    const std::function<std::string(const std::string&, const std::string&, int)>& diff) {
  if (single()) return;
  const std::vector<std::string> all = allgather(text, what);
  for (int r = 1; r < size(); ++r)
    if (all[r] != all[0])
      throw Error("distributed: " + spec_.describe() + ": rank " + std::to_string(r) + "'s " +
                  what + " differs from rank 0's: " + diff(all[0], all[r], r) +
                  " (every rank must run the same one; nothing was trained)");
}

void World::barrier(const char* what) {
  if (single()) return;
#ifdef HYPERRL_WITH_GLOO
  Timed timed{seconds_};
  try {
    impl_->pg->barrier()->wait();
  } catch (const std::exception& e) {
    lost(spec_, what, e);
  }
#else
  (void)what;
#endif
}

}  // namespace hyperrl::rl
