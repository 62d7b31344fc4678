# The quick experiment: FiLM+HC on the CZ-150 path-following task; a visible drop in path error in
# about 3 minutes on 2 cores (eval MaxPE ~700 m -> ~15 m, rollout MPE ~11 m -> ~5 m; docs/quick_learning.png).
# `hyperrl train` (no file) runs this one.
run:
  name: quick
  task: flight
  seed: 1
  threads: 2
  torch_threads: 1
model:
  kind: film
  hyper_critic: true
  log_std_init: -1.0   # std 0.37 of the full actuator range; 0 (SB3's default) shakes the airframe apart
ppo:
  n_envs: 64
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  lr: 3.0e-4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  total_timesteps: 3000000
  eval_every: 10
  checkpoint_every: 10
eval:
  episodes: 30
