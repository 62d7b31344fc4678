# LoRA(64) hypernetwork actor, plain MLP critic (Table IV: 33,645 SB3-equivalent parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/lora64.yaml` prints
# it resolved, `hyperrl info experiments/lora64.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: lora64
model:
  kind: lora
  lora_rank: 64
