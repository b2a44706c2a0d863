"""Which annotation class names mean which of our categories.

COCO's 80 instance classes cover six of our nine objects and three receptacles; the other
names are the usual spellings of LVIS / Objects365 / open-vocabulary detector outputs, so an
annotation file from any of them maps too. Names are compared lower-case with "_" and "-"
read as spaces and a COCO-stuff "-merged" / "-stuff" suffix dropped.

Deliberate choices: COCO "clock" is mostly wall clocks but is the only clock class, so it
becomes "alarm clock"; a bare "lamp" becomes "table lamp" (the paper lists Lamp and Table
Lamp side by side); COCO "chair" is left unmapped, because most COCO chairs are dining or
office chairs, not the armchairs our tables accept as receptacles.
"""

OBJECT_NAMES: dict[str, str] = {
    # COCO instance classes
    "potted plant": "potted plant",
    "book": "book",
    "vase": "vase",
    "clock": "alarm clock",
    "laptop": "laptop",
    "toaster": "toaster",
    # other vocabularies
    "pottedplant": "potted plant",
    "houseplant": "potted plant",
    "cushion": "cushion",
    "pillow": "cushion",
    "throw pillow": "cushion",
    "alarm clock": "alarm clock",
    "table lamp": "table lamp",
    "desk lamp": "table lamp",
    "lamp": "table lamp",
    "trash can": "trash can",
    "trashcan": "trash can",
    "garbage can": "trash can",
    "wastebasket": "trash can",
    "waste bin": "trash can",
}

RECEPTACLE_NAMES: dict[str, str] = {
    # COCO instance classes
    "couch": "couch",
    "bed": "bed",
    "dining table": "table",
    # COCO-stuff and other vocabularies
    "sofa": "couch",
    "armchair": "armchair",
    "table": "table",
    "desk": "desk",
    "coffee table": "coffee table",
    "shelf": "shelves",
    "shelves": "shelves",
    "bookshelf": "shelves",
    "bookcase": "shelves",
    "counter": "kitchen counter",
    "countertop": "kitchen counter",
    "kitchen counter": "kitchen counter",
    "chest of drawers": "chest of drawers",
    "dresser": "chest of drawers",
    "nightstand": "bedside table",
    "bedside table": "bedside table",
}

def normalise(name: str) -> str:
    key = " ".join(str(name).lower().replace("_", " ").replace("-", " ").split())
    for suffix in (" merged", " stuff"):
        key = key.removesuffix(suffix)
    return key


def map_name(name: str) -> str | None:
    """Our object or receptacle category for an annotation class name; None if neither."""
    key = normalise(name)
    return OBJECT_NAMES.get(key) or RECEPTACLE_NAMES.get(key)
