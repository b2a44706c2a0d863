"""Where an object naturally goes on a receptacle: the convention table, in code.

Each (object, receptacle) pair names the surfaces it uses and a list of *anchors* in
surface-normalised coordinates: u in [-1, 1] across the width (left to right seen from the
front), v in [-1, 1] front (-1) to back (+1). An anchor at u = -1 puts the object as far
left as it fits. Anchors are tried in order and an anchor already taken by an instance of
the same category is skipped, so placement depends on context: the first two cushions on a
couch go against the backrest at the arms, the third one in the middle. `row` rules (books
upright on a shelf) stand the next instance beside the previous one.

| object       | receptacle       | surfaces        | where                                 | facing |
|--------------|------------------|-----------------|---------------------------------------|--------|
| cushion      | couch            | seat            | at the backrest: left arm, right arm, middle | along |
| cushion      | armchair         | seat            | against the backrest, centred         | along  |
| cushion      | bed              | mattress        | at the headboard, left/right, middle  | along  |
| potted plant | coffee table     | top             | centre                                | random |
| potted plant | table            | top             | centre                                | random |
| potted plant | chest of drawers | top             | a back corner                         | random |
| potted plant | shelves          | top, shelf_*    | an end of the board                   | random |
| potted plant | kitchen counter  | top             | a back corner                         | random |
| book         | shelves          | shelf_*         | upright, in a row from the left end   | front  |
| book         | coffee table     | top             | flat, off-centre                      | random |
| book         | table            | top             | flat, near an edge                    | random |
| book         | couch            | seat            | flat, on the seat                     | random |
| vase         | coffee table     | top             | centre                                | random |
| vase         | table            | top             | centre                                | random |
| vase         | chest of drawers | top             | middle, towards the back              | random |
| vase         | shelves          | top, shelf_*    | middle of the board                   | random |
| vase         | kitchen counter  | top             | a back corner                         | random |
| alarm clock  | bedside table    | top             | front middle                          | front  |
| alarm clock  | table            | top             | near a side                           | front  |
| alarm clock  | chest of drawers | top             | a front corner                        | front  |
| laptop       | desk             | top             | near the front edge, centred          | front  |
| laptop       | table            | top             | near the front edge                   | front  |
| laptop       | coffee table     | top             | middle                                | front  |
| laptop       | bed              | mattress        | middle                                | random |
| table lamp   | bedside table    | top             | at the back                           | front  |
| table lamp   | chest of drawers | top             | a back corner                         | front  |
| toaster      | kitchen counter  | top             | against the backsplash                | front  |
| trash can    | floor            | -               | room corner or beside desk/counter/bed | random |

"along" = aligned with the receptacle, with a few degrees of jitter; "front" = facing the
receptacle's front; "random" = any yaw.
"""

from dataclasses import dataclass

@dataclass(frozen=True)
class PlacementRule:
    surfaces: tuple[str, ...]  # surface names; a trailing "*" matches a prefix
    anchors: tuple[tuple[float, float], ...]
    jitter: float = 0.05  # normalised u/v jitter around an anchor
    facing: str = "along"  # "along", "front" or "random"
    yaw_jitter_deg: float = 8.0
    upright_book: bool = False  # a book standing on its edge (only for books)
    row: bool = False  # next instance stands beside the previous one

    def matches(self, surface_name: str) -> bool:
        return any(surface_name.startswith(s[:-1]) if s.endswith("*") else surface_name == s
                   for s in self.surfaces)


_CENTRE = ((0.0, 0.0),)
_BACK_CORNERS = ((-1.0, 1.0), (1.0, 1.0))

RULES: dict[tuple[str, str], PlacementRule] = {
    ("cushion", "couch"): PlacementRule(("seat",), ((-1, 1), (1, 1), (0, 1), (-0.5, 1), (0.5, 1)),
                                        jitter=0.03, facing="along", yaw_jitter_deg=10),
    ("cushion", "armchair"): PlacementRule(("seat",), ((0, 1),), jitter=0.05),
    ("cushion", "bed"): PlacementRule(("mattress",), ((-0.5, 1), (0.5, 1), (0, 1)), jitter=0.05),
    ("potted plant", "coffee table"): PlacementRule(("top",), _CENTRE, jitter=0.2,
                                                    facing="random"),
    ("potted plant", "table"): PlacementRule(("top",), _CENTRE, jitter=0.2, facing="random"),
    ("potted plant", "chest of drawers"): PlacementRule(("top",), _BACK_CORNERS, jitter=0.05,
                                                        facing="random"),
    ("potted plant", "shelves"): PlacementRule(("top", "shelf_*"), ((-1, 0), (1, 0)),
                                               jitter=0.05, facing="random"),
    ("potted plant", "kitchen counter"): PlacementRule(("top",), _BACK_CORNERS, jitter=0.05,
                                                       facing="random"),
    ("book", "shelves"): PlacementRule(("shelf_*",), ((-1, 0.6),), jitter=0.0, facing="front",
                                       yaw_jitter_deg=2, upright_book=True, row=True),
    ("book", "coffee table"): PlacementRule(("top",), ((0.5, -0.3), (-0.5, 0.3)), jitter=0.3,
                                            facing="random"),
    ("book", "table"): PlacementRule(("top",), ((0.6, -0.6), (-0.6, 0.6)), jitter=0.2,
                                     facing="random"),
    ("book", "couch"): PlacementRule(("seat",), ((0.4, -0.2), (-0.4, -0.2)), jitter=0.2,
                                     facing="random"),
    ("vase", "coffee table"): PlacementRule(("top",), _CENTRE, jitter=0.1, facing="random"),
    ("vase", "table"): PlacementRule(("top",), _CENTRE, jitter=0.1, facing="random"),
    ("vase", "chest of drawers"): PlacementRule(("top",), ((0, 0.5),), jitter=0.15,
                                                facing="random"),
    ("vase", "shelves"): PlacementRule(("top", "shelf_*"), _CENTRE, jitter=0.2, facing="random"),
    ("vase", "kitchen counter"): PlacementRule(("top",), _BACK_CORNERS, jitter=0.05,
                                               facing="random"),
    ("alarm clock", "bedside table"): PlacementRule(("top",), ((0, -0.4),), jitter=0.1,
                                                    facing="front", yaw_jitter_deg=15),
    ("alarm clock", "table"): PlacementRule(("top",), ((-0.8, 0.0), (0.8, 0.0)), jitter=0.1,
                                            facing="front", yaw_jitter_deg=20),
    ("alarm clock", "chest of drawers"): PlacementRule(("top",), ((-0.9, -0.5), (0.9, -0.5)),
                                                       jitter=0.05, facing="front",
                                                       yaw_jitter_deg=15),
    ("laptop", "desk"): PlacementRule(("top",), ((0, -0.7),), jitter=0.15, facing="front",
                                      yaw_jitter_deg=8),
    ("laptop", "table"): PlacementRule(("top",), ((0, -0.8), (-0.5, -0.8), (0.5, -0.8)),
                                       jitter=0.1, facing="front", yaw_jitter_deg=10),
    ("laptop", "coffee table"): PlacementRule(("top",), _CENTRE, jitter=0.2, facing="front",
                                              yaw_jitter_deg=15),
    ("laptop", "bed"): PlacementRule(("mattress",), ((0, -0.2),), jitter=0.3, facing="random"),
    ("table lamp", "bedside table"): PlacementRule(("top",), ((0, 1),), jitter=0.1,
                                                   facing="front"),
    ("table lamp", "chest of drawers"): PlacementRule(("top",), _BACK_CORNERS, jitter=0.03,
                                                      facing="front"),
    ("toaster", "kitchen counter"): PlacementRule(("top",), ((-0.5, 1), (0.5, 1), (0, 1)),
                                                  jitter=0.25, facing="front",
                                                  yaw_jitter_deg=5),
}

# Furniture kinds a trash can likes to stand beside; else a room corner.
TRASH_CAN_NEIGHBOURS = ("desk", "kitchen counter", "bed", "couch")


def rule_for(category: str, receptacle: str) -> PlacementRule:
    return RULES[(category, receptacle)]
