# Path-following environment defaults (docs/model.md §3–§8). Experiments compose this `env:` section; every
# key is a field of hyperrl::env::EnvConfig (include/hyperrl/env/env_config.h), whose member
# initialisers hold the same values. The choices the paper leaves open are listed in
# docs/assumptions.md ("Environment (issue 4)").
env:
  aircraft: configs/aircraft/cz150_surrogate.yaml
  aircraft_set: []            # overrides of the airframe file, e.g. ["propulsion.brake_CDA=0"]
  mode: train                 # train: mixture + 25 m termination | eval: fixed sets, no 25 m stop
  dt: 0.04                    # s
  episode_s: 60.0             # s (1500 steps)
  eval_seed: 20240601         # seed of the fixed evaluation episode sets
  wind:                       # steady wind per episode
    enabled: true
    speed_min_mps: 3.0
    speed_max_mps: 5.0
    heading_min_deg: 0.0      # direction the air moves towards, from north
    heading_max_deg: 360.0
  dryden:                     # MIL-F-8785C low altitude, exact discretisation, body-axis gusts
    enabled: true
    w20_kt: 30.0
    altitude_m: 100.0         # the paths' start altitude (σ_u = 2.13 m/s, L_u = 262 m)
    v_model: second_order     # second_order (MIL-F-8785C) | first_order
  noise:                      # Gaussian measurement noise, σ per channel
    enabled: true
    omega_radps: 0.01
    airspeed_mps: 2.0
    phi_rad: 0.01
    theta_rad: 0.01
    psi_rad: 0.1
    chi_rad: 0.02
    xy_m: 0.03
    z_m: 0.01
    f_mps2: 0.03
    airspeed_filter_s: 0.5    # first-order low-pass of the airspeed the policy sees, s (0: raw)
  delta_c:                    # bounds and rate limits come from the aircraft file
    enabled: true
    speed_min_frac: 0.2
    speed_max_frac: 1.0
  delay:                      # d ~ U[0, max_fraction] · dt per evaluation episode
    enabled: true
    max_fraction: 1.0
    train_min_fraction: 1.0   # training episodes: d ~ U[train_min_fraction, max_fraction] · dt (0: sessions ≤ 11); environment_v2.md §12
  path:
    airspeed_mps: 21.0
    kappa_set: [-0.02, -0.012, 0.012, 0.02]
    gamma_set: [-0.21, -0.11, 0.0, 0.11, 0.21]
    straight_min_s: 4.0
    straight_max_s: 10.0
    turn_min_deg: 180.0
    turn_max_deg: 360.0
    alternate_turns: true
    altitude_m: 100.0
    altitude_min_m: 50.0
    altitude_max_m: 250.0
    start_offset_m: 2.0
    start_offset_z_m: 1.0
    start_heading_offset_rad: 0.05
  virtual_vehicle:           # dτ/dt from the aircraft's progress and the nominal clock (docs/model.md §4)
    law: progress             # progress | blend | clock (the first reproduction's) | airspeed
    blend: 0.5                # progress weight w of the blend law
    k_s: 0.5
    rate_min: 0.0
    rate_max: 2.0
    roll_in_s: 0.0            # trim references blend in from the previous segment's over this path time, s (0: step)
  scenario:
    p_nominal: 0.2
    p_stuck_start: 0.4
    p_stuck_onset: 0.4
    lambda_train: [-0.5, -0.25, 0.0, 0.25, 0.5]
    lambda_eval: [-0.5, -0.375, -0.25, -0.125, 0.0, 0.125, 0.25, 0.375, 0.5]
    onset_max_fraction: 0.7
    flutter:
      duration_min_s: 1.0
      duration_max_s: 10.0
      hold_min_s: 0.2
      hold_max_s: 1.0
      half_width: 0.2
  obs_scale:                  # entry / scale, clipped to [-1, 1]
    omega_radps: 2.0
    airspeed_mps: 10.0
    phi_rad: 1.5707963267948966
    theta_rad: 1.5707963267948966
    psi_rad: 3.141592653589793
    pos_body_m: 25.0
    f_mps2: 20.0
    kappa_inv_m: 0.02
    gamma_rad: 0.21
    pos_ned_m: 25.0
  reward:
    mode: dense               # dense | sparse (the paper's banded Remark)
    k1: [0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.5, 0.5, 0.5]
    k2: [1.0, 1.0, 1.0, 5.0, 5.0, 5.0, 0.37, 0.37, 0.37]
    k3: 0.02
    k4: 0.2
    rate_units: scaled        # scaled: Δδ_cmd / s | raw: rad and rev/s
    rate_weights: [1.0, 1.0, 1.0, 10.0]  # per-channel weights ρ of the rate term (dE, dA, dR, n); n: environment_v2.md §3b
    margin_eps: 1.0e-6
    stall_margin_weight: 0.5  # k_V of the stall-margin barrier k_V log(min(m_V, m_α) + eps) (0: the paper's reward); environment_v2.md §8
    stall_margin_alpha_rad: 0.0  # α where m_α starts to fall to 0 at the stall angle 0.2304 rad (0: no α margin)
    stall_margin_load: 0.0  # lift-demand share c = (V_stall/V_r)²/cos φ where m_n starts to fall to 0 at c = 1 (0: off)
    tight: [0.05, 0.05, 0.05, 0.05, 0.05, 0.05, 1.0, 1.0, 1.0]
    loose: [0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 5.0, 5.0, 5.0]
    loose_value: 0.3
    sparse_input_terms: true
  envelope:                   # optional α limiter on the elevator (not in the paper; environment_v2.md §11)
    alpha_limit_rad: 0.0      # α above which the elevator is pushed nose-down, rad (0: off)
    alpha_gain: 4.0           # rad of elevator per rad of α above the limit
  termination:
    path_error_m: 25.0
    airspeed_min_mps: 5.0
    airspeed_max_mps: 60.0
    ground: true              # altitude 0 ends the episode (cause ground)
    departure_hold_s: 1.0     # departure flag: α above the stall angle this long (or V_r < V_stall)
    rate_max_rad_s: 40.0      # a body rate beyond this ends the episode as a divergence (cause bounds)
    path_error_max_m: 5000.0  # so does a path error beyond this, in evaluation too
