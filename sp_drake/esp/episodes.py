"""eSP episodes: a scene, the robot's start pose and the category of the object it holds.

Scenes come from the SP dataset's scene list (its seed and scene count), from the split
asked for, so episodes on "test" (or "val") scenes never share a room with the scenes a
model was trained on. The robot holds an instance of the category taken out of the scene
(every instance of the category is removed, so the SP method sees the room as the dataset's
object-free images show it); categories are those of the paper's eSP evaluation: every
category that goes on a receptacle (eight; the trash can, a floor object, on request).
"""

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
from pydrake.common.yaml import yaml_dump_typed

from sp_drake.data.config import DatasetConfig
from sp_drake.data.scene_samples import scene_seed, split_of
from sp_drake.errors import CategoryError, ConfigError
from sp_drake.files import atomic_write_text
from sp_drake.perception.surface_oracle import placeable_kinds
from sp_drake.sim.robot.carried_object import CarriedObjectSpec
from sp_drake.sim.scene.free_space import free_spots
from sp_drake.sim.scene.sampler import ROOM_TYPES, sample_scene
from sp_drake.sim.scene.scene_spec import SceneSpec, load_scene
from sp_drake.typed_yaml import expect, load_typed_yaml
from sp_drake.vocabulary import FLOOR_OBJECTS, OBJECT_CATEGORIES, check_object_category

ESP_CATEGORIES = tuple(c for c in OBJECT_CATEGORIES if c not in FLOOR_OBJECTS)
SPLITS = ("train", "val", "test")
START_CLEARANCE = 0.45  # m from furniture and walls, room to turn with the object
EPISODES_VERSION = 1


@dataclass
class Episode:
    episode_id: str = ""
    scene_id: int = 0
    scene_seed: int = 0
    room_type: str = "living_room"
    category: str = "cushion"
    start: list[float] = field(default_factory=lambda: [1.0, 1.0, 0.0])  # x, y, theta
    scene_file: str = ""  # a scene YAML to use instead of the sampled scene (hand-made rooms)


@dataclass
class EpisodeSet:
    version: int = EPISODES_VERSION
    dataset_seed: int = 0  # the SP dataset whose scene list the episodes come from
    dataset_scenes: int = 200
    split: str = "test"
    episodes: list[Episode] = field(default_factory=list)

    def check(self) -> "EpisodeSet":
        """What running an episode relies on, checked when the file is read."""
        expect(self.version == EPISODES_VERSION, "version", self.version,
               f"episodes version {EPISODES_VERSION}")
        expect(self.dataset_seed >= 0, "dataset_seed", self.dataset_seed, ">= 0")
        expect(self.dataset_scenes >= 1, "dataset_scenes", self.dataset_scenes, ">= 1")
        expect(self.split in SPLITS, "split", self.split, f"one of {', '.join(SPLITS)}")
        ids = [e.episode_id for e in self.episodes]
        if len(set(ids)) != len(ids) or not all(ids):
            raise ConfigError("episode ids must be unique and non-empty")
        for e in self.episodes:
            try:
                check_object_category(e.category)
            except CategoryError as err:
                raise CategoryError(f"episode {e.episode_id}: category: {err}") from None
            expect(e.room_type in ROOM_TYPES, f"episode {e.episode_id}: room_type",
                   e.room_type, f"one of {', '.join(ROOM_TYPES)}")
            expect(e.scene_id >= 0 and e.scene_seed >= 0, f"episode {e.episode_id}: "
                   "scene_id, scene_seed", [e.scene_id, e.scene_seed], ">= 0")
            if len(e.start) != 3 or not all(math.isfinite(v) for v in e.start):
                raise ConfigError(f"episode {e.episode_id}: start must be [x, y, theta]")
        return self


def episode_scene(episode: Episode) -> tuple[SceneSpec, CarriedObjectSpec]:
    """The scene without any instance of the category, and the instance the robot holds."""
    category = check_object_category(episode.category)
    scene = (load_scene(episode.scene_file) if episode.scene_file
             else sample_scene(episode.scene_seed, episode.room_type))
    instances = [o for o in scene.objects if o.category == category]
    if not instances:
        raise ConfigError(f"episode {episode.episode_id}: scene {episode.scene_id} has no "
                          f"{category} for the robot to carry")
    rest = [o for o in scene.objects if o.category != category]
    return replace(scene, objects=rest), CarriedObjectSpec.like(instances[0])


def feasible_categories(scene: SceneSpec, categories) -> list[str]:
    """Categories present in the scene whose valid receptacles the scene also has."""
    present = {o.category for o in scene.objects}
    kinds = {f.kind for f in scene.furniture} | {"floor"}
    return [c for c in categories if c in present and set(placeable_kinds(c)) & kinds]


def make_episodes(*, scenes: int, per_scene: int, split: str = "test", seed: int = 0,
                  dataset: DatasetConfig | None = None, categories=ESP_CATEGORIES) -> EpisodeSet:
    """`per_scene` episodes in each of `scenes` scenes of the dataset's `split` (categories
    cycled through those feasible in the scene, start poses drawn from free floor)."""
    dataset = dataset or DatasetConfig()
    categories = [check_object_category(c) for c in categories]
    expect(seed >= 0, "seed", seed, ">= 0 (numpy seeds are non-negative)")
    if scenes < 1 or per_scene < 1:
        raise ConfigError(f"need at least one scene and one episode per scene, got "
                          f"scenes={scenes}, per_scene={per_scene}")
    ids = [i for i in range(dataset.scenes) if split_of(dataset, i) == split]
    rng = np.random.default_rng([seed, 11])
    ids = [int(i) for i in rng.permutation(ids)]
    episodes = []
    for scene_id in ids:
        if len({e.scene_id for e in episodes}) == scenes:
            break
        seed_i, room = scene_seed(dataset, scene_id), ROOM_TYPES[scene_id % len(ROOM_TYPES)]
        scene = sample_scene(seed_i, room)
        feasible = feasible_categories(scene, categories)
        if not feasible:
            continue
        order = [feasible[k % len(feasible)] for k in range(per_scene)]
        rng.shuffle(order)
        for k, category in enumerate(order):
            without, _ = episode_scene(Episode(scene_id=scene_id, scene_seed=seed_i,
                                               room_type=room, category=category))
            spots = free_spots(without, clearance=START_CLEARANCE)
            if not spots:
                break
            x, y = spots[int(rng.integers(len(spots)))]
            theta = float(rng.uniform(-math.pi, math.pi))
            episodes.append(Episode(
                episode_id=f"{scene_id:06d}-{k:02d}-{category.replace(' ', '_')}",
                scene_id=scene_id, scene_seed=seed_i, room_type=room, category=category,
                start=[round(x, 4), round(y, 4), round(theta, 4)]))
    if len({e.scene_id for e in episodes}) < scenes:
        raise ConfigError(f"the {split!r} split of the dataset's {dataset.scenes} scenes has "
                          f"only {len({e.scene_id for e in episodes})} usable scenes; "
                          f"asked for {scenes}")
    return EpisodeSet(dataset_seed=dataset.seed, dataset_scenes=dataset.scenes, split=split,
                      episodes=episodes)


def save_episodes(episodes: EpisodeSet, path) -> Path:
    return atomic_write_text(path, yaml_dump_typed(episodes))


def load_episodes(path) -> EpisodeSet:
    """The episodes in a YAML file, checked (errors name the file and the field)."""
    return load_typed_yaml(path, EpisodeSet, "episodes file")
