# LoRA(48) hypernetwork actor, plain MLP critic (paper §V-C: the unstable non-power-of-two rank).
# Everything not listed is the shipped configuration: `hyperrl config experiments/lora48.yaml` prints
# it resolved, `hyperrl info experiments/lora48.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: lora48
model:
  kind: lora
  lora_rank: 48
