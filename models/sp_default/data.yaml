# The training data of the shipped model (sp-drake data generate --config models/sp_default/data.yaml
# --out data/sp_rich --workers 2): scenes of the current world, more "looking at object" views
# (more for the categories rare in rooms or small in the frame), train samples only where the
# object's target covers at least 0.3% of the image (val/test keep every sample).
# The shipped model's train split came from this file with `alarm clock: 7` (alarm clocks
# were then 7.5% of the train samples); the val and test figures of its card come from
# this file as it is (the same scenes, two more views per clock).
seed: 1
scenes: 1000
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
