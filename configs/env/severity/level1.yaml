# Failure severity, level 1 of 3 (docs/model.md §5, "Failure-severity levels"; an overlay of
# configs/env/default.yaml). Against level 0: flutter that lasts 5-30 s instead of 1-10 s, jumps
# every 0.1-0.6 s instead of 0.2-1 s, over λ̄ ± 0.3 instead of ± 0.2; and a rudder that couples into
# the longitudinal axis, with sideslip and rudder drag and a nose-down pitch that grows as δR².
# Every stuck case of λ_train and λ_eval trims at every path corner, inside every limit and short
# of the elevator stop (test/env/severity_test.cpp), but the steepest descending turn with the
# rudder stuck, where even level 0 would need less than idle thrust.
env:
  aircraft_set:
    - aero_longitudinal.CD_beta2=0.1
    - aero_longitudinal.CD_dR2=0.15
    - aero_longitudinal.Cm_dR2=-0.2
  scenario:
    flutter:
      duration_min_s: 5
      duration_max_s: 30
      hold_min_s: 0.1
      hold_max_s: 0.6
      half_width: 0.3
