"""Object and receptacle categories, and the paper's two object -> receptacle tables.

The tables are copied from the paper as written (including its synonyms such as
"sofa" beside "couch"); `canonical_receptacle` maps those names onto the receptacle
kinds the simulator builds.
"""

from sp_drake.errors import CategoryError

OBJECT_CATEGORIES: tuple[str, ...] = (
    "cushion",
    "potted plant",
    "book",
    "vase",
    "alarm clock",
    "laptop",
    "table lamp",
    "toaster",
    "trash can",
)

# The receptacle kinds the simulator can build (one parametric model each).
RECEPTACLE_CATEGORIES: tuple[str, ...] = (
    "couch",
    "armchair",
    "bed",
    "coffee table",
    "table",
    "desk",
    "chest of drawers",
    "shelves",
    "kitchen counter",
    "bedside table",
)

# Names the paper's tables use for a kind the simulator builds under another name.
RECEPTACLE_SYNONYMS: dict[str, str] = {
    "sofa": "couch",
    "shelf": "shelves",
    "bookshelf": "shelves",
    "nightstand": "bedside table",
    "end table": "bedside table",
}

# Paper's HSSD table: receptacles used for evaluation (RSP / RSR) and, in the
# simulator, the receptacles an object may be sampled on. Trash cans stand on the floor.
EVALUATION_RECEPTACLES: dict[str, tuple[str, ...]] = {
    "cushion": ("couch", "bed", "sofa", "armchair"),
    "potted plant": ("coffee table", "table", "chest of drawers", "shelves", "kitchen counter"),
    "book": ("coffee table", "table", "shelves", "couch", "sofa"),
    "vase": ("coffee table", "table", "chest of drawers", "shelf", "kitchen counter"),
    "alarm clock": ("bedside table", "table", "chest of drawers"),
    "laptop": ("bed", "desk", "coffee table", "table"),
    "table lamp": ("bedside table", "chest of drawers"),
    "toaster": ("kitchen counter",),
    "trash can": (),
}

# Paper's "LLM prior" table for the Prior+Detector baseline; deliberately different.
LLM_PRIOR_RECEPTACLES: dict[str, tuple[str, ...]] = {
    "cushion": ("couch", "bed", "sofa", "armchair", "bench"),
    "potted plant": ("window sill", "table", "chest of drawers", "shelf", "balcony"),
    "book": ("coffee table", "table", "bookshelf", "desk", "nightstand", "bed"),
    "vase": ("coffee table", "table", "shelf", "mantle", "window sill"),
    "alarm clock": ("bedside table", "nightstand", "desk", "shelf"),
    "laptop": ("desk", "table", "workstation"),
    "table lamp": ("desk", "nightstand", "end table", "shelf"),
    "toaster": ("kitchen counter", "shelf", "pantry"),
    "trash can": ("kitchen", "bathroom", "bedroom", "office"),
}

FLOOR_OBJECTS: frozenset[str] = frozenset({"trash can"})

# Common names users type for the nine categories (plurals of both are accepted too).
OBJECT_ALIASES: dict[str, str] = {
    "pillow": "cushion", "throw pillow": "cushion", "sofa cushion": "cushion",
    "couch cushion": "cushion",
    "plant": "potted plant", "houseplant": "potted plant", "house plant": "potted plant",
    "pot plant": "potted plant", "flower pot": "potted plant",
    "novel": "book", "paperback": "book", "hardcover": "book",
    "flower vase": "vase",
    "clock": "alarm clock", "desk clock": "alarm clock", "bedside clock": "alarm clock",
    "notebook computer": "laptop", "laptop computer": "laptop",
    "lamp": "table lamp", "desk lamp": "table lamp", "bedside lamp": "table lamp",
    "toaster oven": "toaster",
    "bin": "trash can", "garbage can": "trash can", "trash bin": "trash can",
    "waste bin": "trash can", "wastebasket": "trash can", "dustbin": "trash can",
    "rubbish bin": "trash can", "garbage bin": "trash can",
}


def check_object_category(name: str) -> str:
    """The category `name` means (case, spacing, plurals and OBJECT_ALIASES forgiven), or
    CategoryError listing what is accepted."""
    key = " ".join(str(name).strip().lower().split())
    for candidate in (key, key[:-1] if key.endswith("s") else None,
                      key[:-2] if key.endswith("es") else None):
        if candidate in OBJECT_CATEGORIES:
            return candidate
        if candidate in OBJECT_ALIASES:
            return OBJECT_ALIASES[candidate]
    raise CategoryError(
        f"unknown object category {name!r}; expected one of: {', '.join(OBJECT_CATEGORIES)}"
        f" (or a synonym: {', '.join(sorted(OBJECT_ALIASES))})")


def canonical_receptacle(name: str) -> str:
    """Map a receptacle name (including the tables' synonyms) to a simulator kind."""
    key = " ".join(str(name).strip().lower().split())
    key = RECEPTACLE_SYNONYMS.get(key, key)
    if key not in RECEPTACLE_CATEGORIES:
        raise CategoryError(
            f"unknown receptacle {name!r}; expected one of: {', '.join(RECEPTACLE_CATEGORIES)}"
        )
    return key


def valid_receptacles(category: str) -> tuple[str, ...]:
    """Simulator receptacle kinds that are valid for `category` (evaluation table)."""
    names = EVALUATION_RECEPTACLES[check_object_category(category)]
    return tuple(dict.fromkeys(canonical_receptacle(n) for n in names))
