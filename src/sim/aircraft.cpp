// AircraftParams <-> YAML (sections as in cz150_surrogate.yaml) and the derived constants
// (Γ terms: Beard & McLain eq. 3.13, as docs/model.md §1).
#include "hyperrl/sim/aircraft.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <vector>

#include "model_impl.h"

namespace hyperrl::sim {
namespace {

/// A section whose fields live flat in AircraftParams: visit() forwards to a lambda.
template <class F>
struct Flat {
  F f;
  void visit(config::Visitor& v) { f(v); }
};
template <class F>
Flat<F> flat(F f) {
  return Flat<F>{f};
}

}  // namespace

void AircraftParams::visit(config::Visitor& v) {
  using config::non_negative;
  using config::positive;
  using config::range;
  auto meta = flat([&](config::Visitor& s) {
    s.field("name", name, config::non_empty());
    s.field("version", version);
    s.field("structure", structure);
    s.field("status", status);
  });
  v.section("meta", meta);
  auto env = flat([&](config::Visitor& s) {
    s.field("rho", rho, positive());
    s.field("g", g, positive());
  });
  v.section("environment", env);
  auto mp = flat([&](config::Visitor& s) {
    s.field("mass", mass, positive());
    s.field("Jxx", Jxx, positive());
    s.field("Jyy", Jyy, positive());
    s.field("Jzz", Jzz, positive());
    s.field("Jxz", Jxz);
    if (s.reading() && Jxx > 0 && Jzz > 0 && Jxx * Jzz - Jxz * Jxz <= 0)
      s.fail("Jxz", "inertia not positive definite: Jxx*Jzz - Jxz^2 must be > 0");
  });
  v.section("mass_properties", mp);
  auto geo = flat([&](config::Visitor& s) {
    s.field("S", S, positive());
    s.field("b", b, positive());
    s.field("c", c, positive());
  });
  v.section("geometry", geo);
  auto lon = flat([&](config::Visitor& s) {
    s.field("CL_0", CL_0);
    s.field("CL_alpha", CL_alpha);
    s.field("CL_q", CL_q);
    s.field("CL_dE", CL_dE);
    s.field("M_blend", M_blend, positive());
    s.field("alpha0", alpha0, positive());
    s.field("CD_p", CD_p, non_negative());
    s.field("e_oswald", e_oswald, config::open_closed(0.0, 1.0));
    s.field("CD_q", CD_q);
    s.field("CD_dE", CD_dE);
    s.field("CD_beta2", CD_beta2, non_negative());
    s.field("CD_dR2", CD_dR2, non_negative());
    s.field("Cm_0", Cm_0);
    s.field("Cm_alpha", Cm_alpha);
    s.field("Cm_q", Cm_q);
    s.field("Cm_dE", Cm_dE);
    s.field("Cm_dA_diff", Cm_dA_diff);
    s.field("Cm_dR2", Cm_dR2);
  });
  v.section("aero_longitudinal", lon);
  auto lat = flat([&](config::Visitor& s) {
    s.field("CY_0", CY_0);
    s.field("CY_beta", CY_beta);
    s.field("CY_p", CY_p);
    s.field("CY_r", CY_r);
    s.field("CY_dA", CY_dA);
    s.field("CY_dR", CY_dR);
    s.field("Cl_0", Cl_0);
    s.field("Cl_beta", Cl_beta);
    s.field("Cl_p", Cl_p);
    s.field("Cl_r", Cl_r);
    s.field("Cl_dA", Cl_dA);
    s.field("Cl_dR", Cl_dR);
    s.field("Cn_0", Cn_0);
    s.field("Cn_beta", Cn_beta);
    s.field("Cn_p", Cn_p);
    s.field("Cn_r", Cn_r);
    s.field("Cn_dA", Cn_dA);
    s.field("Cn_dR", Cn_dR);
  });
  v.section("aero_lateral", lat);
  auto prop = flat([&](config::Visitor& s) {
    s.field("D_prop", D_prop, positive());
    s.field("C_T0", C_T0);
    s.field("C_T1", C_T1);
    s.field("C_T2", C_T2);
    s.field("C_Q0", C_Q0);
    s.field("C_Q1", C_Q1);
    s.field("C_Q2", C_Q2);
    s.field("spin", spin, range(-1.0, 1.0));
    s.field("eps_T", eps_T, range(-0.5, 0.5));
    s.field("x_p", x_p);
    s.field("brake_CDA", brake_CDA, non_negative());
    s.field("n_valid_min", n_valid_min, non_negative());
  });
  v.section("propulsion", prop);
  auto act = flat([&](config::Visitor& s) {
    s.field("tau_surface", tau_surface, positive());
    s.field("tau_n", tau_n, positive());
    s.field("dE_max", dE_max, positive());
    s.field("dA_max", dA_max, positive());
    s.field("dR_max", dR_max, positive());
    s.field("n_min", n_min, non_negative());
    s.field("n_max", n_max, positive());
    if (s.reading() && n_max <= n_min) s.fail("n_max", "must be greater than n_min");
  });
  v.section("actuators", act);
  auto trim = flat([&](config::Visitor& s) {
    s.field("V_nom", V_nom, positive());
    s.field("kappa_set", kappa_set, config::non_empty());
    s.field("gamma_set", gamma_set, config::non_empty());
  });
  v.section("trim_reference", trim);
  auto pb = flat([&](config::Visitor& s) {
    s.field("dCX_max", dCX_max, non_negative());
    s.field("dCY_max", dCY_max, non_negative());
    s.field("dCZ_max", dCZ_max, non_negative());
    s.field("dCl_max", dCl_max, non_negative());
    s.field("dCm_max", dCm_max, non_negative());
    s.field("dCn_max", dCn_max, non_negative());
    s.field("dCX_rate", dCX_rate, non_negative());
    s.field("dCY_rate", dCY_rate, non_negative());
    s.field("dCZ_rate", dCZ_rate, non_negative());
    s.field("dCl_rate", dCl_rate, non_negative());
    s.field("dCm_rate", dCm_rate, non_negative());
    s.field("dCn_rate", dCn_rate, non_negative());
  });
  v.section("perturbation_bounds", pb);
}

Aircraft::Aircraft(const AircraftParams& params) : p(params) {
  // derived values in the reference's order of operations (Appendix A, derived())
  const double Jx = p.Jxx, Jy = p.Jyy, Jz = p.Jzz, Jxz = p.Jxz;
  AR = p.b * p.b / p.S;
  G = Jx * Jz - Jxz * Jxz;
  G1 = (Jxz * (Jx - Jy + Jz)) / G;
  G2 = (Jz * (Jz - Jy) + Jxz * Jxz) / G;
  G3 = Jz / G;
  G4 = Jxz / G;
  G5 = (Jz - Jx) / Jy;
  G6 = Jxz / Jy;
  G7 = ((Jx - Jy) * Jx + Jxz * Jxz) / G;
  G8 = Jx / G;
  inv_Jyy = 1.0 / Jy;
  cos_eps_T = std::cos(p.eps_T);
  sin_eps_T = std::sin(p.eps_T);
  thrust_floor = p.brake_CDA > 0.0;
  blend_e12 = std::exp(2.0 * p.M_blend * p.alpha0);
}

double Aircraft::actuator_max(int a) const {
  switch (a) {
    case 0:
      return p.dE_max;
    case 1:
    case 2:
      return p.dA_max;
    case 3:
      return p.dR_max;
    default:
      return p.n_max;
  }
}

StallPoint stall_point(const Aircraft& ac) {
  StallPoint best;
  best.CL_max = -HUGE_VAL;
  for (int k = 0; k <= 80000; ++k) {
    const double a = 1e-5 * k;
    double sigma;
    const double cl =
        detail::blended_lift<detail::ScalarMath>(ac, a, std::sin(a), std::cos(a), sigma);
    if (cl > best.CL_max) best.CL_max = cl, best.alpha = a;
  }
  best.V_stall = std::sqrt(2.0 * ac.p.mass * ac.p.g / (ac.p.rho * ac.p.S * best.CL_max));
  return best;
}

double elevator_trimming(const Aircraft& ac, double alpha) {
  return -(ac.p.Cm_0 + ac.p.Cm_alpha * alpha) / ac.p.Cm_dE;
}

std::string find_aircraft_file(const std::string& path) {
  namespace fs = std::filesystem;
  const fs::path p(path);
  std::error_code ec;
  if (p.is_absolute() || fs::exists(p, ec)) return path;
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("HYPERRL_DATA_DIR"); env && *env) roots.emplace_back(env);
#ifdef HYPERRL_SOURCE_DATA_DIR
  roots.emplace_back(HYPERRL_SOURCE_DATA_DIR);
#endif
#ifdef HYPERRL_INSTALL_DATA_DIR
  roots.emplace_back(HYPERRL_INSTALL_DATA_DIR);
#endif
  for (const fs::path& root : roots)
    if (fs::exists(root / p, ec)) return (root / p).string();
  return path;  // not found anywhere: load_file reports it under the name given
}

Aircraft load_aircraft(const std::string& path, const std::vector<std::string>& overrides) {
  return Aircraft(
      config::load_file<AircraftParams>(find_aircraft_file(path), overrides, /*strict=*/true));
}

}  // namespace hyperrl::sim
