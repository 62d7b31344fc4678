# LoRA(32) hypernetwork actor, plain MLP critic (Table IV: 24,301 SB3-equivalent parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/lora32.yaml` prints
# it resolved, `hyperrl info experiments/lora32.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: lora32
model:
  kind: lora
  lora_rank: 32
