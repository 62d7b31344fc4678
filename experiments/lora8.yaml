# LoRA(8) hypernetwork actor, plain MLP critic (paper §V-C rank study).
# Everything not listed is the shipped configuration: `hyperrl config experiments/lora8.yaml` prints
# it resolved, `hyperrl info experiments/lora8.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: lora8
model:
  kind: lora
  lora_rank: 8
