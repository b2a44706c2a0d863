"""Augmentations keep the image and every aligned map together."""

import torch

from sp_drake.data.augment import AugmentConfig, augment
from sp_drake.data.dataset import SPDataset

ONLY_GEOMETRY = dict(blur_p=0.0, noise_p=0.0, jitter_p=0.0)


def _scene():
    """A red square on grey; its mask, instance map and a depth map that marks it."""
    image = torch.full((3, 40, 60), 0.5)
    image[:, 10:20, 5:15] = torch.tensor([1.0, 0.0, 0.0])[:, None, None]
    mask = torch.zeros(40, 60)
    mask[10:20, 5:15] = 1
    depth = torch.full((1, 40, 60), 3.0)
    depth[:, 10:20, 5:15] = 1.0
    return image, {"mask": mask, "ids": (mask * 10001).long(), "depth": depth}


def _red(image):
    return (image[0] > 0.7) & (image[1] < 0.3)


def test_flip_moves_masks_with_the_image():
    image, maps = _scene()
    config = AugmentConfig(flip_p=1.0, affine_p=0.0, **ONLY_GEOMETRY)
    out, m = augment(image, maps, torch.Generator().manual_seed(0), config)
    assert torch.equal(m["mask"], maps["mask"].flip(-1))
    assert torch.equal(_red(out), m["mask"] > 0)
    assert torch.equal(m["depth"][0] == 1.0, m["mask"] > 0)


def test_affine_keeps_alignment_and_fills_depth_with_inf():
    image, maps = _scene()
    config = AugmentConfig(flip_p=0.0, affine_p=1.0, **ONLY_GEOMETRY)
    for seed in range(5):
        out, m = augment(image, maps, torch.Generator().manual_seed(seed), config,
                         fills={"depth": float("inf")})
        red, mask = _red(out), m["mask"] > 0
        overlap = (red & mask).sum() / mask.sum()
        assert overlap > 0.8, seed  # bilinear vs nearest differ only at the border
        assert set(m["ids"].unique().tolist()) <= {0, 10001}
        assert torch.equal(m["ids"] > 0, mask)
    assert torch.isinf(m["depth"]).any() or config.max_rotation_deg == 0


def test_photometric_steps_leave_maps_alone():
    image, maps = _scene()
    config = AugmentConfig(flip_p=0.0, affine_p=0.0, blur_p=1.0, noise_p=1.0, jitter_p=1.0)
    out, m = augment(image, maps, torch.Generator().manual_seed(3), config)
    assert not torch.equal(out, image) and out.min() >= 0 and out.max() <= 1
    assert all(torch.equal(m[k], maps[k]) for k in maps)


def test_dataset_augmentation_is_seeded_per_epoch(tiny_dataset):
    root, _ = tiny_dataset
    ds = SPDataset(root, "train", augment=True, seed=1)
    a, b = ds[0]["image"], ds[0]["image"]
    assert torch.equal(a, b)
    differs = False
    for epoch in range(1, 6):
        ds.set_epoch(epoch)
        differs |= not torch.equal(ds[0]["image"], a)
    assert differs
