rn:
  seed: 3
