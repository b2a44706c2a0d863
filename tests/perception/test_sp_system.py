"""The SP perception and mapping systems with fixed inputs (FixValue) on a real render."""

import numpy as np
import pytest
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator
from pydrake.systems.sensors import ImageDepth32F, ImageLabel16I, ImageRgba8U

from sp_drake.perception.grid import GridSpec
from sp_drake.perception.mapping_system import SPMapping
from sp_drake.perception.semantic_map import MapConfig
from sp_drake.perception.sp_system import SPFrame, SPPerception
from sp_drake.perception.surface_oracle import SurfaceOracle
from sp_drake.sim.render.cameras import CameraSpec, look_at
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.scene_spec import FurnitureSpec, RoomSpec, SceneSpec

W, H = 96, 72
TABLE_HEIGHT = 0.75


@pytest.fixture(scope="module")
def table_view():
    """A table seen from above at an angle in a small room, rendered for real."""
    scene = SceneSpec(room=RoomSpec(width=3.0, depth=3.0),
                      furniture=[FurnitureSpec(name="table_1", kind="table", xy=[1.5, 1.5],
                                               size=[1.0, 0.8, TABLE_HEIGHT])])
    renderer = SceneRenderer(scene, camera=CameraSpec(width=W, height=H, fov_y_deg=60))
    return renderer.render(look_at([1.5, 0.3, 1.6], [1.5, 1.5, TABLE_HEIGHT]))


def _perceive(frame, *, depth=None, self_labels=(), method=None, seconds=0.1):
    system = SPPerception(method=method or SurfaceOracle(), category="vase",
                          intrinsics=frame.intrinsics, period=0.5, self_labels=self_labels)
    context = system.CreateDefaultContext()
    rgba = ImageRgba8U(W, H)
    rgba.mutable_data[..., :3] = frame.rgb
    rgba.mutable_data[..., 3] = 255
    d = ImageDepth32F(W, H)
    d.mutable_data[..., 0] = frame.depth if depth is None else depth
    labels = ImageLabel16I(W, H)
    labels.mutable_data[..., 0] = frame.labels
    system.GetInputPort("rgb_image").FixValue(context, rgba)
    system.GetInputPort("depth_image").FixValue(context, d)
    system.GetInputPort("label_image").FixValue(context, labels)
    system.GetInputPort("camera_pose").FixValue(context, AbstractValue.Make(frame.X_WC))
    Simulator(system, context).AdvanceTo(seconds)
    return system.GetOutputPort("sp_frame").Eval(context)


def test_oracle_frame_marks_the_table_top(table_view):
    frame = _perceive(table_view)
    assert frame.ready and frame.index == 0
    table = table_view.labels == encode_label("table", 1)
    sp = frame.prob > 0.5
    assert sp.sum() > 0.3 * table.sum()  # the top is most of what is seen of the table
    assert not (sp & ~table).any()
    assert np.isfinite(frame.depth[sp]).all()


def test_a_frame_per_period(table_view):
    assert _perceive(table_view, seconds=1.2).index == 2  # t = 0, 0.5, 1.0


def test_nan_depth_gives_a_named_error_not_an_exception(table_view):
    depth = table_view.depth.copy()
    depth[3, 4] = np.nan
    frame = _perceive(table_view, depth=depth)
    assert not frame.ready and frame.error.startswith("nan_depth")
    assert frame.prob is None


def test_failing_method_is_reported(table_view):
    class Broken:
        name = "broken"

        def predict(self, image, category, **context):
            from sp_drake.errors import ImageError
            raise ImageError("no model")

    frame = _perceive(table_view, method=Broken())
    assert frame.error == "sp_method: no model"


def test_self_labels_lose_their_depth(table_view):
    table = encode_label("table", 1)
    frame = _perceive(table_view, self_labels=(table,))
    assert np.isinf(frame.depth[table_view.labels == table]).all()


def test_mapping_puts_the_table_top_on_the_map(table_view):
    frame = _perceive(table_view)
    grid = GridSpec.around((1.5, 1.5), size=4.0, resolution=0.05)
    mapping = SPMapping(grid=grid, config=MapConfig(size=4.0, pixel_stride=1), period=0.5)
    context = mapping.CreateDefaultContext()
    mapping.GetInputPort("sp_frame").FixValue(context, AbstractValue.Make(frame))
    Simulator(mapping, context).AdvanceTo(0.3)  # first update at t = 0.25
    semantic_map = mapping.GetOutputPort("map").Eval(context)
    assert semantic_map.last_frame == 0
    sp = semantic_map.sp_map(min_height=0.5) > 0
    xy = grid.centres(np.argwhere(sp))
    assert len(xy) > 20
    assert np.all(np.abs(xy - [1.5, 1.5]) <= [0.55, 0.45])  # inside the 1.0 x 0.8 top
    assert semantic_map.occupied()[grid.cells((1.5, 1.5))[0], grid.cells((1.5, 1.5))[1]]


def test_mapping_skips_frames_with_errors(table_view):
    grid = GridSpec.around((1.5, 1.5), size=4.0, resolution=0.05)
    mapping = SPMapping(grid=grid, config=MapConfig(size=4.0, pixel_stride=1), period=0.5)
    context = mapping.CreateDefaultContext()
    mapping.GetInputPort("sp_frame").FixValue(
        context, AbstractValue.Make(SPFrame(index=0, error="nan_depth")))
    Simulator(mapping, context).AdvanceTo(0.3)
    semantic_map = mapping.GetOutputPort("map").Eval(context)
    assert semantic_map.last_frame == -1 and not semantic_map.explored().any()
