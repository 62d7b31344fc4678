// The Python module `hyperrl` (pybind11; docs/python.md): the batched flight environment with the
// Gymnasium vector API shape, the trim solver, Dryden series, the fixed evaluation sets and the
// Table I summary. It links only the plain-C++ libraries (core, config, sim, env, metrics), so
// importing it never loads LibTorch.
//
// Zero copy: the env writes into buffers this object owns; obs, λ, reward and the done flags come
// back as numpy arrays that view those buffers (their base keeps the env alive), so the arrays a
// step returns are overwritten by the next step, as EnvPool's and the env's own C++ callers see
// them. A C-contiguous float32 action array is read in place; anything else of the right shape is
// converted once; a wrong shape raises ValueError before anything is read.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/version.h"
#include "hyperrl/env/autopilot.h"
#include "hyperrl/env/dryden.h"
#include "hyperrl/env/env_config.h"
#include "hyperrl/env/episode_runner.h"
#include "hyperrl/env/flight_env.h"
#include "hyperrl/env/task_spec.h"
#include "hyperrl/eval/metrics.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/trim.h"

namespace py = pybind11;
using namespace hyperrl;

namespace {

/// "key=value" with the key under env: ("noise.enabled" and "env.noise.enabled" name the same
/// key; an unknown one is then the config's error, never silently ignored).
std::string under_env(const std::string& assignment) {
  return assignment.rfind("env.", 0) == 0 ? assignment : "env." + assignment;
}

/// --set style overrides from a dict {"env.noise.enabled": False} or a list ["key=value", ...].
/// Python's True/False become YAML's true/false.
std::vector<std::string> overrides_of(const py::object& o) {
  std::vector<std::string> out;
  if (o.is_none()) return out;
  if (py::isinstance<py::dict>(o)) {
    for (auto item : o.cast<py::dict>()) {
      const std::string key = py::str(item.first);
      const py::handle v = item.second;
      std::string value;
      if (py::isinstance<py::bool_>(v))
        value = v.cast<bool>() ? "true" : "false";
      else if (py::isinstance<py::list>(v) || py::isinstance<py::tuple>(v)) {
        value = "[";
        for (auto x : v) value += (value.size() > 1 ? ", " : "") + std::string(py::str(x));
        value += "]";
      } else
        value = py::str(v);
      out.push_back(under_env(key + "=" + value));
    }
    return out;
  }
  for (auto x : o) out.push_back(under_env(py::str(x)));
  return out;
}

/// The env config of a file (None: the defaults) with overrides; the keys are the `env:` section's
/// ("env.reward.stall_margin_weight"), exactly as `--set` takes them.
env::EnvConfig env_config_of(const py::object& config, const py::object& overrides) {
  const std::string path = config.is_none() ? "" : std::string(py::str(config));
  return env::load_env_config(path, overrides_of(overrides), env::EnvSection::kRequired);
}

py::dict episode_dict(const env::EpisodeInfo& e) {
  py::dict d;
  d["row"] = e.row;
  d["index"] = e.index;
  d["return"] = e.ep_return;
  d["length"] = e.length;
  d["mpe"] = e.mpe;
  d["maxpe"] = e.maxpe;
  d["cause"] = e.cause;
  d["scenario"] = e.scenario;
  d["actuator"] = e.actuator;
  d["lam_bar"] = e.lam_bar;
  d["departed"] = e.departed != 0;
#define HYPERRL_X(name) d[#name] = e.name;
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
  return d;
}

/// The inverse of episode_dict for the fields Table I and the per-episode CSV use.
env::EpisodeInfo episode_of(const py::handle& h) {
  const py::dict d = py::reinterpret_borrow<py::dict>(h);
  const auto num = [&](const char* k, double fallback) {
    return d.contains(k) ? d[k].cast<double>() : fallback;
  };
  env::EpisodeInfo e;
  if (!d.contains("index") || !d.contains("mpe") || !d.contains("maxpe"))
    throw py::value_error(
        "an episode needs at least 'index', 'mpe' and 'maxpe' (as step() reports)");
  e.index = d["index"].cast<int64_t>();
  e.mpe = d["mpe"].cast<double>();
  e.maxpe = d["maxpe"].cast<double>();
  e.length = d.contains("length") ? d["length"].cast<int64_t>() : 0;
  e.cause = d.contains("cause") ? d["cause"].cast<std::string>() : "time_limit";
  e.actuator = d.contains("actuator") ? d["actuator"].cast<std::string>() : "none";
  e.scenario = d.contains("scenario") ? d["scenario"].cast<std::string>() : "";
  e.lam_bar = num("lam_bar", 0.0);
  e.departed = d.contains("departed") && d["departed"].cast<bool>() ? 1 : 0;
#define HYPERRL_X(name) e.name = num(#name, NAN);
  HYPERRL_EPISODE_DIAGNOSTICS(HYPERRL_X)
#undef HYPERRL_X
  return e;
}

/// env::parse_protocol with ValueError (a bad name is the caller's value, not a runtime fault).
env::Protocol protocol_of(const std::string& name) {
  try {
    return env::parse_protocol(name);
  } catch (const Error& e) {
    throw py::value_error(e.what());
  }
}

std::vector<eval::EpisodeRecord> records_of(const py::iterable& episodes, const std::string& policy,
                                            const std::string& protocol) {
  protocol_of(protocol);  // a clear error for a typo
  std::vector<eval::EpisodeRecord> out;
  for (auto h : episodes) out.push_back(eval::record_of(episode_of(h), policy, protocol));
  return out;
}

/// A numpy view of `n` rows of `dim` entries at `data`, kept alive by `base`.
template <typename T>
py::array view(T* data, py::ssize_t n, py::ssize_t dim, const py::handle& base) {
  if (dim == 0) return py::array_t<T>({n}, {static_cast<py::ssize_t>(sizeof(T))}, data, base);
  return py::array_t<T>(
      {n, dim}, {static_cast<py::ssize_t>(sizeof(T)) * dim, static_cast<py::ssize_t>(sizeof(T))},
      data, base);
}
/// The same for uint8 0/1 flags, as numpy bool.
py::array bool_view(uint8_t* data, py::ssize_t n, const py::handle& base) {
  return py::array(py::dtype("bool"), {n}, {static_cast<py::ssize_t>(1)}, data, base);
}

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
      char need[64];
      std::snprintf(need, sizeof need, "%.1f GB", env::kFlightRowBytes * num_envs / 1e9);
      throw py::value_error("num_envs must be in [1, " + std::to_string(kMaxRows) + "], got " +
                            std::to_string(num_envs) +
                            (num_envs > kMaxRows ? " (it would take about " + std::string(need) +
                                                       ", 6 KiB per row; step several envs instead)"
                                                 : std::string()));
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
      set_ = env::EpisodeSet{p, static_cast<uint64_t>(seed.value_or(1)), first, -1};
    } else {
      // as `hyperrl eval`: the fixed sets are flown in eval mode (no 25 m termination)
      cfg_.mode = "eval";
      const int64_t count = episodes.value_or(1000);
      if (count < 1) throw py::value_error("episodes must be >= 1, got " + std::to_string(count));
      set_ = cfg_.eval_set(p, count, first);
      if (seed) set_.seed = static_cast<uint64_t>(*seed);
    }
    env::FlightEnvOptions opt;
    opt.num_envs = num_envs;
    opt.threads = threads;
    opt.episodes = set_;
    start_ = set_;
    env_ = std::make_unique<env::FlightVecEnv>(cfg_, opt);
    buf_ = std::make_unique<env::StepBuffers>(*env_);
    out_ = buf_->outputs();
    spec_ = env::flight_task_spec(cfg_, env_->aircraft());
  }

  int num_envs() const { return env_->num_envs(); }
  const env::EnvConfig& config() const { return cfg_; }
  const env::EpisodeSet& episode_set() const { return set_; }
  const env::TaskSpec& spec() const { return spec_; }
  env::FlightVecEnv& env() { return *env_; }

  /// Runs f() with the GIL released and the env's mutex held: calls on one env from several
  /// Python threads run one at a time, never at once (docs/python.md, "Threads").
  template <class F>
  auto exclusive(F&& f) {
    py::gil_scoped_release nogil;
    std::lock_guard<std::mutex> hold(mu_);
    return f();
  }

  /// reset(seed=k) starts the set keyed by k at its first episode; reset() starts it the first
  /// time and afterwards continues after every episode this env has started (no episode is flown
  /// twice, as Gymnasium continues its stream when no seed is given).
  void reset(std::optional<int64_t> seed) {
    if (seed && *seed < 0) throw py::value_error("seed must be >= 0, got " + std::to_string(*seed));
    exclusive([&] {
      if (seed) {
        set_ = start_;
        set_.seed = static_cast<uint64_t>(*seed);
      } else if (started_) {
        set_ = env_->episodes();  // as the env has it (set_state may have changed it)
        const int64_t next = env_->next_unstarted();
        if (set_.bounded()) set_.count = std::max<int64_t>(0, set_.first + set_.count - next);
        set_.first = next;
      }
      env_->set_episodes(set_);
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
      set_ = env_->episodes();
      started_ = true;
    });
  }

  env::StepBuffers& buffers() { return *buf_; }

 private:
  env::EnvConfig cfg_;
  env::EpisodeSet set_;    // the set the next reset() starts (continued past what was started)
  env::EpisodeSet start_;  // the set as constructed (reset(seed=k) starts it again, re-keyed)
  std::unique_ptr<env::FlightVecEnv> env_;
  std::unique_ptr<env::StepBuffers> buf_;
  env::StepOutputs out_;
  env::TaskSpec spec_;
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

py::list names_of(const std::vector<env::TaskEntry>& v) {
  py::list out;
  for (const auto& x : v) out.append(x.name);
  return out;
}

py::array_t<double> scales_of(const std::vector<env::TaskEntry>& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  for (std::size_t i = 0; i < v.size(); ++i) out.mutable_at(i) = v[i].scale;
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

sim::TrimMode trim_mode_of(const std::string& s) {
  if (s == "" || s == "nominal" || s == "none") return sim::TrimMode::kNominal;
  if (s == "right_aileron") return sim::TrimMode::kStuckRightAileron;
  if (s == "left_aileron") return sim::TrimMode::kStuckLeftAileron;
  if (s == "rudder") return sim::TrimMode::kStuckRudder;
  throw py::value_error("trim: unknown actuator '" + s +
                        "' (one of none, right_aileron, left_aileron, rudder)");
}

}  // namespace

PYBIND11_MODULE(_hyperrl, m) {
  m.doc() =
      "hyperrl: the batched CZ-150 path-following environment, trim solver and Dryden turbulence "
      "of the hyperrl framework (no LibTorch). See docs/python.md.";
  m.attr("__version__") = HYPERRL_VERSION;

  // errors: hyperrl.Error (RuntimeError) and hyperrl.ConfigError (ValueError), same text as the CLI
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  static py::exception<config::ConfigError> config_error(m, "ConfigError", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const config::ConfigError& e) {
      config_error(e.what());
    } catch (const Error& e) {
      error(e.what());
    }
  });

  py::class_<env::EpisodeSet>(m, "EpisodeSet",
                              "Episodes [first, first + count) of the set {protocol, seed} "
                              "(count -1: the unbounded training stream)")
      .def_property_readonly("protocol",
                             [](const env::EpisodeSet& s) { return env::to_string(s.protocol); })
      .def_readonly("seed", &env::EpisodeSet::seed)
      .def_readonly("first", &env::EpisodeSet::first)
      .def_readonly("count", &env::EpisodeSet::count)
      .def("__repr__", [](const env::EpisodeSet& s) { return "EpisodeSet(" + s.describe() + ")"; });

  m.def(
      "eval_set",
      [](const std::string& protocol, int64_t episodes, int64_t first, const py::object& config,
         const py::object& overrides) {
        const env::EnvConfig cfg = env_config_of(config, overrides);
        const env::Protocol p = protocol_of(protocol);
        if (p == env::Protocol::kTrain)
          throw py::value_error("eval_set: the training stream is not an evaluation set");
        if (episodes < 1 || first < 0)
          throw py::value_error("eval_set: episodes must be >= 1 and first >= 0");
        return cfg.eval_set(p, episodes, first);
      },
      py::arg("protocol"), py::arg("episodes") = 1000, py::arg("first") = 0,
      py::arg("config") = py::none(), py::arg("overrides") = py::none(),
      "The fixed evaluation set that `hyperrl eval --protocol P --episodes N` flies (keyed by "
      "env.eval_seed).");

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
                             [](PyFlightVecEnv& e) { return py::make_tuple(e.spec().obs_dim()); })
      .def_property_readonly("lam_shape",
                             [](PyFlightVecEnv& e) { return py::make_tuple(e.spec().lam_dim()); })
      .def_property_readonly("action_shape",
                             [](PyFlightVecEnv& e) { return py::make_tuple(e.spec().act_dim()); })
      .def_property_readonly("observation_names",
                             [](PyFlightVecEnv& e) { return names_of(e.spec().obs); })
      .def_property_readonly("observation_scales",
                             [](PyFlightVecEnv& e) { return scales_of(e.spec().obs); })
      .def_property_readonly("action_names",
                             [](PyFlightVecEnv& e) { return names_of(e.spec().act); })
      .def_property_readonly("action_scales",
                             [](PyFlightVecEnv& e) { return scales_of(e.spec().act); })
      .def_property_readonly("lam_names", [](PyFlightVecEnv& e) { return e.spec().lam; })
      .def_property_readonly("observation_low", [](PyFlightVecEnv&) { return -1.0; })
      .def_property_readonly("observation_high", [](PyFlightVecEnv&) { return 1.0; })
      .def_property_readonly("action_low", [](PyFlightVecEnv&) { return -1.0; })
      .def_property_readonly("action_high", [](PyFlightVecEnv&) { return 1.0; })
      .def_property_readonly("single_observation_space",
                             [](PyFlightVecEnv& e) { return box(-1.0, 1.0, e.spec().obs_dim()); })
      .def_property_readonly("single_action_space",
                             [](PyFlightVecEnv& e) { return box(-1.0, 1.0, e.spec().act_dim()); })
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

  py::class_<env::Autopilot>(m, "Autopilot",
                             "The built-in classical autopilot (docs/autopilot.md), for the "
                             "observations and λ of a FlightVecEnv: call start(mask) after reset "
                             "(all rows) and after each step (terminated | truncated), then "
                             "act(obs, lam) for the actions.")
      .def(py::init([](bool failure_aware, const py::object& config, const py::object& overrides) {
             const env::EnvConfig cfg = env_config_of(config, overrides);
             return std::make_unique<env::Autopilot>(cfg, env::load_aircraft(cfg), failure_aware);
           }),
           py::arg("failure_aware") = false, py::arg("config") = py::none(),
           py::arg("overrides") = py::none())
      .def(
          "start",
          [](env::Autopilot& a,
             const py::array_t<bool, py::array::c_style | py::array::forcecast>& first) {
            if (first.ndim() != 1) throw py::value_error("start: a 1-D mask of rows");
            std::vector<uint8_t> m(static_cast<std::size_t>(first.shape(0)));
            for (py::ssize_t i = 0; i < first.shape(0); ++i)
              m[static_cast<std::size_t>(i)] = first.at(i) ? 1 : 0;
            a.start(m.data(), static_cast<int>(m.size()));
          },
          py::arg("first"), "Rows that start an episode (their integrators reset).")
      .def(
          "act",
          [](env::Autopilot& a,
             const py::array_t<float, py::array::c_style | py::array::forcecast>& obs,
             const py::array_t<float, py::array::c_style | py::array::forcecast>& lam) {
            if (obs.ndim() != 2 || obs.shape(1) != env::kObsDim || lam.ndim() != 2 ||
                lam.shape(1) != env::kLamDim || lam.shape(0) != obs.shape(0))
              throw py::value_error("act: obs [n, 34] and lam [n, 6]");
            const int n = static_cast<int>(obs.shape(0));
            py::array_t<float> act({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(4)});
            a.act(obs.data(), lam.data(), n, act.mutable_data());
            return act;
          },
          py::arg("obs"), py::arg("lam"), "Actions [n, 4] (the policies' action space).")
      .def_property_readonly("gains", [](const env::Autopilot& a) {
        const env::AutopilotGains& g = a.gains();
        py::dict d;
        d["kp_phi"] = g.kp_phi;
        d["kd_phi"] = g.kd_phi;
        d["kp_theta"] = g.kp_theta;
        d["kd_theta"] = g.kd_theta;
        d["kp_h"] = g.kp_h;
        d["ki_h"] = g.ki_h;
        d["kp_V"] = g.kp_V;
        d["ki_V"] = g.ki_V;
        d["k_beta"] = g.k_beta;
        d["k_r"] = g.k_r;
        d["ki_beta"] = g.ki_beta;
        return d;
      });

  m.def(
      "summarise",
      [](const py::iterable& episodes, const std::string& policy, const std::string& protocol) {
        py::list rows;
        for (const auto& [key, s] : eval::summarise(records_of(episodes, policy, protocol))) {
          py::dict r;
          r["policy"] = std::get<0>(key);
          r["protocol"] = std::get<1>(key);
          r["actuator"] = std::get<2>(key);
          r["episodes"] = s.episodes;
          r["mpe_mean"] = s.mpe_mean;
          r["maxpe_mean"] = s.maxpe_mean;
          r["maxpe_worst"] = s.maxpe_worst;
          r["maxpe_sd"] = s.maxpe_sd;
          r["divergences"] = s.divergences;
          r["departures"] = s.departures;
          r["ground"] = s.ground;
          rows.append(r);
        }
        return rows;
      },
      py::arg("episodes"), py::arg("policy") = "policy", py::arg("protocol") = "static",
      "Table I cells (mean MPE, mean/worst/SD MaxPE, divergences, departures, ground contacts) "
      "per actuator of the episodes step() reported, as `hyperrl eval` computes them.");
  m.def(
      "episodes_csv",
      [](const py::iterable& episodes, const std::string& policy, const std::string& protocol) {
        return eval::episodes_csv(records_of(episodes, policy, protocol));
      },
      py::arg("episodes"), py::arg("policy") = "policy", py::arg("protocol") = "static",
      "The per-episode CSV of `hyperrl eval` (episodes.csv) for these episodes.");

  m.def(
      "trim",
      [](double airspeed, double kappa, double gamma, const std::string& stuck, double lam,
         const std::string& aircraft, const py::object& overrides) {
        const sim::Aircraft ac = sim::load_aircraft(aircraft, overrides_of(overrides));
        sim::TrimRequest r;
        r.airspeed = airspeed;
        r.kappa = kappa;
        r.gamma = gamma;
        r.mode = trim_mode_of(stuck);
        r.stuck_lambda = lam;
        using B = sim::TrimBounds;  // a bad request is the caller's ValueError, not a solver error
        if (!(airspeed >= B::airspeed_min && airspeed <= B::airspeed_max) ||
            !(std::abs(kappa) <= B::kappa_max) || !(std::abs(gamma) <= B::gamma_max) ||
            !(std::abs(lam) <= 1.0))
          throw py::value_error("trim: airspeed in [" + std::to_string(B::airspeed_min) + ", " +
                                std::to_string(B::airspeed_max) +
                                "] m/s, |kappa| <= " + std::to_string(B::kappa_max) +
                                " 1/m, |gamma| <= " + std::to_string(B::gamma_max) +
                                " rad, |lam| <= 1");
        const sim::TrimResult t = sim::solve_trim(ac, r);
        py::dict d;
        d["airspeed"] = airspeed;
        d["kappa"] = kappa;
        d["gamma"] = gamma;
        d["stuck"] = sim::to_string(r.mode);
        d["alpha"] = t.alpha;
        d["beta"] = t.beta;
        d["phi"] = t.phi;
        d["theta"] = t.theta;
        d["state"] = std::vector<double>(t.x.begin(), t.x.end());
        d["command"] = std::vector<double>(t.cmd.begin(), t.cmd.end());
        d["thrust"] = t.thrust;
        d["chi_minus_psi"] = t.chi_minus_psi;
        d["specific_force"] = std::vector<double>(t.specific_force.begin(), t.specific_force.end());
        d["residual"] = t.residual;
        return d;
      },
      py::arg("airspeed") = 21.0, py::arg("kappa") = 0.0, py::arg("gamma") = 0.0,
      py::arg("stuck") = "none", py::arg("lam") = 0.0,
      py::arg("aircraft") = "configs/aircraft/cz150_surrogate.yaml",
      py::arg("overrides") = py::none(),
      "Solves the trim (V, kappa, gamma[, stuck actuator at lam]) as `hyperrl trim` does; command "
      "= [dE rad, dA rad, dR rad, n rev/s], state = the 17-state of docs/model.md §1.");

  m.def(
      "dryden",
      [](double seconds, int64_t seed, const py::object& config, const py::object& overrides) {
        const env::EnvConfig cfg = env_config_of(config, overrides);
        if (!(seconds >= cfg.dt && seconds <= 86400.0))
          throw py::value_error("dryden: seconds must be in [dt, 86400]");
        if (seed < 0) throw py::value_error("dryden: seed must be >= 0");
        const auto steps = static_cast<int64_t>(seconds / cfg.dt);
        const env::DrydenSeries s = env::dryden_series(cfg, static_cast<uint64_t>(seed), steps);
        py::array_t<double> gust({s.samples(), static_cast<int64_t>(3)});
        std::copy(s.gust.begin(), s.gust.end(), gust.mutable_data());
        py::array_t<double> t(s.samples());
        for (int64_t k = 0; k < s.samples(); ++k) t.mutable_at(k) = static_cast<double>(k) * cfg.dt;
        py::dict d;
        d["t"] = t;
        d["gust"] = gust;
        d["sigma_u"] = s.filter.scales.sigma_u;
        d["sigma_v"] = s.filter.scales.sigma_v;
        d["sigma_w"] = s.filter.scales.sigma_w;
        d["L_u"] = s.filter.scales.L_u;
        d["L_v"] = s.filter.scales.L_v;
        d["L_w"] = s.filter.scales.L_w;
        d["V"] = s.filter.V;
        d["dt"] = cfg.dt;
        return d;
      },
      py::arg("seconds") = 600.0, py::arg("seed") = 1, py::arg("config") = py::none(),
      py::arg("overrides") = py::none(),
      "A Dryden gust series (body axes u, v, w, m/s) as `hyperrl turbulence` writes it.");
}
