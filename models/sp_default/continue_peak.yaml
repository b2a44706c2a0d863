# The shipped model trained one epoch more with the instance-peak term (peak_weight): each
# target instance's highest logit pushed over 0.5, aimed at the targets whose map never
# crosses the threshold. Far behind the shipped model on val (MODEL_CARD.md): not kept.
# sp-drake train --config models/sp_default/continue_peak.yaml --init models/sp_default
data: data/sp_rich
out: runs/continue_peak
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
peak_weight: 1.0
balance: category
targets_only: true
seed: 2
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
checkpoint_every: 500
