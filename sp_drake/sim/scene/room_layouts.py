"""What each room type contains: room size, furniture with how it is arranged, objects.

Data, not code: the sampler reads these tables. `where` is "wall" (back against a wall),
"centre" (free-standing), "front_of:<kind>" (in front of that piece, e.g. a coffee table
before the couch) or "beside:<kind>" (at a side of it, backs flush, e.g. bedside tables).
"""

from dataclasses import dataclass


@dataclass(frozen=True)
class FurnitureSlot:
    kind: str
    count: tuple[int, int]  # inclusive range
    where: str = "wall"


@dataclass(frozen=True)
class RoomLayout:
    width: tuple[float, float]
    depth: tuple[float, float]
    furniture: tuple[FurnitureSlot, ...]
    objects: dict[str, tuple[int, int]]  # category -> inclusive instance-count range


ROOM_LAYOUTS: dict[str, RoomLayout] = {
    "living_room": RoomLayout(
        width=(5.0, 6.5), depth=(4.2, 5.5),
        furniture=(
            FurnitureSlot("couch", (1, 1)),
            FurnitureSlot("coffee table", (1, 1), "front_of:couch"),
            FurnitureSlot("bedside table", (0, 1), "beside:couch"),
            FurnitureSlot("armchair", (1, 2)),
            FurnitureSlot("shelves", (0, 1)),
            FurnitureSlot("chest of drawers", (0, 1)),
            FurnitureSlot("table", (0, 1), "centre"),
        ),
        objects={"cushion": (1, 4), "book": (1, 4), "vase": (0, 2), "potted plant": (0, 2),
                 "table lamp": (0, 1), "laptop": (0, 1), "alarm clock": (0, 1),
                 "trash can": (0, 1)},
    ),
    "bedroom": RoomLayout(
        width=(4.0, 5.5), depth=(3.8, 5.0),
        furniture=(
            FurnitureSlot("bed", (1, 1)),
            FurnitureSlot("bedside table", (1, 2), "beside:bed"),
            FurnitureSlot("chest of drawers", (0, 1)),
            FurnitureSlot("desk", (0, 1)),
            FurnitureSlot("armchair", (0, 1)),
            FurnitureSlot("shelves", (0, 1)),
        ),
        objects={"cushion": (1, 3), "table lamp": (1, 2), "alarm clock": (1, 1),
                 "book": (0, 3), "laptop": (0, 1), "vase": (0, 1), "potted plant": (0, 1),
                 "trash can": (0, 1)},
    ),
    "kitchen": RoomLayout(
        width=(4.0, 5.5), depth=(3.5, 4.8),
        furniture=(
            FurnitureSlot("kitchen counter", (1, 3)),
            FurnitureSlot("table", (0, 1), "centre"),
            FurnitureSlot("shelves", (0, 1)),
        ),
        objects={"toaster": (1, 2), "potted plant": (0, 2), "vase": (0, 2), "book": (0, 2),
                 "laptop": (0, 1), "alarm clock": (0, 1), "trash can": (1, 1)},
    ),
    "office": RoomLayout(
        width=(4.0, 5.5), depth=(3.5, 4.8),
        furniture=(
            FurnitureSlot("desk", (1, 2)),
            FurnitureSlot("shelves", (1, 2)),
            FurnitureSlot("chest of drawers", (0, 1)),
            FurnitureSlot("armchair", (0, 1)),
            FurnitureSlot("coffee table", (0, 1), "centre"),
            FurnitureSlot("table", (0, 1), "centre"),
        ),
        objects={"laptop": (1, 2), "book": (1, 5), "potted plant": (0, 2), "vase": (0, 1),
                 "alarm clock": (0, 1), "table lamp": (0, 1), "cushion": (0, 1),
                 "trash can": (1, 1)},
    ),
    # A corridor of a house: its width is the house's, its depth what the Stretch needs to
    # pass furniture along one wall; only shallow pieces, each other room opens onto it.
    "hall": RoomLayout(
        width=(4.0, 12.0), depth=(1.5, 1.8),
        furniture=(
            FurnitureSlot("shelves", (0, 1)),
            FurnitureSlot("chest of drawers", (0, 1)),
        ),
        objects={"vase": (0, 1), "potted plant": (0, 1), "book": (0, 2)},
    ),
}
