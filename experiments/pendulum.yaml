# Pendulum-v1 swing-up (gym's exact dynamics and reward): the PPO sanity task. PPO must reach a mean
# return above -250 (test/rl, [slow]). `hyperrl train experiments/pendulum.yaml`
run:
  name: pendulum
  task: pendulum
  seed: 1
  threads: 1
model:
  kind: mlp
  hidden: [64, 64]
  log_std_init: 0.0   # SB3's default (the flight tasks start at -1)
ppo:
  n_envs: 4
  n_steps: 1024
  batch_size: 256
  n_epochs: 10
  lr: 1.0e-3
  lr_schedule: constant
  gamma: 0.9
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  total_timesteps: 300000
  eval_every: 5
  checkpoint_every: 10
eval:
  episodes: 20
