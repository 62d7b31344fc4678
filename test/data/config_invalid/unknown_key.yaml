run:
  seeed: 3
