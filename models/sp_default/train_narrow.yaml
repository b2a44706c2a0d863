# The run of the model shipped before (sp-drake train --config
# models/sp_default/train_narrow.yaml), on the 7-view train split of data/sp_rich: the
# recipe of train.yaml with the decoder at the encoder's own widths (120; 48, 32, 32;
# 16, 8, 4) over three epochs; continue_frozen.yaml, continue_finetune2.yaml and
# continue_pos5.yaml start from it.
data: data/sp_rich
out: runs/sp_narrow
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
batch_size: 16
epochs: 3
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
