# The model shipped before the wider decoder (continue_frozen.yaml's) trained on: two more
# epochs on the train split generated from today's data.yaml (9 views per alarm clock), at
# a lower learning rate and with the BCE's positive pixels weighted 5 instead of 3, so that
# the map reaches 0.5 on more of the targets (the model before put no pixel over 0.5 in 24%
# of the val images with a target).
# sp-drake train --config models/sp_default/continue_pos5.yaml --init runs/continue_frozen/best
data: data/sp_rich
out: runs/continue_pos5
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  encoder_trainable_stages: 0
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
bce_pos_weight: 5.0
balance: category
targets_only: true
seed: 2
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
