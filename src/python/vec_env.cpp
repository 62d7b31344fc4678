// hyperrl.FlightVecEnv (docs/python.md, "The environment"): the batched flight env behind the
// Gymnasium vector API's shape, owning the buffers the env writes into.
//
// Zero copy: obs, λ, reward and the done flags come back as numpy arrays that view those buffers
// (their base keeps the env alive), so the arrays a step returns are overwritten by the next step,
// as EnvPool's and the env's own C++ callers see them. A C-contiguous float32 action array is read
// in place; anything else of the right shape is converted once; a wrong shape raises ValueError
// before anything is read. Calls from several Python threads run one at a time (the env's lock,
// taken with the GIL released).
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>

#include "common.h"
#include "hyperrl/core/error.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"

namespace hyperrl::python {
namespace {

/// The Python-facing batched env: owns the FlightVecEnv and the buffers it writes into.
class PyFlightVecEnv {
 public:
  /// The most rows one env takes (about 400 MB); more are refused with the memory they would take.
  static constexpr int kMaxRows = 1 << 16;

  PyFlightVecEnv(int num_envs, const py::object& config, const py::object& overrides,
                 std::optional<int64_t> seed, const std::string& protocol, int threads,
                 std::optional<int64_t> episodes, int64_t first,
                 const std::string& nonfinite_actions)
      : cfg_(env_config_of(config, overrides)) {
    if (num_envs < 1 || num_envs > kMaxRows) {
      char need[96];
      std::snprintf(need, sizeof need,
                    " (it would take about %.1f GB, %.0f KiB per row; step "
                    "several envs instead)",
                    env::kFlightRowBytes * num_envs / 1e9, env::kFlightRowBytes / 1024);
      throw py::value_error("num_envs must be in [1, " + std::to_string(kMaxRows) + "], got " +
                            std::to_string(num_envs) + (num_envs > kMaxRows ? need : ""));
    }
    if (nonfinite_actions != "end" && nonfinite_actions != "raise")
      throw py::value_error("nonfinite_actions must be 'end' or 'raise', got '" +
                            nonfinite_actions + "'");
    raise_nonfinite_ = nonfinite_actions == "raise";
    if (threads < 1 || threads > 256)
      throw py::value_error("threads must be in [1, 256], got " + std::to_string(threads));
    if (first < 0) throw py::value_error("first must be >= 0, got " + std::to_string(first));
    if (seed && *seed < 0) throw py::value_error("seed must be >= 0, got " + std::to_string(*seed));
    const env::Protocol p = protocol_of(protocol);
    if (p == env::Protocol::kTrain) {
      if (episodes) throw py::value_error("episodes: the training stream is unbounded");
      start_ = env::EpisodeSet{p, static_cast<uint64_t>(seed.value_or(1)), first, -1};
    } else {
      // as `hyperrl eval`: the fixed sets are flown in eval mode (no 25 m termination)
      cfg_.mode = "eval";
      const int64_t count = episodes.value_or(1000);
      if (count < 1) throw py::value_error("episodes must be >= 1, got " + std::to_string(count));
      start_ = cfg_.eval_set(p, count, first);
      if (seed) start_.seed = static_cast<uint64_t>(*seed);
    }
    env::FlightEnvOptions opt;
    opt.num_envs = num_envs;
    opt.threads = threads;
    opt.episodes = start_;
    env_ = std::make_unique<env::FlightVecEnv>(cfg_, opt);
    buf_ = std::make_unique<env::StepBuffers>(*env_);
    out_ = buf_->outputs();
  }

  int num_envs() const { return env_->num_envs(); }
  const env::EnvConfig& config() const { return cfg_; }
  const env::EnvSpec& spec() const { return env_->spec(); }
  env::FlightVecEnv& env() { return *env_; }

  /// Runs f() with the GIL released and the env's mutex held: calls on one env from several
  /// Python threads run one at a time, never at once (docs/python.md, "Threads").
  template <class F>
  auto exclusive(F&& f) {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> hold(mu_);
    return f();
  }

  env::EpisodeSet episode_set() {
    return exclusive([&] { return env_->episodes(); });
  }

  /// reset(seed=k) starts the set keyed by k at its first episode; reset() starts it the first
  /// time and afterwards continues after every episode this env has started (no episode is flown
  /// twice, as Gymnasium continues its stream when no seed is given).
  void reset(std::optional<int64_t> seed) {
    if (seed && *seed < 0) throw py::value_error("seed must be >= 0, got " + std::to_string(*seed));
    exclusive([&] {
      if (seed) {
        env::EpisodeSet s = start_;
        s.seed = static_cast<uint64_t>(*seed);
        env_->set_episodes(s);
      } else if (started_) {  // the env's set (set_state may have changed it), continued
        env_->set_episodes(env_->episodes().from(env_->next_unstarted()));
      }
      env_->reset(out_);
      started_ = true;
    });
  }

  /// Starts the next episode in the rows where mask is true (Gymnasium's options["reset_mask"]).
  void reset_rows(const py::array& mask) {
    auto m = py::array_t<bool, py::array::c_style | py::array::forcecast>::ensure(mask);
    if (!m || m.ndim() != 1 || m.shape(0) != num_envs())
      throw py::value_error("reset: options['reset_mask'] must be a bool array of shape (" +
                            std::to_string(num_envs()) + ",)");
    std::vector<uint8_t> rows(static_cast<std::size_t>(num_envs()));
    for (int r = 0; r < num_envs(); ++r) rows[r] = m.at(r) ? 1 : 0;
    exclusive([&] {
      if (!started_) throw Error("reset: options['reset_mask'] needs a reset() first");
      env_->reset_rows(rows.data(), out_);
    });
  }

  /// Steps with `actions` [N, act_dim]; returns the episodes that ended in this step.
  std::vector<env::EpisodeInfo> step(const py::array& actions) {
    const int n = num_envs(), a = env_->act_dim();
    if (actions.ndim() != 2 || actions.shape(0) != n || actions.shape(1) != a) {
      std::string got = "(";
      for (py::ssize_t i = 0; i < actions.ndim(); ++i)
        got += (i ? ", " : "") + std::to_string(actions.shape(i));
      got += actions.ndim() == 1 ? ",)" : ")";
      throw py::value_error("step: actions must have shape (" + std::to_string(n) + ", " +
                            std::to_string(a) + "), got " + got);
    }
    // float32 C-contiguous: read in place; otherwise one converted copy
    auto in = py::array_t<float, py::array::c_style | py::array::forcecast>::ensure(actions);
    if (!in) throw py::value_error("step: actions must be numbers convertible to float32");
    if (raise_nonfinite_)
      for (py::ssize_t i = 0; i < static_cast<py::ssize_t>(n) * a; ++i)
        if (!std::isfinite(in.data()[i]))
          throw py::value_error("step: action [" + std::to_string(i / a) + ", " +
                                std::to_string(i % a) +
                                "] is not finite (nonfinite_actions='raise')");
    return exclusive([&] {
      if (!started_) throw Error("step: call reset() first");
      env_->step(in.data(), out_);
      return env_->take_finished();
    });
  }

  void load_state(const std::string& state) {
    exclusive([&] {
      env_->load_state(state);
      started_ = true;
    });
  }

  env::StepBuffers& buffers() { return *buf_; }

 private:
  env::EnvConfig cfg_;
  env::EpisodeSet start_;  // the set as constructed (reset(seed=k) starts it again, re-keyed)
  std::unique_ptr<env::FlightVecEnv> env_;
  std::unique_ptr<env::StepBuffers> buf_;
  env::StepOutputs out_;
  bool started_ = false;
  bool raise_nonfinite_ = false;
  std::mutex mu_;  // one call on the env at a time (the GIL is released while it runs)
};

py::dict step_info(PyFlightVecEnv& e, const py::handle& self,
                   const std::vector<env::EpisodeInfo>& ended) {
  env::StepBuffers& b = e.buffers();
  py::dict info;
  info["lam"] = view(b.lam.data(), b.rows, b.lam_dim, self);
  info["final_obs"] = view(b.final_obs.data(), b.rows, b.obs_dim, self);
  info["final_lam"] = view(b.final_lam.data(), b.rows, b.lam_dim, self);
  // the rows that ended, from the episodes taken under the env's lock (the buffers may already
  // hold another thread's step)
  py::array_t<bool> mask(b.rows);
  auto m = mask.mutable_unchecked<1>();
  for (int r = 0; r < b.rows; ++r) m(r) = false;
  for (const env::EpisodeInfo& x : ended) m(x.row) = true;
  info["_final_obs"] = mask;
  py::list eps;
  for (const env::EpisodeInfo& x : ended) eps.append(episode_dict(x));
  info["episodes"] = eps;
  return info;
}

py::list names_of(const env::ArraySpec& a) {
  py::list out;
  for (const auto& x : a.names) out.append(x);
  return out;
}

py::array_t<double> scales_of(const env::ArraySpec& a) {
  py::array_t<double> out(static_cast<py::ssize_t>(a.scale.size()));
  for (std::size_t i = 0; i < a.scale.size(); ++i) out.mutable_at(i) = a.scale[i];
  return out;
}

/// gymnasium.spaces.Box(low, high, shape, float32), or AttributeError without gymnasium.
py::object box(double low, double high, int dim) {
  py::object spaces;
  try {
    spaces = py::module_::import("gymnasium.spaces");
  } catch (const py::error_already_set&) {
    throw py::attribute_error("gymnasium is not installed; use observation_shape / action_shape");
  }
  return spaces.attr("Box")(low, high, py::make_tuple(dim),
                            py::module_::import("numpy").attr("float32"));
}

}  // namespace

void bind_flight_vec_env(py::module_& m) {
  py::class_<PyFlightVecEnv>(m, "FlightVecEnv",
                             R"(N CZ-150 aircraft on seeded paths (docs/model.md).

FlightVecEnv(num_envs, config=None, overrides=None, seed=None, protocol="train", threads=1,
             episodes=None, first=0, nonfinite_actions="end")

config: a YAML file with an env: section (None: the defaults); overrides: {"env.key": value} or
["env.key=value", ...] as --set takes them. protocol "train" runs the unbounded training stream of
`seed` (default 1); "static", "flutter", "nominal" run `episodes` (default 1000) of the fixed set
`hyperrl eval` flies (seed: env.eval_seed unless given), in eval mode. Row r runs episodes
first + r + jN; a bounded set's rows stop (zeros) once done. A non-finite action ends its row's
episode (cause "nonfinite", counted) unless nonfinite_actions="raise" (ValueError).

reset(seed=None, options=None) -> (obs, info): seed=k restarts the set keyed by k; no seed
continues after every episode started so far; options={"reset_mask": m} restarts rows m only.
step(actions) -> (obs, reward, terminated, truncated, info).
Ended rows reset in the same step: info["final_obs"][r] holds the last observation of row r where
info["_final_obs"][r]; info["episodes"] lists the episodes that ended (MPE, MaxPE, cause, failure).
The returned arrays view the env's buffers: copy them to keep them past the next step.)")
      .def(py::init<int, const py::object&, const py::object&, std::optional<int64_t>,
                    const std::string&, int, std::optional<int64_t>, int64_t, const std::string&>(),
           py::arg("num_envs"), py::arg("config") = py::none(), py::arg("overrides") = py::none(),
           py::arg("seed") = py::none(), py::arg("protocol") = "train", py::arg("threads") = 1,
           py::arg("episodes") = py::none(), py::arg("first") = 0,
           py::arg("nonfinite_actions") = "end")
      .def(
          "reset",
          [](py::object self, std::optional<int64_t> seed, const py::object& options) {
            auto& e = self.cast<PyFlightVecEnv&>();
            py::object mask = py::none();
            if (!options.is_none()) {
              const py::dict o = options.cast<py::dict>();
              for (auto kv : o)
                if (std::string(py::str(kv.first)) != "reset_mask")
                  throw py::value_error("reset: unknown option '" + std::string(py::str(kv.first)) +
                                        "' (the one option is 'reset_mask')");
              if (o.contains("reset_mask")) mask = o["reset_mask"];
            }
            if (!mask.is_none()) {
              if (seed)
                throw py::value_error("reset: a seed re-keys every row; not with reset_mask");
              e.reset_rows(mask);
            } else {
              e.reset(seed);
            }
            env::StepBuffers& b = e.buffers();
            py::dict info;
            info["lam"] = view(b.lam.data(), b.rows, b.lam_dim, self);
            return py::make_tuple(view(b.obs.data(), b.rows, b.obs_dim, self), info);
          },
          py::arg("seed") = py::none(), py::arg("options") = py::none(),
          "reset(seed=k): every row starts the set keyed by k at its first episode; reset(): the "
          "first time the set as constructed, later the episodes after every one started so far; "
          "options={'reset_mask': m}: only the rows where m is True start their next episode. "
          "Returns (obs, info).")
      .def(
          "step",
          [](py::object self, const py::array& actions) {
            auto& e = self.cast<PyFlightVecEnv&>();
            const std::vector<env::EpisodeInfo> ended = e.step(actions);
            env::StepBuffers& b = e.buffers();
            return py::make_tuple(
                view(b.obs.data(), b.rows, b.obs_dim, self), view(b.reward.data(), b.rows, 0, self),
                bool_view(b.terminated.data(), b.rows, self),
                bool_view(b.truncated.data(), b.rows, self), step_info(e, self, ended));
          },
          py::arg("actions"),
          "Advances every row by one control step (actions [N, 4], clipped to [-1, 1] by the env).")
      .def_property_readonly("num_envs", &PyFlightVecEnv::num_envs)
      .def_property_readonly("observation_shape",
                             [](PyFlightVecEnv& e) { return py::make_tuple(e.spec().obs.dim); })
      .def_property_readonly("lam_shape",
                             [](PyFlightVecEnv& e) { return py::make_tuple(e.spec().lam.dim); })
      .def_property_readonly("action_shape",
                             [](PyFlightVecEnv& e) { return py::make_tuple(e.spec().act.dim); })
      .def_property_readonly("observation_names",
                             [](PyFlightVecEnv& e) { return names_of(e.spec().obs); })
      .def_property_readonly("observation_scales",
                             [](PyFlightVecEnv& e) { return scales_of(e.spec().obs); })
      .def_property_readonly("action_names",
                             [](PyFlightVecEnv& e) { return names_of(e.spec().act); })
      .def_property_readonly("action_scales",
                             [](PyFlightVecEnv& e) { return scales_of(e.spec().act); })
      .def_property_readonly("lam_names", [](PyFlightVecEnv& e) { return names_of(e.spec().lam); })
      .def_property_readonly("observation_low", [](PyFlightVecEnv&) { return -1.0; })
      .def_property_readonly("observation_high", [](PyFlightVecEnv&) { return 1.0; })
      .def_property_readonly("action_low", [](PyFlightVecEnv&) { return -1.0; })
      .def_property_readonly("action_high", [](PyFlightVecEnv&) { return 1.0; })
      .def_property_readonly("single_observation_space",
                             [](PyFlightVecEnv& e) { return box(-1.0, 1.0, e.spec().obs.dim); })
      .def_property_readonly("single_action_space",
                             [](PyFlightVecEnv& e) { return box(-1.0, 1.0, e.spec().act.dim); })
      .def_property_readonly("dt", [](PyFlightVecEnv& e) { return e.config().dt; })
      .def_property_readonly("episode_steps",
                             [](PyFlightVecEnv& e) { return e.config().episode_steps(); })
      .def_property_readonly("episodes", &PyFlightVecEnv::episode_set,
                             "The EpisodeSet the last reset() started (before any: the one the "
                             "first reset() starts).")
      .def_property_readonly(
          "all_done",
          [](PyFlightVecEnv& e) { return e.exclusive([&] { return e.env().all_done(); }); },
          "True once every row has run all its episodes (bounded sets).")
      .def_property_readonly(
          "active",
          [](PyFlightVecEnv& e) {
            const std::vector<uint8_t> on = e.exclusive([&] {
              std::vector<uint8_t> v(static_cast<std::size_t>(e.num_envs()));
              for (int r = 0; r < e.num_envs(); ++r) v[r] = e.env().row_active(r);
              return v;
            });
            py::array_t<bool> out(e.num_envs());
            for (int r = 0; r < e.num_envs(); ++r) out.mutable_at(r) = on[r] != 0;
            return out;
          },
          "Per row: False once the row has run every episode of its set.")
      .def_property_readonly(
          "nonfinite_resets",
          [](PyFlightVecEnv& e) { return e.exclusive([&] { return e.env().nonfinite_resets(); }); })
      .def(
          "get_state",
          [](PyFlightVecEnv& e) {
            return py::bytes(e.exclusive([&] { return e.env().save_state(); }));
          },
          "Everything needed to continue bit-exactly, as bytes (for checkpoints).")
      .def(
          "set_state",
          [](PyFlightVecEnv& e, const py::bytes& b) {
            const std::string state = b;
            e.load_state(state);
          },
          py::arg("state"));
}

}  // namespace hyperrl::python
