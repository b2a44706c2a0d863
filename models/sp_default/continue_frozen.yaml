# Frozen against fine-tuned encoder, measured from the same start: train_narrow.yaml's run
# trained one more epoch of the same recipe at a lower learning rate, with the encoder
# still frozen (the control; the model shipped before the wider decoder).
# sp-drake train --config models/sp_default/continue_frozen.yaml --init runs/sp_narrow/best
data: data/sp_rich
out: runs/continue_frozen
model:
  encoder: efficientnet-lite2
  text_encoder: sentence
  input_size: [192, 256]
  encoder_trainable_stages: 0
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
seed: 1
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 400
