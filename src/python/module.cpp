// The Python module `hyperrl._hyperrl` (pybind11; docs/python.md), re-exported by the package
// `hyperrl`: the batched flight environment (vec_env.cpp), the built-in autopilot, the trim
// solver, Dryden series, the fixed evaluation sets and the Table I summary. It links only the
// plain-C++ libraries (core, config, sim, env, metrics), so importing it never loads LibTorch.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common.h"
#include "hyperrl/config/config.h"
#include "hyperrl/core/error.h"
#include "hyperrl/core/version.h"
#include "hyperrl/env/autopilot.h"
#include "hyperrl/env/dryden.h"
#include "hyperrl/env/observation.h"
#include "hyperrl/eval/metrics.h"
#include "hyperrl/sim/aircraft.h"
#include "hyperrl/sim/trim.h"

namespace py = pybind11;
using namespace hyperrl;
using namespace hyperrl::python;

namespace hyperrl::python {
void bind_flight_vec_env(py::module_& m);  // vec_env.cpp
}  // namespace hyperrl::python

namespace {

std::vector<eval::EpisodeRecord> records_of(const py::iterable& episodes, const std::string& policy,
                                            const std::string& protocol) {
  protocol_of(protocol);  // a clear error for a typo
  std::vector<eval::EpisodeRecord> out;
  for (auto h : episodes) out.push_back(eval::record_of(episode_of(h), policy, protocol));
  return out;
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

  bind_flight_vec_env(m);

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
