# 800 more train scenes for the model (sp-drake data generate --config
# models/sp_default/data_more.yaml --out data/sp_more --workers 2): data.yaml's world, views
# and train threshold with another seed, so the scenes are others than data.yaml's; every
# scene is train (the held-out val and test stay data.yaml's). A run takes them with
# `more_train_data: [data/sp_more]` in its train config.
seed: 524287
scenes: 800
splits: {train: 1.0, val: 0.0, test: 0.0}
camera: {width: 320, height: 240}
train_min_target_fraction: 0.003
views:
  min_coverage: 0.01
  views_per_object: 2
  candidates_per_object: 12
  random_views_per_scene: 6
  views_per_category:
    alarm clock: 9
    toaster: 5
    vase: 3
    potted plant: 3
    cushion: 3
    trash can: 3
