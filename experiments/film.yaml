# FiLM hypernetwork actor, plain MLP critic (paper §IV-A; Table IV: 23,405 SB3-equivalent parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/film.yaml` prints
# it resolved, `hyperrl info experiments/film.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: film
model:
  kind: film
