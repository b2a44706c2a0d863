# The wide-decoder model (train.yaml's run) trained on: its val proxy still rose steeply
# from epoch 3 to epoch 4, where the cosine schedule ended, so two more epochs of the same
# recipe from its weights, at a lower learning rate.
# sp-drake train --config models/sp_default/continue_wide.yaml --init runs/sp_default/best
data: data/sp_rich
out: runs/continue_wide
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  decoder_scale: 0.25
batch_size: 16
epochs: 2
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
seed: 1
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
checkpoint_every: 500
