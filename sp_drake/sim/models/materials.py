"""The surface materials a part can wear, by name, with the real size of one texture tile.

A part's colour (`Part.rgba`) is the material's base colour; the material says what
pattern the renderer paints over it (`sp_drake.sim.render.textures` draws each one from a
seed). "flat" is a plain colour, the look of scenes written before materials existed.
"""

# name -> metres covered by one repeat of the texture image.
MATERIAL_TILE_M: dict[str, float] = {
    "flat": 1.0,
    "wood": 0.8,  # grain along the texture's u axis
    "fabric": 0.25,  # woven upholstery
    "leather": 0.4,
    "carpet": 0.6,
    "tiles": 0.6,  # 2 x 2 tiles of 0.3 m with grout lines
    "stone": 0.8,  # speckled granite / marble worktops
    "plaster": 1.5,  # painted wall, faint mottling
    "metal": 0.3,  # brushed
    "plastic": 0.5,  # faint grain
    "ceramic": 0.3,  # glazed, soft gloss variation
    "paper": 0.2,  # book pages and covers
    "foliage": 0.3,  # leaves
}
MATERIALS = tuple(MATERIAL_TILE_M)
FLAT = "flat"
