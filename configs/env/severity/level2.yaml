# Failure severity, level 2 of 3 (docs/model.md §5, "Failure-severity levels"; an overlay of
# configs/env/default.yaml). Against level 1: flutter of 10-45 s, holds of 0.05-0.4 s, λ̄ ± 0.4;
# the rudder's control power 1.075 times the surrogate's (C_nδR, C_YδR, C_lδR), twice level 1's
# drag and pitch coupling.
env:
  aircraft_set:
    - aero_lateral.Cn_dR=-0.059125
    - aero_lateral.CY_dR=0.172
    - aero_lateral.Cl_dR=0.0129
    - aero_longitudinal.CD_beta2=0.2
    - aero_longitudinal.CD_dR2=0.3
    - aero_longitudinal.Cm_dR2=-0.4
  scenario:
    flutter:
      duration_min_s: 10
      duration_max_s: 45
      hold_min_s: 0.05
      hold_max_s: 0.4
      half_width: 0.4
