# a complex (sequence) key: no section holds one (an internal error before)
ppo:
  ? [a, b]
  : 1
