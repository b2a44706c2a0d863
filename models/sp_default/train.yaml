# The shipped model's training run (sp-drake train --config models/sp_default/train.yaml).
# From-scratch ResNet-18 encoder + learned category embeddings (no CLIP weights can be
# fetched here), CLIP-UNet decoder at 1/4 width, 128x160 input, ~65 min on 2 CPU cores.
data: data/sp
out: runs/sp_default
model:
  encoder: resnet18
  text_encoder: learned
  input_size: [128, 160]
batch_size: 16
epochs: 30
optimizer: adamw
lr: 0.001
weight_decay: 0.0001
schedule: cosine
warmup_steps: 200
grad_clip: 1.0
bce_weight: 0.0
seed: 0
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 300
