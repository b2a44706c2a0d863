# The shipped model trained on for one epoch more at lr 1e-4 with no in-plane rotation in
# the augmentation (flips, shifts, zooms and the photometric steps stay): the frames the
# model is scored on are level, and rotated rooms may make "the top of a surface" harder
# to learn (MODEL_CARD.md, "Runs tried").
# sp-drake train --config models/sp_default/continue_level.yaml --init models/sp_default
data: data/sp_rich
out: runs/continue_level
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
max_rotation_deg: 0
preload: true
num_workers: 0
val_limit: 400
checkpoint_every: 250
