# The shipped model trained on with more scenes: continue_more.yaml (the same recipe, steps
# and seed) over the train splits of data/sp_rich and data/sp_more (data_more.yaml: 800 more
# scenes), one epoch of both about as many steps as its two epochs of sp_rich alone.
# sp-drake train --config models/sp_default/continue_data.yaml --init models/sp_default
data: data/sp_rich
more_train_data: [data/sp_more]
out: runs/continue_data
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  decoder_scale: 0.25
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
seed: 6
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
checkpoint_every: 500
