# a complex (sequence) key: no section holds one (an internal error before; issue 16)
ppo:
  ? [a, b]
  : 1
