# FiLM hypernetwork actor and hyper-conditioned critic, FiLM + HC (Table IV: 31,510 SB3-equivalent parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/film_hc.yaml` prints
# it resolved, `hyperrl info experiments/film_hc.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: film_hc
model:
  kind: film
  hyper_critic: true
