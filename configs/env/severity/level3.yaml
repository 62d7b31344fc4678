# Failure severity, level 3 of 3 (docs/model.md §5, "Failure-severity levels"; an overlay of
# configs/env/default.yaml): the hardest level at which a stuck rudder still trims at every path
# corner. Against level 2: flutter of 20-60 s (to the episode's end from most onsets), holds of
# 0.04-0.3 s, λ̄ ± 0.5, so the rudder swings over its full travel; rudder control power 1.15 times
# the surrogate's, which takes the stuck-rudder trim sideslip to 14.6° at the worst path corner
# (the linear-β model's limit is 15°; level 0: 12.6°); three times level 1's drag and pitch
# coupling, so the stuck rudder's trim elevator reaches −6.0° (the stop is at −8.5°; level 0:
# −4.2°).
env:
  aircraft_set:
    - aero_lateral.Cn_dR=-0.06325
    - aero_lateral.CY_dR=0.184
    - aero_lateral.Cl_dR=0.0138
    - aero_longitudinal.CD_beta2=0.3
    - aero_longitudinal.CD_dR2=0.45
    - aero_longitudinal.Cm_dR2=-0.6
  scenario:
    flutter:
      duration_min_s: 20
      duration_max_s: 60
      hold_min_s: 0.04
      hold_max_s: 0.3
      half_width: 0.5
