// Pendulum-v1 of Gymnasium (classic_control/pendulum.py), batched. Angle th is 0 upright, positive
// counter-clockwise; torque u in [-2, 2] N m; dt = 0.05 s; m = l = 1; |thdot| <= 8 rad/s.
#include "hyperrl/env/pendulum.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"

namespace hyperrl::env {

namespace {
constexpr double kPi = 3.141592653589793;
constexpr double kMaxSpeed = 8.0;   // rad/s
constexpr double kMaxTorque = 2.0;  // N m
constexpr double kDt = 0.05;        // s
constexpr double kM = 1.0, kL = 1.0;

// gym's angle_normalize: ((x + π) mod 2π) − π with numpy's floored modulo.
double angle_normalize(double x) {
  const double b = 2.0 * kPi;
  double r = std::fmod(x + kPi, b);
  if (r != 0.0) {
    if (r < 0.0) r += b;
  } else {
    r = 0.0;
  }
  return r - kPi;
}
}  // namespace

void PendulumConfig::visit(config::Visitor& v) {
  v.field("max_steps", max_steps, config::range(1, 1 << 20));
  v.field("g", g, config::positive());
}

float pendulum_step(double g, float action, double* th, double* thdot) {
  // u = np.clip(u, -2, 2)[0] on the float32 action; then promoted to double in the arithmetic.
  const float umax = static_cast<float>(kMaxTorque);
  const double u = static_cast<double>(std::min(std::max(action, -umax), umax));
  const double an = angle_normalize(*th);
  const double costs = an * an + 0.1 * (*thdot * *thdot) + 0.001 * (u * u);
  double newthdot =
      *thdot + (3.0 * g / (2.0 * kL) * std::sin(*th) + 3.0 / (kM * kL * kL) * u) * kDt;
  newthdot = std::min(std::max(newthdot, -kMaxSpeed), kMaxSpeed);
  *th = *th + newthdot * kDt;
  *thdot = newthdot;
  return static_cast<float>(-costs);
}

const EnvSpec& pendulum_spec() {
  static const EnvSpec s = [] {
    EnvSpec e;
    e.task = "pendulum";
    e.obs = {3,
             "float32",
             {"cos_th", "sin_th", "thdot"},
             {-1.0, -1.0, -kMaxSpeed},
             {1.0, 1.0, kMaxSpeed},
             {1.0, 1.0, 1.0}};
    e.act = {1, "float32", {"torque"}, {-kMaxTorque}, {kMaxTorque}, {1.0}};
    return e;
  }();
  return s;
}

void pendulum_observe(double th, double thdot, float* obs) {
  obs[0] = static_cast<float>(std::cos(th));
  obs[1] = static_cast<float>(std::sin(th));
  obs[2] = static_cast<float>(thdot);
}

PendulumVecEnv::PendulumVecEnv(int num_envs, uint64_t seed, PendulumConfig cfg)
    : n_(num_envs), set_{Protocol::kTrain, seed, 0, -1}, cfg_(cfg) {
  if (num_envs < 1) throw Error("pendulum: num_envs must be >= 1, got " + std::to_string(num_envs));
  th_.assign(n_, 0.0);
  thdot_.assign(n_, 0.0);
  t_.assign(n_, 0);
  ep_return_.assign(n_, 0.0);
  episode_.assign(n_, 0);
  started_.assign(n_, 0);
  active_.assign(n_, 1);
}

void PendulumVecEnv::start_episode(int row) {
  const int64_t index = set_.episode_of(row, started_[row], n_);
  if (set_.past_end(index)) {
    active_[row] = 0;
    return;
  }
  ++started_[row];
  // gym: state = uniform(low=[-π, -1], high=[π, 1]).
  episode_[row] = index;
  Rng rng(set_.seed, static_cast<uint64_t>(index));
  th_[row] = rng.uniform(-kPi, kPi);
  thdot_[row] = rng.uniform(-1.0, 1.0);
  t_[row] = 0;
  ep_return_[row] = 0.0;
}

void PendulumVecEnv::write_obs(int row, float* obs) const {
  if (!obs) return;
  if (active_[row])
    pendulum_observe(th_[row], thdot_[row], obs + 3 * row);
  else
    std::fill(obs + 3 * row, obs + 3 * row + 3, 0.0f);
}

void PendulumVecEnv::reset(const StepOutputs& out) {
  finished_.clear();
  std::fill(started_.begin(), started_.end(), 0);
  std::fill(active_.begin(), active_.end(), 1);
  for (int i = 0; i < n_; ++i) {
    start_episode(i);
    write_obs(i, out.obs);
  }
}

bool PendulumVecEnv::all_done() const {
  return std::none_of(active_.begin(), active_.end(), [](uint8_t a) { return a != 0; });
}

void PendulumVecEnv::step(const float* actions, const StepOutputs& out) {
  for (int i = 0; i < n_; ++i) {
    if (!active_[i]) {
      if (out.reward) out.reward[i] = 0.0f;
      if (out.terminated) out.terminated[i] = 0;
      if (out.truncated) out.truncated[i] = 0;
      write_obs(i, out.obs);
      continue;
    }
    // Advance one step; the time limit truncates (never terminates: Pendulum has no terminal
    // state).
    const float r = pendulum_step(cfg_.g, actions[i], &th_[i], &thdot_[i]);
    ep_return_[i] += r;
    ++t_[i];
    const bool trunc = t_[i] >= cfg_.max_steps;
    if (out.reward) out.reward[i] = r;
    if (out.terminated) out.terminated[i] = 0;
    if (out.truncated) out.truncated[i] = trunc ? 1 : 0;
    if (trunc) {
      // Report the episode, hand out its last observation, then auto-reset the row.
      if (out.final_obs) pendulum_observe(th_[i], thdot_[i], out.final_obs + 3 * i);
      EpisodeInfo info;
      info.row = i;
      info.index = episode_[i];
      info.ep_return = ep_return_[i];
      info.length = t_[i];
      info.mpe = info.maxpe = std::numeric_limits<double>::quiet_NaN();  // no path
      info.cause = "time_limit";
      info.scenario = "nominal";
      info.actuator = "none";
      finished_.push_back(info);
      start_episode(i);
    }
    write_obs(i, out.obs);
  }
}

std::vector<EpisodeInfo> PendulumVecEnv::take_finished() {
  std::vector<EpisodeInfo> r;
  r.swap(finished_);
  return r;
}

namespace {
template <class T>
void put(std::string& s, const T* p, size_t n) {
  s.append(reinterpret_cast<const char*>(p), sizeof(T) * n);
}
template <class T>
void get(const std::string& s, size_t& pos, T* p, size_t n) {
  const size_t bytes = sizeof(T) * n;
  if (pos + bytes > s.size()) throw CheckpointError("pendulum: env state blob is truncated");
  std::memcpy(p, s.data() + pos, bytes);
  pos += bytes;
}
constexpr uint64_t kStateMagic = 0x50454e44554c0002ULL;  // "PENDUL" v2
}  // namespace

std::string PendulumVecEnv::save_state() const {
  // Unreported episodes are not carried: the trainer drains take_finished() every step.
  std::string s;
  const uint64_t magic = kStateMagic;
  const int64_t n = n_;
  put(s, &magic, 1);
  put(s, &n, 1);
  const int64_t set[4] = {static_cast<int64_t>(set_.protocol), static_cast<int64_t>(set_.seed),
                          set_.first, set_.count};
  put(s, set, 4);
  put(s, th_.data(), n_);
  put(s, thdot_.data(), n_);
  put(s, t_.data(), n_);
  put(s, ep_return_.data(), n_);
  put(s, episode_.data(), n_);
  put(s, started_.data(), n_);
  put(s, active_.data(), n_);
  return s;
}

void PendulumVecEnv::load_state(const std::string& blob) {
  size_t pos = 0;
  uint64_t magic = 0;
  int64_t n = 0;
  get(blob, pos, &magic, 1);
  if (magic != kStateMagic) throw CheckpointError("pendulum: env state blob has the wrong format");
  get(blob, pos, &n, 1);
  if (n != n_)
    throw CheckpointError("pendulum: env state holds " + std::to_string(n) +
                          " envs, this env has " + std::to_string(n_));
  int64_t set[4];
  get(blob, pos, set, 4);
  // the share of a larger batch (row_base, world_rows) is this env's, not the state's
  set_ = EpisodeSet{static_cast<Protocol>(set[0]), static_cast<uint64_t>(set[1]), set[2], set[3]}
             .shard(set_.row_base, set_.world_rows);
  get(blob, pos, th_.data(), n_);
  get(blob, pos, thdot_.data(), n_);
  get(blob, pos, t_.data(), n_);
  get(blob, pos, ep_return_.data(), n_);
  get(blob, pos, episode_.data(), n_);
  get(blob, pos, started_.data(), n_);
  get(blob, pos, active_.data(), n_);
  finished_.clear();
}

}  // namespace hyperrl::env
