# LoRA(16) actor and hyper-conditioned critic, LoRA(16) + HC (Table IV: 23,958 SB3-equivalent parameters).
# Everything not listed is the shipped configuration: `hyperrl config experiments/lora16_hc.yaml` prints
# it resolved, `hyperrl info experiments/lora16_hc.yaml` its parameter counts, FLOPs and Lipschitz bound.
run:
  name: lora16_hc
model:
  kind: lora
  lora_rank: 16
  hyper_critic: true
