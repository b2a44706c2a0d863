"""The web-image pipeline (paper "Dataset Generation", steps B-E): find objects, remove a
sampled target category and a few distractors by inpainting, check that they are gone,
enhance, and write SP samples in this project's dataset format (`build.build_dataset`)."""
