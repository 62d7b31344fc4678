run:
  name: ""
  out_dir: ~
