// Episode trace CSV: the columns of trace_header(), one line per step.
#include "hyperrl/env/trace.h"

#include <algorithm>
#include <cstdio>

#include "hyperrl/env/task_spec.h"

namespace hyperrl::env {

const std::string& trace_header() {
  static const std::string h = [] {
    // Command, reference and λ columns carry the task spec's action and λ names.
    std::string s = "step,t_s,tau_s,pn,pe,pd,u,v,w,phi,theta,psi,p,q,r,dE,dAl,dAr,dR,n,";
    for (const std::string& a : action_names()) s += "cmd_" + a + ",";
    for (const std::string& a : action_names()) s += "ref_" + a + ",";
    s += "pn_ref,pe_ref,pd_ref,chi,chi_ref,psi_ref,phi_ref,theta_ref,kappa,gamma,airspeed,alpha,"
         "beta,path_error,";
    for (const std::string& l : lam_names()) s += "lam_" + l + ",";
    return s + "gust_u,gust_v,gust_w,wind_n,wind_e,wind_d,dCX,dCY,dCZ,dCl,dCm,dCn,reward\n";
  }();
  return h;
}

std::string trace_row(const RowSnapshot& s) {
  std::string line = std::to_string(s.step);
  char b[64];
  auto put = [&](double v) {
    std::snprintf(b, sizeof b, ",%.10g", v);
    line += b;
  };
  put(s.time_s);
  put(s.tau_s);
  for (double v : s.x) put(v);
  for (double v : s.cmd) put(v);
  for (double v : s.cmd_ref) put(v);
  for (double v : s.p_ref) put(v);
  for (double v : {s.chi, s.chi_ref, s.psi_ref, s.phi_ref, s.theta_ref, s.kappa, s.gamma,
                   s.airspeed, s.alpha, s.beta, s.path_error})
    put(v);
  for (double v : s.lam) put(v);
  for (double v : s.gust_body) put(v);
  for (double v : s.wind_steady) put(v);
  for (double v : s.delta_C) put(v);
  put(s.reward);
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
