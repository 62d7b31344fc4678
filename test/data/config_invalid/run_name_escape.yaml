run:
  name: ../../escaped
