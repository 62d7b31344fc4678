# LoRA(16) hypernetwork actor, plain MLP critic (Table IV: 19,629 SB3-equivalent parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/lora16.yaml` prints
# it resolved, `hyperrl info experiments/lora16.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: lora16
model:
  kind: lora
  lora_rank: 16
