// Aircraft parameters (a const model, MuJoCo's mjModel in spirit) for the Beard & McLain fixed-wing
// structure with propeller speed as throttle state and split ailerons. Equations and parameter
// meanings: docs/model.md §1; files: configs/aircraft/*.yaml.
// Conventions: SI units, angles in rad, propeller speed in rev/s, body axes x fwd / y right / z
// down.
#pragma once

#include <string>
#include <vector>

#include "hyperrl/config/config.h"

namespace hyperrl::sim {

/// Every parameter of one airframe, exactly as in its YAML file (keys = field names, grouped in
/// the file's sections). All numeric fields are required when loaded with load_aircraft().
struct AircraftParams {
  // meta
  std::string name;       // airframe name
  int version = 0;        // parameter-set version
  std::string structure;  // model structure tag (documentation only)
  std::string status;     // e.g. "surrogate_not_identified" (documentation only)

  // environment
  double rho = 0;  // air density, kg/m^3
  double g = 0;    // gravity, m/s^2

  // mass_properties (B&M sign: J = [[Jxx,0,-Jxz],[0,Jyy,0],[-Jxz,0,Jzz]])
  double mass = 0;  // kg
  double Jxx = 0;   // kg m^2
  double Jyy = 0;   // kg m^2
  double Jzz = 0;   // kg m^2
  double Jxz = 0;   // kg m^2

  // geometry
  double S = 0;  // wing area, m^2
  double b = 0;  // span, m
  double c = 0;  // mean chord, m

  // aero_longitudinal (stability-axis lift/drag, body-axis pitch moment; per rad / per hat rate)
  double CL_0 = 0, CL_alpha = 0, CL_q = 0, CL_dE = 0;
  double M_blend = 0;   // sigmoid stall-blend rate, -
  double alpha0 = 0;    // stall-blend centre, rad
  double CD_p = 0;      // parasitic drag, -
  double e_oswald = 0;  // Oswald efficiency, -
  double CD_q = 0, CD_dE = 0;
  double CD_beta2 = 0;  // sideslip drag, per rad²: ΔC_D = CD_beta2 β²
  double CD_dR2 = 0;    // rudder-deflection drag, per rad²: ΔC_D = CD_dR2 δR²
  double Cm_0 = 0, Cm_alpha = 0, Cm_q = 0, Cm_dE = 0;
  double Cm_dA_diff = 0;  // pitch per (dA_r - dA_l), 1/rad (paper: -0.02)
  double Cm_dR2 = 0;      // rudder-deflection pitch, per rad²: ΔC_m = Cm_dR2 δR²

  // aero_lateral (body axes; "Cl" = rolling moment; dA means dA_eff = (dA_l + dA_r)/2)
  double CY_0 = 0, CY_beta = 0, CY_p = 0, CY_r = 0, CY_dA = 0, CY_dR = 0;
  double Cl_0 = 0, Cl_beta = 0, Cl_p = 0, Cl_r = 0, Cl_dA = 0, Cl_dR = 0;
  double Cn_0 = 0, Cn_beta = 0, Cn_p = 0, Cn_r = 0, Cn_dA = 0, Cn_dR = 0;

  // propulsion: T = rho D^2 (C_T0 (nD)^2 + C_T1 nD V + C_T2 V^2), Q likewise with D^3 and C_Q*
  double D_prop = 0;                    // propeller diameter, m
  double C_T0 = 0, C_T1 = 0, C_T2 = 0;  // thrust polynomial in J, -
  double C_Q0 = 0, C_Q1 = 0, C_Q2 = 0;  // torque polynomial in J, -
  double spin = 0;                      // +1 clockwise from behind: roll reaction -spin*Q
  double eps_T = 0;                     // thrust-line yaw angle, rad (thrust along [cos, sin, 0])
  double x_p = 0;                       // propeller ahead of CG along x_b, m
  double brake_CDA =
      0;  // stopped-propeller drag area: thrust floor T >= -q̄ brake_CDA, m^2 (0: none)
  double n_valid_min = 0;  // lowest propeller speed the thrust fit is trusted at, rev/s

  // actuators: first-order lags on clipped commands; surfaces limited to [-max, max]
  double tau_surface = 0;  // s
  double tau_n = 0;        // s
  double dE_max = 0;       // rad
  double dA_max = 0;       // rad, each aileron
  double dR_max = 0;       // rad
  double n_min = 0;        // rev/s
  double n_max = 0;        // rev/s

  // trim_reference
  double V_nom = 0;               // nominal airspeed, m/s
  std::vector<double> kappa_set;  // path curvatures of the primitives, 1/m
  std::vector<double> gamma_set;  // flight-path angles of the primitives, rad

  // perturbation_bounds: |Delta_C_i| <= *_max, |dDelta_C_i/dt| <= *_rate (per second)
  double dCX_max = 0, dCY_max = 0, dCZ_max = 0, dCl_max = 0, dCm_max = 0, dCn_max = 0;
  double dCX_rate = 0, dCY_rate = 0, dCZ_rate = 0, dCl_rate = 0, dCm_rate = 0, dCn_rate = 0;

  void visit(config::Visitor& v);
};

/// Parameters plus the derived constants the equations need, computed once (Γ terms, AR, ...).
struct Aircraft {
  AircraftParams p;
  double AR = 0;  // aspect ratio b^2/S, -
  double G = 0, G1 = 0, G2 = 0, G3 = 0, G4 = 0, G5 = 0, G6 = 0, G7 = 0, G8 = 0;  // B&M Γ terms
  double inv_Jyy = 0;                   // 1/Jyy, 1/(kg m^2)
  double cos_eps_T = 0, sin_eps_T = 0;  // thrust-line direction, -
  bool thrust_floor = false;            // brake_CDA > 0: T = max(T_poly, -q̄ brake_CDA)
  double blend_e12 = 0;  // exp(2 M_blend α0) = e1 · e2 of the stall blend (the batch kernel's e1)

  Aircraft() = default;
  explicit Aircraft(const AircraftParams& params);
  /// Saturation limit of actuator a (0 dE, 1 dA_l, 2 dA_r, 3 dR: rad; 4 n: upper limit, rev/s).
  double actuator_max(int a) const;
};

/// Where the static lift curve (α only, no rates or elevator) peaks, and the 1-g stall speed there.
struct StallPoint {
  double alpha = 0;    // angle of attack of maximum static C_L, rad
  double CL_max = 0;   // that C_L, -
  double V_stall = 0;  // sqrt(2 m g / (ρ S C_L,max)), m/s
};
/// The stall point of the blended lift curve (docs/model.md §1), found by a 1e-5 rad scan of
/// α ∈ [0, 0.8] rad.
StallPoint stall_point(const Aircraft& ac);
/// The elevator that trims the static pitching moment at angle of attack α in straight flight,
/// δE = −(C_m0 + C_mα α) / C_mδE (no pitch rate): an elevator stop there keeps the aircraft from
/// trimming beyond α (docs/model.md §2).
double elevator_trimming(const Aircraft& ac, double alpha);

/// Loads an aircraft file through the config layer (strict: every parameter required; unknown,
/// missing or out-of-range keys raise config::ConfigError with file and line).
/// A relative `path` is looked up in the working directory, then under $HYPERRL_DATA_DIR, the
/// project's source tree and the installed data (<prefix>/share/hyperrl), so
/// `configs/aircraft/cz150_surrogate.yaml`, every config's default, works from any directory.
Aircraft load_aircraft(const std::string& path, const std::vector<std::string>& overrides = {});
/// Where load_aircraft() reads `path` from (the path itself when it is found nowhere).
std::string find_aircraft_file(const std::string& path);

}  // namespace hyperrl::sim
