# Aerosonde UAV of Beard & McLain, "Small Unmanned Aircraft" (2012), as shipped in the public
# repository randybeard/mavsim_public, mavsim_python/parameters/aerosonde_parameters.py.
# It exists to test hyperrl's dynamics against the published numbers of that repository
# (chap4_check.py forces/moments, chap5_check.py trim; test/data/sim/README.md), not for training.
# Same keys and equations as cz150_surrogate.yaml (docs/model.md §1). Mapping from mavsim:
#   - drag: mavsim's chap4 model uses C_D(alpha) = C_D_p + (C_L_0 + C_L_alpha alpha)^2/(pi e AR),
#     which is exactly our polar; mavsim's C_D_p = 0 (its C_D_0/C_D_alpha are not used there).
#   - propulsion: mavsim gets the propeller speed from a voltage motor model
#     (K_V = 145 rpm/V, R_motor = 0.042 ohm, i0 = 1.5 A, V_max = 3.7*12 V) and then uses the same
#     C_T(J), C_Q(J) quadratics with J = 2 pi Va/(Omega D) = Va/(n D). Our state is n itself, so the
#     motor model is not part of this file: the tests compute n from it (test/data/sim/README.md).
#   - mavsim applies -Q_prop to the rolling moment: spin = +1. No thrust-line offset (eps_T = 0).
#   - mavsim has no split ailerons: Cm_dA_diff = 0, so dA_l = dA_r = delta_a reproduces it.
#   - mavsim has no actuator lags or limits in the dynamics; the actuator block below is ours.
# Conventions as cz150_surrogate.yaml: SI units, rad, rev/s.
meta:
  name: aerosonde_mavsim       # -
  version: 1                   # -
  structure: beard_mclain_n_prop_split_aileron   # - same equations as the surrogate
  status: published_reference  # - Beard & McLain / mavsim_public values

environment:
  rho: 1.2682                  # kg/m^3  [mavsim]
  g: 9.81                      # m/s^2   [mavsim]

mass_properties:
  mass: 11.0                   # kg      [mavsim]
  Jxx: 0.8244                  # kg m^2  [mavsim] Jx
  Jyy: 1.135                   # kg m^2  [mavsim] Jy
  Jzz: 1.759                   # kg m^2  [mavsim] Jz
  Jxz: 0.1204                  # kg m^2  [mavsim] Jxz

geometry:
  S: 0.55                      # m^2     [mavsim] S_wing
  b: 2.8956                    # m       [mavsim]
  c: 0.18994                   # m       [mavsim]

aero_longitudinal:
  CL_0: 0.23                   # -       [mavsim] C_L_0
  CL_alpha: 5.61               # 1/rad   [mavsim] C_L_alpha
  CL_q: 7.95                   # -       [mavsim] C_L_q
  CL_dE: 0.13                  # 1/rad   [mavsim] C_L_delta_e
  M_blend: 50.0                # -       [mavsim] M
  alpha0: 0.47                 # rad     [mavsim] alpha0
  CD_p: 0.0                    # -       [mavsim] C_D_p
  e_oswald: 0.9                # -       [mavsim] e
  CD_q: 0.0                    # -       [mavsim] C_D_q
  CD_dE: 0.0135                # 1/rad   [mavsim] C_D_delta_e
  CD_beta2: 0.0                # 1/rad^2 [mavsim] has no sideslip drag
  CD_dR2: 0.0                  # 1/rad^2 [mavsim] has no rudder drag
  Cm_0: 0.0135                 # -       [mavsim] C_m_0
  Cm_alpha: -2.74              # 1/rad   [mavsim] C_m_alpha
  Cm_q: -38.21                 # -       [mavsim] C_m_q
  Cm_dE: -0.99                 # 1/rad   [mavsim] C_m_delta_e
  Cm_dA_diff: 0.0              # 1/rad   no split ailerons in mavsim
  Cm_dR2: 0.0                  # 1/rad^2 [mavsim] has no rudder pitch term

aero_lateral:
  CY_0: 0.0                    # -       [mavsim] C_Y_0
  CY_beta: -0.98               # 1/rad   [mavsim] C_Y_beta
  CY_p: 0.0                    # -       [mavsim] C_Y_p
  CY_r: 0.0                    # -       [mavsim] C_Y_r
  CY_dA: 0.075                 # 1/rad   [mavsim] C_Y_delta_a
  CY_dR: 0.19                  # 1/rad   [mavsim] C_Y_delta_r
  Cl_0: 0.0                    # -       [mavsim] C_ell_0
  Cl_beta: -0.13               # 1/rad   [mavsim] C_ell_beta
  Cl_p: -0.51                  # -       [mavsim] C_ell_p
  Cl_r: 0.25                   # -       [mavsim] C_ell_r
  Cl_dA: 0.17                  # 1/rad   [mavsim] C_ell_delta_a
  Cl_dR: 0.0024                # 1/rad   [mavsim] C_ell_delta_r
  Cn_0: 0.0                    # -       [mavsim] C_n_0
  Cn_beta: 0.073               # 1/rad   [mavsim] C_n_beta
  Cn_p: 0.069                  # -       [mavsim] C_n_p
  Cn_r: -0.095                 # -       [mavsim] C_n_r
  Cn_dA: -0.011                # 1/rad   [mavsim] C_n_delta_a
  Cn_dR: -0.069                # 1/rad   [mavsim] C_n_delta_r

propulsion:
  D_prop: 0.508                # m       [mavsim] 20 in
  C_T0: 0.09357                # -       [mavsim]
  C_T1: -0.06044               # -       [mavsim]
  C_T2: -0.1079                # -       [mavsim]
  C_Q0: 0.005230               # -       [mavsim]
  C_Q1: 0.004970               # -       [mavsim]
  C_Q2: -0.01664               # -       [mavsim]
  spin: 1.0                    # -       mavsim: Mx gets -Q_prop
  eps_T: 0.0                   # rad     thrust along x_b
  x_p: 0.0                     # m       no thrust-line yaw term
  brake_CDA: 0.0               # m^2     no thrust floor (mavsim's model as published)
  n_valid_min: 0.0             # rev/s   the whole range (mavsim's model as published)

actuators:                     # not in mavsim's dynamics [assump]; only used if the Aerosonde is stepped
  tau_surface: 0.05            # s       [assump]
  tau_n: 0.15                  # s       [assump]
  dE_max: 0.7853981633974483   # rad     45 deg [assump] (mavsim autopilot saturation)
  dA_max: 0.7853981633974483   # rad     45 deg [assump]
  dR_max: 0.7853981633974483   # rad     45 deg [assump]
  n_min: 0.0                   # rev/s
  n_max: 104.4                 # rev/s   mavsim motor model at full throttle (delta_t = 1) and 25 m/s: n = 104.36 rev/s

trim_reference:
  V_nom: 25.0                  # m/s     chap5_check.py trim airspeed
  kappa_set: [0.0]             # 1/m
  gamma_set: [0.0]             # rad

perturbation_bounds:           # no Delta_C for the reference airframe
  dCX_max: 0.0
  dCY_max: 0.0
  dCZ_max: 0.0
  dCl_max: 0.0
  dCm_max: 0.0
  dCn_max: 0.0
  dCX_rate: 0.0
  dCY_rate: 0.0
  dCZ_rate: 0.0
  dCl_rate: 0.0
  dCm_rate: 0.0
  dCn_rate: 0.0
