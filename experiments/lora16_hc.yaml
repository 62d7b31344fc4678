# LoRA(16) actor and hyper-conditioned critic, LoRA(16) + HC (Table IV: 23,958 SB3-equivalent parameters).
# `hyperrl info experiments/lora16_hc.yaml` prints its parameter counts (paper Table IV), FLOPs and Lipschitz bound.
model:
  log_std_init: -1.0   # std 0.37 of the actuator range (SB3 default 0 crashes the airframe early; docs/assumptions.md)
  kind: lora
  lora_rank: 16
  hyper_critic: true
  hidden: [64, 64]
  hyper_hidden: 32
  spectral_norm: false
run:
  name: lora16_hc
  task: flight
  seed: 1
  threads: 2
  torch_threads: 1
ppo:                   # the quick experiment's settings, run 10x longer with a linear lr (docs/assumptions.md, PPO)
  n_envs: 64
  n_steps: 256         # 10.24 s rollouts (64 = 2.56 s was the first choice; A/B: docs/RESULTS.md "Rollout length")
  batch_size: 1024
  n_epochs: 5
  lr: 3.0e-4
  lr_schedule: linear  # annealed to 0 (CleanRL default); constant lr drifts after ~3 M steps (docs/assumptions.md)
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  total_timesteps: 10000000
  eval_every: 20
  checkpoint_every: 20
eval:
  episodes: 30
