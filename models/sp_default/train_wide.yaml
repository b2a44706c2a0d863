# The shipped recipe with a wider decoder, from scratch on today's data.yaml (9 views per
# alarm clock): decoder_scale 0.25 gives widths 256, 128, 64; 32, 16, 8, 4 where the
# encoder's own channels give 120, 48, 32; 32, 16, 8, 4 (2.4x the trainable weights, the
# same step time and inference time on these cores: the added width is all at /32../8).
# Four epochs at the shipped model's learning rate, as many as the shipped model had.
# sp-drake train --config models/sp_default/train_wide.yaml
data: data/sp_rich
out: runs/sp_wide
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  decoder_scale: 0.25
batch_size: 16
epochs: 4
optimizer: adamw
lr: 0.001
weight_decay: 0.0001
schedule: cosine
warmup_steps: 200
grad_clip: 1.0
dice: batch
bce_weight: 1.0
bce_pos_weight: 3.0
balance: category
targets_only: true
seed: 0
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
