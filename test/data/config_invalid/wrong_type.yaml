run:
  name: demo
  threads: two
