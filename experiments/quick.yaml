# The quick experiment: FiLM + HC on the CZ-150 path-following task, a visible drop in path error in
# about 30 s on 2 cores (validation MaxPE ~11 m after 1.2 M steps, 5-8 m at 3 M; rollout MPE ~2 m).
# `hyperrl train` (no file) runs this one. It differs from the shipped configuration in its length
# and rollouts.
run:
  name: quick
model:
  kind: film
  hyper_critic: true
ppo:
  n_steps: 64            # 2.56 s rollouts: more updates in a short run
  lr_schedule: constant
  total_timesteps: 3000000
  eval_every: 10
  checkpoint_every: 10
