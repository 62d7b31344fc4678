run:
  seed: [1, 2
