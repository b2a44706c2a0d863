"""A scene's `LightingSpec` as the VTK render engine's parameters.

An empty light list gives the version 1 look (a sun from above plus a headlight). Otherwise
the scene's lamps are world-frame point or spot lights, and the fill is weak directional
lights slanting down from the four diagonals, so every wall, whichever way it faces, gets
some light, plus one shining straight up for the light the floor throws back onto
undersides (shelves, table tops). It is all one pass: shadows and ambient occlusion cost
more than they give here (see benchmarks/lighting.py).
"""

from pydrake.geometry import LightParameter, RenderEngineVtkParams, Rgba

from sp_drake.sim.scene.lighting import LightingSpec

CLEAR_COLOR = [0.9, 0.9, 0.9]
_FILL_DIRECTIONS = [[sx, sy, -1.0] for sx in (1.0, -1.0) for sy in (1.0, -1.0)]
BOUNCE = 1.5  # the up-light's intensity, in units of the fill


def legacy_params() -> RenderEngineVtkParams:
    """Headless VTK (the GL engine does not run without a display): a sun-like light from
    above so top faces read brighter than sides, plus a headlight so walls facing the
    camera are not dark."""
    return RenderEngineVtkParams(
        default_clear_color=CLEAR_COLOR,
        lights=[
            LightParameter(type="directional", frame="world", direction=[0.3, 0.2, -1.0],
                           intensity=0.7),
            LightParameter(type="directional", frame="camera", direction=[0.0, 0.0, 1.0],
                           intensity=0.65),
        ])


def render_params(lighting: LightingSpec) -> RenderEngineVtkParams:
    """The render engine parameters for `lighting` (the legacy look when it has no lights)."""
    if not lighting.lights:
        return legacy_params()
    lights = [LightParameter(type=light.type, frame="world", position=light.position,
                             direction=light.direction, color=Rgba(*light.color, 1.0),
                             intensity=light.intensity,
                             attenuation_values=light.attenuation,
                             cone_angle=light.cone_angle_deg if light.type == "spot" else 0.0)
              for light in lighting.lights]
    if lighting.fill > 0:
        lights += [LightParameter(type="directional", frame="world", direction=d,
                                  intensity=lighting.fill) for d in _FILL_DIRECTIONS]
        lights.append(LightParameter(type="directional", frame="world", direction=[0, 0, 1.0],
                                     intensity=BOUNCE * lighting.fill))
    return RenderEngineVtkParams(default_clear_color=CLEAR_COLOR, lights=lights)
