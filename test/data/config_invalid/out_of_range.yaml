run:
  threads: 0
  torch_threads: 100
  seed: -1
