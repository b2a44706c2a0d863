"""A rendered known scene: masks whose pixel areas match the geometry."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.scene_spec import FurnitureSpec, ObjectSpec, RoomSpec, SceneSpec
from sp_drake.sim.truth.view_ground_truth import render_with_ground_truth

W, D, H = 1.2, 0.8, 0.75  # table
CAMERA_Z = 2.5
TABLE = encode_label("table", 1)
BOOK = encode_label("book", 1)


@pytest.fixture(scope="module")
def renderer():
    scene = SceneSpec(
        room_type="kitchen", room=RoomSpec(width=4.0, depth=4.0),
        furniture=[FurnitureSpec(name="table_1", kind="table", xy=[2.0, 2.0], size=[W, D, H])],
        objects=[ObjectSpec(name="book_1", category="book", xyz=[2.25, 2.0, H],
                            size=[0.2, 0.28, 0.03], support="table_1", surface="top")])
    return SceneRenderer(scene, camera=CameraSpec(width=160, height=120, fov_y_deg=60))


def _top_down() -> RigidTransform:
    R = RotationMatrix(np.array([[1.0, 0, 0], [0, -1, 0], [0, 0, -1]]))
    return RigidTransform(R, [2.0, 2.0, CAMERA_Z])


def test_table_top_area_matches_geometry(renderer):
    k = renderer.intrinsics
    view = render_with_ground_truth(renderer, _top_down(), ["book"])
    truth = view.categories["book"].truth
    distance = CAMERA_Z - H
    expected = (k.fx * W / distance) * (k.fy * D / distance)
    # Seen from above, the object-free table is all top: receptacle == surface pixels.
    assert (truth.receptacles == TABLE).sum() == pytest.approx(expected, rel=0.04)
    assert (truth.surfaces == TABLE).sum() == pytest.approx(expected, rel=0.06)
    book_top = (k.fx * 0.2 / (distance - 0.03)) * (k.fy * 0.28 / (distance - 0.03))
    assert (truth.target == BOOK).sum() == pytest.approx(book_top, rel=0.12)  # 12x16 px
    free = view.categories["book"].frame_free
    assert (free.labels[truth.target > 0] == TABLE).all()  # the book really was removed
    assert np.isfinite(view.frame.depth).all()
    centre = view.frame.depth[k.height // 2, k.width // 2 - 12]  # on the table, off the book
    assert centre == pytest.approx(distance, abs=0.01)


def test_hidden_objects_come_back(renderer):
    X = _top_down()
    renderer.render(X, hidden=["book_1"])
    again = renderer.render(X)
    assert (again.labels == BOOK).sum() > 0
    with pytest.raises(KeyError):
        renderer.render(X, hidden=["no_such_object"])
