# two values for one key: yaml-cpp would keep the first silently
ppo:
  lr: 1.0e-4
  n_epochs: 5
  lr: 2.0e-4
run:
  name: dup
  name: dup2
