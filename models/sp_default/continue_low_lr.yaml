# The shipped model trained on for one epoch more at a third of its last learning rate,
# the shipped recipe otherwise: what one more epoch alone gains, the control for
# continue_level.yaml (MODEL_CARD.md, "Runs tried").
# sp-drake train --config models/sp_default/continue_low_lr.yaml --init models/sp_default
data: data/sp_rich
out: runs/continue_low_lr
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  decoder_scale: 0.25
batch_size: 16
epochs: 1
optimizer: adamw
lr: 0.0001
weight_decay: 0.0001
schedule: cosine
warmup_steps: 100
grad_clip: 1.0
dice: batch
bce_weight: 1.0
bce_pos_weight: 3.0
balance: category
targets_only: true
seed: 4
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
checkpoint_every: 250
