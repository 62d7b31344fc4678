# MLP baseline: actor and critic 40-64-64 tanh on [obs, λ] (paper §IV-A; Table IV: 13,897 parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/mlp.yaml` prints
# it resolved, `hyperrl info experiments/mlp.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: mlp
model:
  kind: mlp
