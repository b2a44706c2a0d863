# Second stage of the shipped model (sp-drake train --config models/sp_default/finetune.yaml):
# fine-tune the first stage (train.yaml) on the train samples
# that have a visible target only, with a BCE term (the dice loss alone cannot lift a
# category whose logits saturated far below zero), so that no category stays "nowhere".
data: data/sp
out: runs/sp_finetune_bce
init: runs/sp_default/best  # the first stage (train.yaml); the shipped run used its float16 export
batch_size: 16
epochs: 3
optimizer: adamw
lr: 0.0005
weight_decay: 0.0001
schedule: cosine
warmup_steps: 20
grad_clip: 1.0
bce_weight: 1.0
targets_only: true
seed: 0
precision: auto
augment: true
preload: true
num_workers: 0
val_limit: 300
