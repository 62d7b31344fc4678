# The harder-failure sensitivity airframe (docs/assumptions.md, "The harder-failure airframe"; not a fidelity claim):
# the CZ-150 surrogate with a stronger rudder that couples into drag. The surrogate's rudder is mild
# by design (a rudder stuck at half its 25 deg gives |beta| <= 12.6 deg and nothing longitudinal);
# the paper lists dR as a regressor of its identified model and reports a 40 m altitude excursion
# under rudder flutter. Here:
#   - Cn_dR, CY_dR, Cl_dR at the Cessna 182 values the surrogate file cites (it lowered them):
#     Cn_dR / Cn_beta = -0.92 instead of -0.79;
#   - a 30 deg rudder (dR_max), so a rudder stuck at lambda = 0.5 is at 15 deg instead of 12.5;
#   - sideslip and rudder-deflection drag, C_D += 0.2 beta^2 + 0.3 dR^2 (0.02 at 15 deg of rudder,
#     about 45 % of the parasitic drag), the longitudinal coupling the surrogate lacks.
# Only aircraft_set differs from configs/env/default.yaml; tools/hard_failure.sh trains and evaluates
# on it (training reads this list through --set, so the file is the one home of the airframe).
env:
  aircraft_set:
    - aero_lateral.Cn_dR=-0.0645
    - aero_lateral.CY_dR=0.187
    - aero_lateral.Cl_dR=0.0147
    - actuators.dR_max=0.5235987755982988
    - aero_longitudinal.CD_beta2=0.2
    - aero_longitudinal.CD_dR2=0.3
