// Episode trace CSV: one table of columns (name, value of the row's snapshot), one line per step.
#include "hyperrl/env/trace.h"

#include <algorithm>
#include <cstdio>
#include <functional>
#include <tuple>
#include <vector>

#include "hyperrl/env/task_spec.h"

namespace hyperrl::env {

namespace {

// The trace's columns after `step`, declared once (the header and every line read this list): a
// name and the snapshot's value. Commands, references and λ carry the task spec's names.
struct TraceColumn {
  std::string name;
  std::function<double(const RowSnapshot&)> value;
};

const std::vector<TraceColumn>& trace_columns() {
  static const std::vector<TraceColumn> c = [] {
    std::vector<TraceColumn> v;
    const auto add = [&](std::string name, std::function<double(const RowSnapshot&)> f) {
      v.push_back({std::move(name), std::move(f)});
    };
    add("t_s", [](const RowSnapshot& s) { return s.time_s; });
    add("tau_s", [](const RowSnapshot& s) { return s.tau_s; });
    const char* state[] = {"pn", "pe", "pd", "u",  "v",   "w",   "phi", "theta", "psi",
                           "p",  "q",  "r",  "dE", "dAl", "dAr", "dR",  "n"};
    constexpr int kStates = static_cast<int>(std::tuple_size<sim::StateVector>::value);
    static_assert(sizeof state / sizeof *state == kStates, "one name per state entry");
    for (int j = 0; j < kStates; ++j) add(state[j], [j](const RowSnapshot& s) { return s.x[j]; });
    for (int j = 0; j < kActDim; ++j)
      add("cmd_" + action_names()[j], [j](const RowSnapshot& s) { return s.cmd[j]; });
    for (int j = 0; j < kActDim; ++j)
      add("ref_" + action_names()[j], [j](const RowSnapshot& s) { return s.cmd_ref[j]; });
    const char* p_ref[] = {"pn_ref", "pe_ref", "pd_ref"};
    for (int j = 0; j < 3; ++j) add(p_ref[j], [j](const RowSnapshot& s) { return s.p_ref[j]; });
    add("chi", [](const RowSnapshot& s) { return s.chi; });
    add("chi_ref", [](const RowSnapshot& s) { return s.chi_ref; });
    add("psi_ref", [](const RowSnapshot& s) { return s.psi_ref; });
    add("phi_ref", [](const RowSnapshot& s) { return s.phi_ref; });
    add("theta_ref", [](const RowSnapshot& s) { return s.theta_ref; });
    add("kappa", [](const RowSnapshot& s) { return s.kappa; });
    add("gamma", [](const RowSnapshot& s) { return s.gamma; });
    add("airspeed", [](const RowSnapshot& s) { return s.airspeed; });
    add("alpha", [](const RowSnapshot& s) { return s.alpha; });
    add("beta", [](const RowSnapshot& s) { return s.beta; });
    add("path_error", [](const RowSnapshot& s) { return s.path_error; });
    for (int j = 0; j < kLamDim; ++j)
      add("lam_" + lam_names()[j], [j](const RowSnapshot& s) { return s.lam[j]; });
    for (int j = 0; j < 3; ++j)
      add(std::string("gust_") + "uvw"[j], [j](const RowSnapshot& s) { return s.gust_body[j]; });
    for (int j = 0; j < 3; ++j)
      add(std::string("wind_") + "ned"[j], [j](const RowSnapshot& s) { return s.wind_steady[j]; });
    const char* dc[] = {"dCX", "dCY", "dCZ", "dCl", "dCm", "dCn"};
    for (int j = 0; j < 6; ++j) add(dc[j], [j](const RowSnapshot& s) { return s.delta_C[j]; });
    add("reward", [](const RowSnapshot& s) { return s.reward; });
    return v;
  }();
  return c;
}

}  // namespace

const std::string& trace_header() {
  static const std::string h = [] {
    std::string s = "step";
    for (const TraceColumn& c : trace_columns()) s += "," + c.name;
    return s + "\n";
  }();
  return h;
}

std::string trace_row(const RowSnapshot& s) {
  std::string line = std::to_string(s.step);
  char b[64];
  for (const TraceColumn& c : trace_columns()) {
    std::snprintf(b, sizeof b, ",%.10g", c.value(s));
    line += b;
  }
  line += '\n';
  return line;
}

StepObserver trace_writer(FlightVecEnv& env, std::ostream& out) {
  return [&env, &out](int64_t step, const std::vector<EpisodeInfo>& ended) {
    if (step == 0) {
      out << trace_header() << trace_row(env.snapshot(0));
      env.set_capture_final(true);
      return;
    }
    const bool row0_ended =
        std::any_of(ended.begin(), ended.end(), [](const EpisodeInfo& e) { return e.row == 0; });
    out << trace_row(row0_ended ? env.final_snapshot(0) : env.snapshot(0));
  };
}

}  // namespace hyperrl::env
