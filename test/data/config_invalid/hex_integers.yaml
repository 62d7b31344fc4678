# hex and octal-looking integers are typos, not 16 and 8
ppo:
  n_envs: 0x10
  n_epochs: 010
