"""`SPDataset`: the SP samples of one split as tensors, for a torch DataLoader.

Item keys: ``image`` (3 x H x W float32 in [0, 1], object-free), ``category`` (str),
``category_id`` (int, index in `vocabulary.OBJECT_CATEGORIES`), ``target`` (H x W float32
0/1 placement mask), ``target_instances``, ``receptacles``, ``surfaces`` (H x W int64
instance maps), ``depth`` (1 x H x W float32 metres, inf = no return), ``intrinsics``
(3 x 3 float32, for the returned size), ``sample_id`` (str). `root` may be a list of
dataset roots: their samples of the split, in that order, as one (training on the scenes
of several generated datasets). With `size`, everything is
resized (bilinear for the image, nearest for maps and depth). With `augment` (train only)
the image and all maps are augmented together (`augment.augment`); the intrinsics then
still describe the unaugmented geometry. The image is as stored: in a generated train
split it carries the camera effects its record names (``raw(i).record["camera_effects"]``,
null for a clean render, as in every version 1 dataset).
"""

import numpy as np
import torch
import torch.nn.functional as TF
from torch.utils.data import Dataset

from sp_drake.data.augment import AugmentConfig, augment
from sp_drake.data.format import SampleArrays, read_info, read_manifest, read_sample
from sp_drake.errors import DatasetError
from sp_drake.vocabulary import check_object_category

SPLITS = ("train", "val", "test")


class SPDataset(Dataset):
    def __init__(self, root, split: str = "train", *, augment: bool = False,
                 size: tuple[int, int] | None = None, categories=None, seed: int = 0,
                 augment_config: AugmentConfig | None = None, targets_only: bool = False):
        if split not in SPLITS:
            raise DatasetError(f"unknown split {split!r}; expected one of {SPLITS}")
        if augment and split != "train":
            raise DatasetError("augmentation is for the train split only")
        roots = list(root) if isinstance(root, list | tuple) else [root]
        if not roots:
            raise DatasetError("no dataset root given")
        wanted = None if categories is None else {check_object_category(c) for c in categories}
        self.records, self._roots = [], []
        for one in roots:
            read_info(one)  # a root that is no dataset fails here, by name
            kept = [r for r in read_manifest(one) if r["split"] == split
                    and (wanted is None or r["category"] in wanted)
                    and (not targets_only or r["target_pixels"] > 0)]
            self.records += kept
            self._roots += [one] * len(kept)
        self.split = split
        self.augment = augment
        self.size = size
        self.seed = seed
        self.epoch = 0
        self.augment_config = augment_config or AugmentConfig()

    def __len__(self) -> int:
        return len(self.records)

    def set_epoch(self, epoch: int) -> None:
        """Augmentations differ per epoch but repeat for the same (seed, epoch, index)."""
        self.epoch = epoch

    def raw(self, index: int) -> SampleArrays:
        """The sample as stored (numpy, native resolution), e.g. for evaluation."""
        return read_sample(self._roots[index], self.records[index])

    def __getitem__(self, index: int) -> dict:
        s = self.raw(index)
        image = torch.from_numpy(np.ascontiguousarray(s.rgb)).permute(2, 0, 1).float() / 255
        maps = {"target_instances": torch.from_numpy(s.target.astype(np.int64)),
                "receptacles": torch.from_numpy(s.receptacles.astype(np.int64)),
                "surfaces": torch.from_numpy(s.surfaces.astype(np.int64)),
                "depth": torch.from_numpy(s.depth)[None]}
        k = s.intrinsics
        K = torch.tensor([[k.fx, 0, k.cx], [0, k.fy, k.cy], [0, 0, 1]], dtype=torch.float32)
        if self.size is not None:
            image, maps, K = _resize(image, maps, K, self.size)
        if self.augment:
            g = torch.Generator().manual_seed(
                int(np.random.SeedSequence([self.seed, self.epoch, index]).generate_state(1)[0]))
            image, maps = augment(image, maps, g, self.augment_config,
                                  fills={"depth": float("inf")})
        return {"image": image, "category": s.category,
                "category_id": int(s.record["category_id"]),
                "target": (maps["target_instances"] > 0).float(), **maps,
                "intrinsics": K, "sample_id": s.sample_id}


def _resize(image, maps, K, size):
    h, w = size
    H, W = image.shape[-2:]
    image = TF.interpolate(image[None], size=(h, w), mode="bilinear", align_corners=False,
                           antialias=True)[0]
    out = {}
    for name, m in maps.items():
        x = m[None, None] if m.ndim == 2 else m[None]
        y = TF.interpolate(x.float(), size=(h, w), mode="nearest")
        out[name] = (y[0, 0] if m.ndim == 2 else y[0]).to(m.dtype)
    scale = torch.tensor([[w / W], [h / H], [1.0]])
    K = K * scale
    K[0, 2] = (K[0, 2] + 0.5 * w / W) - 0.5  # pixel-centre convention
    K[1, 2] = (K[1, 2] + 0.5 * h / H) - 0.5
    return image, out, K
