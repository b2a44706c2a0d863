"""The parametric `Model` a scene entry stands for: its kind, size, colours, materials and
shape variant, in one place, so the builder, the checks, the sampler and the judge agree."""

from sp_drake.sim.models.furniture import build_receptacle
from sp_drake.sim.models.objects import build_object
from sp_drake.sim.models.parts import Model
from sp_drake.sim.scene.scene_spec import FurnitureSpec, ObjectSpec


def receptacle_model(f: FurnitureSpec) -> Model:
    return build_receptacle(f.kind, tuple(f.size), tuple(f.color), tuple(f.accent),
                            variant=f.variant, material=f.material,
                            accent_material=f.accent_material)


def object_model(o: ObjectSpec) -> Model:
    return build_object(o.category, tuple(o.size), tuple(o.color), tuple(o.accent),
                        variant=o.variant, material=o.material,
                        accent_material=o.accent_material)
