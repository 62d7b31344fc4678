// FlightVecEnv: the batched path-following task (docs/model.md §4–§8) as stages over named data.
// The constant task model (flight/model.h) is built once; the per-row data (flight/data.h) are SoA
// arrays padded to kLanes. Each worker runs the stages of flight/stages.h in order on its own
// kLanes-aligned slice, in chunks that stay in cache.
#include "hyperrl/env/flight_env.h"

#include <algorithm>
#include <chrono>

#include "flight/stages.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/task_spec.h"

namespace hyperrl::env {
namespace {

constexpr std::size_t L = sim::BatchSim::kLanes;
constexpr std::size_t kChunk = 256;  // rows per pass through the pipeline (cache-resident)

std::size_t checked_rows(const FlightEnvOptions& op) {
  if (op.num_envs < 1) throw Error("FlightVecEnv: num_envs must be >= 1");
  return static_cast<std::size_t>(op.num_envs);
}

}  // namespace

struct FlightVecEnv::Impl {
  EnvSpec spec;
  sim::BatchSim sim;
  flight::FlightModel model;
  flight::FlightData data;
  std::unique_ptr<ThreadPool> own_pool;
  ThreadPool* pool = nullptr;
  std::vector<EpisodeInfo> finished;
  bool profiling = false;
  StepProfile prof;
  double prof_acc[6] = {0, 0, 0, 0, 0, 0};  // act, sim, disturb, reference, obs, finish

  Impl(const EnvConfig& c, const sim::Aircraft& a, const FlightEnvOptions& op)
      : spec(env_spec(flight_task_spec(c, a))),
        sim(a, checked_rows(op), sim::BatchOptions{c.dt, c.delay.enabled, true}),
        model(c, a, checked_rows(op), sim.padded_rows(), op.primitives),
        data(sim.padded_rows()) {
    if (op.pool) {
      pool = op.pool;
    } else {
      own_pool = std::make_unique<ThreadPool>(std::max(1, op.threads));
      pool = own_pool.get();
    }
    data.set = op.episodes;
    data.pending.assign(model.N, EpisodeInfo{});
    data.has_pending.assign(model.N, 0);
    finished.reserve(2 * model.N);
    // padding rows fly a benign straight trim forever
    for (std::size_t i = model.N; i < model.P; ++i) flight::park_row(model, data, sim, i);
  }

  /// Row i starts its next episode (nothing pending) and writes its first outputs.
  void start_row(std::size_t i, const StepOutputs& out) {
    data.has_pending[i] = 0;
    flight::reset_row(model, data, sim, i);
    flight::write_row(model, data, i, out);
    if (out.reward) out.reward[i] = 0.0f;
    if (out.terminated) out.terminated[i] = 0;
    if (out.truncated) out.truncated[i] = 0;
  }

  /// The step of one worker slice [b, e), in chunks.
  void step_slice(std::size_t b, std::size_t e, const float* actions, const StepOutputs& out,
                  bool prof) {
    using clock = std::chrono::steady_clock;
    double t[6] = {0, 0, 0, 0, 0, 0};
    for (std::size_t cb = b; cb < e; cb += kChunk) {
      const std::size_t ce = std::min(e, cb + kChunk);
      auto t0 = prof ? clock::now() : clock::time_point{};
      auto lap = [&](int phase) {
        if (!prof) return;
        const auto now = clock::now();
        t[phase] += std::chrono::duration<double>(now - t0).count();
        t0 = now;
      };
      flight::actuate(model, data, sim, actions, cb, ce);
      lap(0);
      flight::wind_ned(model, data, sim, cb, ce);
      lap(2);
      sim.step_slice(cb, ce);
      lap(1);
      flight::advance_disturbances(model, data, sim, cb, ce);
      lap(2);
      flight::advance_reference(model, data, sim, cb, ce);
      flight::sample_reference(model, data, cb, ce);
      lap(3);
      flight::reward(model, data, sim, cb, ce);
      flight::observe(model, data, sim, cb, ce);
      lap(4);
      flight::finish(model, data, sim, cb, ce, out);
      lap(5);
    }
    if (prof)
      for (int j = 0; j < 6; ++j) prof_acc[j] += t[j];
  }

  void collect() {
    for (std::size_t i = 0; i < model.N; ++i)
      if (data.has_pending[i]) {
        finished.push_back(data.pending[i]);
        data.has_pending[i] = 0;
      }
  }
};

FlightVecEnv::FlightVecEnv(const EnvConfig& cfg, const sim::Aircraft& aircraft,
                           const FlightEnvOptions& opt)
    : impl_(std::make_unique<Impl>(cfg, aircraft, opt)) {}

FlightVecEnv::FlightVecEnv(const EnvConfig& cfg, const FlightEnvOptions& opt)
    : FlightVecEnv(cfg, load_aircraft(cfg), opt) {}

FlightVecEnv::~FlightVecEnv() = default;

int FlightVecEnv::num_envs() const { return static_cast<int>(impl_->model.N); }
const EnvSpec& FlightVecEnv::spec() const { return impl_->spec; }

void FlightVecEnv::reset(const StepOutputs& out) {
  Impl& m = *impl_;
  for (std::size_t i = 0; i < m.model.N; ++i) m.data.meta[i] = flight::RowMeta{};
  m.finished.clear();
  m.pool->parallel_for(
      m.model.P,
      [&](int, std::size_t b, std::size_t e) {
        for (std::size_t i = b; i < std::min(e, m.model.N); ++i) m.start_row(i, out);
      },
      L);
}

void FlightVecEnv::reset_rows(const uint8_t* mask, const StepOutputs& out) {
  for (std::size_t i = 0; i < impl_->model.N; ++i)
    if (mask[i]) impl_->start_row(i, out);
}

int64_t FlightVecEnv::next_unstarted() const {
  const Impl& m = *impl_;
  int64_t next = m.data.set.first;
  for (std::size_t i = 0; i < m.model.N; ++i) {
    const flight::RowMeta& r = m.data.meta[i];
    if (r.started > 0) next = std::max(next, r.index + 1);
  }
  return next;
}

void FlightVecEnv::step(const float* actions, const StepOutputs& out) {
  Impl& m = *impl_;
  const bool prof = m.profiling;
  const auto t0 = std::chrono::steady_clock::now();
  m.pool->parallel_for(
      m.model.P,
      [&](int w, std::size_t b, std::size_t e) {
        m.step_slice(b, e, actions, out, prof && w == 0);
      },
      L);
  m.collect();
  if (prof) {
    m.prof.total += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    ++m.prof.steps;
  }
}

std::vector<EpisodeInfo> FlightVecEnv::take_finished() {
  std::vector<EpisodeInfo> out;
  out.swap(impl_->finished);
  impl_->finished.reserve(2 * impl_->model.N);
  return out;
}

std::string FlightVecEnv::save_state() const {
  return flight::save_state(impl_->model, impl_->data, impl_->sim);
}

void FlightVecEnv::load_state(const std::string& blob) {
  flight::load_state(impl_->model, impl_->data, impl_->sim, blob);
  impl_->finished.clear();
}

void FlightVecEnv::set_episodes(const EpisodeSet& set) { impl_->data.set = set; }
const EpisodeSet& FlightVecEnv::episodes() const { return impl_->data.set; }

bool FlightVecEnv::row_active(int row) const { return impl_->data.meta[row].active != 0; }

bool FlightVecEnv::all_done() const {
  for (std::size_t i = 0; i < impl_->model.N; ++i)
    if (impl_->data.meta[i].active) return false;
  return true;
}

RowSnapshot FlightVecEnv::snapshot(int row) const {
  return flight::snapshot(impl_->model, impl_->data, impl_->sim, static_cast<std::size_t>(row));
}

void FlightVecEnv::set_capture_final(bool on) {
  impl_->data.final_snaps.assign(on ? impl_->model.N : 0, RowSnapshot{});
}
const RowSnapshot& FlightVecEnv::final_snapshot(int row) const {
  if (impl_->data.final_snaps.empty())
    throw Error("final_snapshot: call set_capture_final(true) first");
  return impl_->data.final_snaps[static_cast<std::size_t>(row)];
}

const ScenarioSpec& FlightVecEnv::scenario(int row) const { return impl_->data.meta[row].spec; }
const Path& FlightVecEnv::path(int row) const { return impl_->data.paths[row]; }
int64_t FlightVecEnv::episode_index(int row) const { return impl_->data.meta[row].index; }

int64_t FlightVecEnv::nonfinite_resets() const {
  int64_t n = 0;
  for (std::size_t i = 0; i < impl_->model.N; ++i) n += impl_->data.meta[i].nonfinite;
  return n;
}

const EnvConfig& FlightVecEnv::config() const { return impl_->model.cfg; }
const sim::Aircraft& FlightVecEnv::aircraft() const { return impl_->model.ac; }
const std::shared_ptr<const PrimitiveTable>& FlightVecEnv::primitives() const {
  return impl_->model.prims;
}
const sim::BatchSim& FlightVecEnv::batch() const { return impl_->sim; }

void FlightVecEnv::set_profiling(bool on) {
  impl_->profiling = on;
  impl_->prof = StepProfile{};
  for (double& a : impl_->prof_acc) a = 0.0;
}

StepProfile FlightVecEnv::profile() const {
  StepProfile p = impl_->prof;
  const double* a = impl_->prof_acc;
  p.act = a[0];
  p.sim = a[1];
  p.disturb = a[2];
  p.reference = a[3];
  p.obs = a[4];
  p.finish = a[5];
  return p;
}

}  // namespace hyperrl::env
