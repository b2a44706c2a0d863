# The shipped model trained on for one epoch at a larger input, 224 x 288 instead of
# 192 x 256 (1.31x the pixels, the largest that keeps the placer near the 40 ms a frame):
# books and alarm clocks, the targets the map leaves silent, then cover more of the
# network's strides. The shipped recipe otherwise (MODEL_CARD.md, "Runs tried").
# sp-drake train --config models/sp_default/continue_scale.yaml --init models/sp_default
data: data/sp_rich
out: runs/continue_scale
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  decoder_scale: 0.25
init_input_size: [224, 288]
batch_size: 16
epochs: 1
optimizer: adamw
lr: 0.0003
weight_decay: 0.0001
schedule: cosine
warmup_steps: 100
grad_clip: 1.0
dice: batch
bce_weight: 1.0
bce_pos_weight: 3.0
balance: category
targets_only: true
seed: 5
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
checkpoint_every: 250
