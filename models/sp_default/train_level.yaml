# The shipped model's first run (train.yaml) with no in-plane rotation in the augmentation
# (continue_level.yaml measured it as one epoch more from the shipped model: level): whether
# a decoder that learns from the start on level frames, as val, test, the robot's camera and
# photos are, places better than one that learns rotated rooms too. Four epochs from
# scratch, about 2.3 h on 2 cores of an AMD EPYC (fp32); stopped, it goes on from its last
# checkpoint with: sp-drake train --config models/sp_default/train_level.yaml --resume
# Measured: behind the rotated run at the same epoch on val (MODEL_CARD.md, Training).
data: data/sp_rich
out: runs/train_level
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
max_rotation_deg: 0
checkpoint_every: 250
