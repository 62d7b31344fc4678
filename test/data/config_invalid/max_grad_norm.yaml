# torch takes max_grad_norm as a float: 1e39 overflowed into an internal error
ppo:
  max_grad_norm: 1.0e39
