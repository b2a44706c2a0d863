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
from sp_drake.sim.scene.house_sampler import MAX_ROOMS, sample_house
from sp_drake.sim.scene.house_spec import HOUSE, room_at
from sp_drake.sim.scene.sampler import ROOM_TYPES, sample_scene
from sp_drake.sim.scene.scene_spec import SceneSpec, load_scene, scene_rooms
from sp_drake.typed_yaml import expect, load_typed_yaml
from sp_drake.vocabulary import FLOOR_OBJECTS, OBJECT_CATEGORIES, check_object_category

ESP_CATEGORIES = tuple(c for c in OBJECT_CATEGORIES if c not in FLOOR_OBJECTS)
SPLITS = ("train", "val", "test")
START_CLEARANCE = 0.45  # m from furniture and walls, room to turn with the object
EPISODES_VERSION = 2
READABLE_EPISODE_VERSIONS = (1, 2)
HOUSE_ROOMS = (3, 4, 5, 6)  # the house sizes episodes cycle through by default


@dataclass
class Episode:
    episode_id: str = ""
    scene_id: int = 0
    scene_seed: int = 0
    room_type: str = "living_room"
    category: str = "cushion"
    start: list[float] = field(default_factory=lambda: [1.0, 1.0, 0.0])  # x, y, theta
    scene_file: str = ""  # a scene YAML to use instead of the sampled scene (hand-made rooms)
    house_rooms: int = 0  # 0: the dataset's one-room scene; else a house of this many rooms
    start_room: str = ""  # the room the robot starts in (houses)
    far_start: bool = False  # that room holds no receptacle valid for the category


@dataclass
class EpisodeSet:
    version: int = EPISODES_VERSION
    dataset_seed: int = 0  # the SP dataset whose scene list the episodes come from
    dataset_scenes: int = 200
    split: str = "test"
    episodes: list[Episode] = field(default_factory=list)

    def check(self) -> "EpisodeSet":
        """What running an episode relies on, checked when the file is read."""
        expect(self.version in READABLE_EPISODE_VERSIONS, "version", self.version,
               f"an episodes version this build reads, {READABLE_EPISODE_VERSIONS}")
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
            expect(e.house_rooms == 0 or 2 <= e.house_rooms <= MAX_ROOMS,
                   f"episode {e.episode_id}: house_rooms", e.house_rooms,
                   f"0 (one room) or 2..{MAX_ROOMS}")
            types = (HOUSE,) if e.house_rooms else ROOM_TYPES
            expect(e.room_type in types, f"episode {e.episode_id}: room_type",
                   e.room_type, f"one of {', '.join(types)}")
            expect(e.scene_id >= 0 and e.scene_seed >= 0, f"episode {e.episode_id}: "
                   "scene_id, scene_seed", [e.scene_id, e.scene_seed], ">= 0")
            if len(e.start) != 3 or not all(math.isfinite(v) for v in e.start):
                raise ConfigError(f"episode {e.episode_id}: start must be [x, y, theta]")
        return self


def episode_scene(episode: Episode) -> tuple[SceneSpec, CarriedObjectSpec]:
    """The scene without any instance of the category, and the instance the robot holds."""
    category = check_object_category(episode.category)
    if episode.scene_file:
        scene = load_scene(episode.scene_file)
    elif episode.house_rooms:
        scene = sample_house(episode.scene_seed, episode.house_rooms)
    else:
        scene = sample_scene(episode.scene_seed, episode.room_type)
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
    rng = np.random.default_rng([seed, 11])
    ids = _split_ids(dataset, split, rng)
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
            episodes.append(Episode(
                episode_id=f"{scene_id:06d}-{k:02d}-{category.replace(' ', '_')}",
                scene_id=scene_id, scene_seed=seed_i, room_type=room, category=category,
                start=_start_pose(rng, spots)))
    if len({e.scene_id for e in episodes}) < scenes:
        raise ConfigError(f"the {split!r} split of the dataset's {dataset.scenes} scenes has "
                          f"only {len({e.scene_id for e in episodes})} usable scenes; "
                          f"asked for {scenes}")
    return EpisodeSet(dataset_seed=dataset.seed, dataset_scenes=dataset.scenes, split=split,
                      episodes=episodes)


def _split_ids(dataset: DatasetConfig, split: str, rng) -> list[int]:
    """The dataset's scene ids of `split`, in the random order episodes draw them in."""
    ids = [i for i in range(dataset.scenes) if split_of(dataset, i) == split]
    return [int(i) for i in rng.permutation(ids)]


def _start_pose(rng, spots) -> list[float]:
    """One of the free `spots` and a random heading: [x, y, theta]."""
    x, y = spots[int(rng.integers(len(spots)))]
    theta = float(rng.uniform(-math.pi, math.pi))
    return [round(x, 4), round(y, 4), round(theta, 4)]


def _valid_rooms(scene: SceneSpec, category: str) -> set[str]:
    """Rooms holding a receptacle valid for `category` (the floor counts for floor objects)."""
    kinds = set(placeable_kinds(category))
    rooms = scene_rooms(scene)
    if "floor" in kinds:
        return {r.name for r in rooms}
    return {room_at(rooms, *f.xy).name for f in scene.furniture if f.kind in kinds}


def make_house_episodes(*, houses: int, per_house: int, split: str = "test", seed: int = 0,
                        rooms=HOUSE_ROOMS, dataset: DatasetConfig | None = None,
                        categories=ESP_CATEGORIES) -> EpisodeSet:
    """`per_house` episodes in each of `houses` houses built on the scene seeds of the
    dataset's `split` (house sizes cycled through `rooms`); categories cycled through those
    feasible in the house, every other one among those some room of the house holds no
    receptacle for; each start in a room with no valid receptacle where the house has one
    (else in any room), drawn from its free floor."""
    dataset = dataset or DatasetConfig()
    categories = [check_object_category(c) for c in categories]
    rooms = [int(n) for n in rooms]
    expect(seed >= 0, "seed", seed, ">= 0 (numpy seeds are non-negative)")
    expect(bool(rooms) and all(2 <= n <= MAX_ROOMS for n in rooms), "rooms", rooms,
           f"house sizes in 2..{MAX_ROOMS}")
    if houses < 1 or per_house < 1:
        raise ConfigError(f"need at least one house and one episode per house, got "
                          f"houses={houses}, per_house={per_house}")
    rng = np.random.default_rng([seed, 13])
    ids = _split_ids(dataset, split, rng)
    episodes, used = [], 0
    for house_id in ids:
        if used == houses:
            break
        n_rooms = rooms[used % len(rooms)]
        seed_i = scene_seed(dataset, house_id)
        house = sample_house(seed_i, n_rooms)
        feasible = feasible_categories(house, categories)
        far_capable = [c for c in feasible if set(r.name for r in house.rooms)
                       - _valid_rooms(house, c)]
        if not far_capable:
            continue
        used += 1
        # Every other episode (the first included) has a category the house can start far
        # from, so at least half of them start in a room without a valid receptacle.
        order = [far_capable[k // 2 % len(far_capable)] if k % 2 == 0
                 else feasible[k // 2 % len(feasible)] for k in range(per_house)]
        for k, category in enumerate(order):
            without, _ = episode_scene(Episode(scene_id=house_id, scene_seed=seed_i,
                                               room_type=HOUSE, category=category,
                                               house_rooms=n_rooms))
            valid = _valid_rooms(without, category)
            far = [r.name for r in without.rooms if r.name not in valid]
            start_rooms = far or [r.name for r in without.rooms]
            room = start_rooms[int(rng.integers(len(start_rooms)))]
            spots = free_spots(without, clearance=START_CLEARANCE, room=room)
            if not spots:
                continue
            episodes.append(Episode(
                episode_id=f"h{n_rooms}-{house_id:06d}-{k:02d}-{category.replace(' ', '_')}",
                scene_id=house_id, scene_seed=seed_i, room_type=HOUSE, category=category,
                start=_start_pose(rng, spots), house_rooms=n_rooms, start_room=room,
                far_start=bool(far)))
    if used < houses:
        raise ConfigError(f"the {split!r} split of the dataset's {dataset.scenes} scenes "
                          f"gives only {used} usable houses; asked for {houses}")
    return EpisodeSet(dataset_seed=dataset.seed, dataset_scenes=dataset.scenes, split=split,
                      episodes=episodes)


def save_episodes(episodes: EpisodeSet, path) -> Path:
    return atomic_write_text(path, yaml_dump_typed(episodes))


def load_episodes(path) -> EpisodeSet:
    """The episodes in a YAML file, checked (errors name the file and the field)."""
    return load_typed_yaml(path, EpisodeSet, "episodes file")
