# The shipped model's training run (sp-drake train --config models/sp_default/train.yaml),
# on the target-rich dataset of models/sp_default/data.yaml (written to data/sp_rich).
# ImageNet EfficientNet-Lite2 encoder, frozen (BatchNorm in eval); sentence-embedding text;
# the CLIP-UNet decoder at the encoder's widths; 192x256 input so books and alarm clocks
# are more than a few pixels. Recipe with no silent category: only samples with a visible
# target, one dice over the batch + positive-weighted BCE, category-balanced epochs.
data: data/sp_rich
out: runs/sp_default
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
