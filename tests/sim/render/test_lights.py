"""Indoor lighting: colour temperature, validation, per-scene sampling, the VTK lights and
that walls facing away from the old sun are lit."""

from dataclasses import replace

import numpy as np
import pytest
from pydrake.geometry import LightParameter, RenderEngineVtkParams

from sp_drake.errors import SceneError
from sp_drake.sim.render.cameras import CameraSpec, look_at
from sp_drake.sim.render.lights import render_params
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.lighting import (CEILING_GAP, LightingSpec, LightSpec, kelvin_to_rgb,
                                         sample_lighting, validate_lighting)
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_spec import RoomSpec, SceneSpec
from sp_drake.sim.truth.labels import category_mask

ROOM = RoomSpec(width=3.0, depth=3.0)


def test_warm_light_is_redder_than_cool_light():
    warm, cool = kelvin_to_rgb(2700), kelvin_to_rgb(5000)
    assert warm[0] / warm[2] > cool[0] / cool[2] > 1.0
    assert all(0.0 <= c <= 1.0 for c in warm + cool)
    assert kelvin_to_rgb(6500) == [1.0, 1.0, 1.0]
    with pytest.raises(SceneError, match="colour temperature"):
        kelvin_to_rgb(100)


@pytest.mark.parametrize("field, value", [
    ("type", "area"),
    ("position", [1.0, float("nan"), 2.0]),
    ("position", [1.0, 9.0, 2.0]),
    ("color", [1.2, 1.0, 1.0]),
    ("intensity", -0.5),
    ("attenuation", [0.0, 0.0, 0.0]),
    ("attenuation", [1.0, -0.1, 0.0]),
    ("cone_angle_deg", 0.0),
    ("cone_angle_deg", 95.0),
    ("direction", [0.0, 0.0, 0.0]),
])
def test_validation_names_the_light_and_field(field, value):
    bad = replace(LightSpec(type="spot", position=[1.0, 1.0, 2.5]), **{field: value})
    lighting = LightingSpec(lights=[LightSpec(position=[1.0, 1.0, 2.5]), bad])
    with pytest.raises(SceneError, match=rf"lighting\.lights\[1\]\.{field}"):
        validate_lighting(lighting, ROOM)


def test_sampled_lighting_is_per_seed_and_apart_from_the_layout():
    a, b = sample_scene(3, "bedroom"), sample_scene(3, "bedroom")
    assert a.lighting == b.lighting
    assert sample_scene(4, "bedroom").lighting != a.lighting
    rng = np.random.default_rng(np.random.SeedSequence([3, 1]))
    assert sample_lighting(rng, a.room, a.furniture) == a.lighting
    for light in a.lighting.lights:
        assert light.position[2] == pytest.approx(a.room.height - CEILING_GAP)
        assert 0 < light.position[0] < a.room.width and 0 < light.position[1] < a.room.depth
    counts = {len(sample_lighting(np.random.default_rng(s), RoomSpec(width=w, depth=w), []).lights)
              for s, w in enumerate((2.5, 4.0, 5.0, 6.0))}
    assert counts == {1, 2, 3, 4}


def test_empty_lights_give_exactly_the_version_1_params():
    old = RenderEngineVtkParams(
        default_clear_color=[0.9, 0.9, 0.9],
        lights=[
            LightParameter(type="directional", frame="world", direction=[0.3, 0.2, -1.0],
                           intensity=0.7),
            LightParameter(type="directional", frame="camera", direction=[0.0, 0.0, 1.0],
                           intensity=0.65),
        ])
    assert repr(render_params(LightingSpec())) == repr(old)


def test_lamps_become_world_lights_with_a_fill():
    lighting = sample_lighting(np.random.default_rng(0), ROOM, [])
    params = render_params(lighting)
    lamps = params.lights[:len(lighting.lights)]
    assert [p.type for p in lamps] == [light.type for light in lighting.lights]
    assert all(p.frame == "world" for p in params.lights)
    assert list(lamps[0].attenuation_values) == lighting.lights[0].attenuation
    assert len(params.lights) > len(lamps)
    assert render_params(replace(lighting, fill=0.0)).lights[len(lamps):] == []


def _wall_luminance(lighting: LightingSpec) -> np.ndarray:
    """Wall luminance (0-255) seen from two corners: one view has walls the old sun leaves
    unlit at a grazing angle to the headlight."""
    renderer = SceneRenderer(SceneSpec(room=ROOM, lighting=lighting),
                             camera=CameraSpec(width=64, height=48, fov_y_deg=70.0))
    out = []
    for eye, target in (([2.6, 2.6, 1.3], [0.0, 0.0, 1.0]), ([2.6, 0.4, 1.3], [0.0, 0.4, 0.9])):
        frame = renderer.render(look_at(eye, target))
        lum = frame.rgb.astype(float) @ [0.299, 0.587, 0.114]
        out.append(lum[category_mask(frame.labels, ["wall"])])
    return np.concatenate(out)


@pytest.mark.parametrize("lamp", ["point", "spot"])
def test_walls_are_lit_where_the_old_look_leaves_them_dark(lamp):
    lighting = sample_lighting(np.random.default_rng(0), ROOM, [])
    lighting = replace(lighting, lights=[replace(light, type=lamp, cone_angle_deg=70.0)
                                         for light in lighting.lights])
    new = _wall_luminance(lighting)
    assert new.size > 1000 and new.min() >= 40
    assert (_wall_luminance(LightingSpec()) < 15).mean() > 0.1
