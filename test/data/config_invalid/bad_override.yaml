run:
  seed: 3
