# The shipped model's training run (sp-drake train --config models/sp_default/train.yaml),
# on the target-rich dataset of models/sp_default/data.yaml (written to data/sp_rich; 9 views
# per alarm clock). ImageNet EfficientNet-Lite2 encoder, frozen (BatchNorm in eval);
# sentence-embedding text; 192x256 input so books and alarm clocks are more than a few
# pixels. Recipe with no silent category: only samples with a visible target, one dice over
# the batch + positive-weighted BCE, category-balanced epochs. The decoder is a quarter of
# the official widths (decoder_scale 0.25: 256, 128, 64; 32, 16, 8, 4) rather than the
# encoder's own (120, 48, 32; 32, 16, 8, 4; train_narrow.yaml): 2.4x the trainable weights
# at the same step and inference time on these cores, the added width all at /32../8.
# Four epochs, from scratch.
data: data/sp_rich
out: runs/sp_default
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
