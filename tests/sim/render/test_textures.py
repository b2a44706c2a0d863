"""Procedural textures, their UV meshes, and textured parts in the VTK renderer."""

import os
import subprocess
import sys
import time

import cv2
import numpy as np
import pytest
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    ReadObjToTriangleSurfaceMesh,
    RenderCameraCore,
    RenderEngineVtkParams,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from sp_drake.errors import SceneError
from sp_drake.sim.models.materials import FLAT, MATERIAL_TILE_M, MATERIALS
from sp_drake.sim.models.parts import Part, add_parts
from sp_drake.sim.render import textures, uv_meshes
from sp_drake.sim.render.cameras import CameraSpec, look_at
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.scene_spec import RoomSpec, SceneSpec

TEXTURED = [m for m in MATERIALS if m != FLAT]
CURVED_LABEL_TOLERANCE = 0.002  # fraction of pixels a tessellated silhouette may move


@pytest.fixture(autouse=True)
def cache(tmp_path, monkeypatch):
    """A fresh cache folder and empty in-process memos for every test."""
    monkeypatch.setenv("SP_DRAKE_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(textures, "_MEMO", {})
    monkeypatch.setattr(uv_meshes, "_MEMO", {})
    return tmp_path / "cache"


@pytest.mark.parametrize("material", TEXTURED)
def test_texture_is_seeded_and_keeps_the_base_colour(material):
    for color in [(0.2, 0.3, 0.7), (0.9, 0.88, 0.84)]:
        image = textures.texture_image(material, color, seed=1, size=32)
        assert image.shape == (32, 32, 3) and image.dtype == np.uint8
        assert np.array_equal(image, textures.texture_image(material, color, 1, size=32))
        assert not np.array_equal(image, textures.texture_image(material, color, 2, size=32))
        assert image.std() > 0.5  # a pattern, not a flat colour
        mean = image.reshape(-1, 3).mean(axis=0) / 255.0
        assert np.abs(mean - color).max() < 0.03


@pytest.mark.parametrize("material, color, size", [
    ("flat", (0.5, 0.5, 0.5), 32), ("velvet", (0.5, 0.5, 0.5), 32),
    ("wood", (0.5, 1.5, 0.5), 32), ("wood", (0.5, 0.5), 32), ("wood", (0.5, 0.5, 0.5), 3)])
def test_bad_texture_request_raises(material, color, size):
    with pytest.raises(SceneError):
        textures.texture_image(material, color, 0, size=size)


def test_texture_cache_is_reused(cache, monkeypatch):
    path = textures.texture_path("wood", (0.6, 0.4, 0.2), 3, size=32)
    assert path.parent == cache / "textures"
    assert np.array_equal(cv2.imread(str(path))[..., ::-1],
                          textures.texture_image("wood", (0.6, 0.4, 0.2), 3, size=32))
    stamp = path.stat().st_mtime_ns
    monkeypatch.setattr(textures, "_MEMO", {})

    def no_generation(*args, **kwargs):
        raise AssertionError("a cached texture was generated again")

    monkeypatch.setattr(textures, "texture_image", no_generation)
    assert textures.texture_path("wood", (0.6, 0.4, 0.2), 3, size=32) == path
    assert path.stat().st_mtime_ns == stamp


def test_two_processes_building_one_texture_leave_one_valid_file(cache):
    start = time.time() + 2.0  # both wait for the same instant, then write
    code = ("import sys, time\n"
            "from sp_drake.sim.render.textures import texture_path\n"
            f"time.sleep(max(0.0, {start!r} - time.time()))\n"
            "print(texture_path('stone', (0.5, 0.5, 0.52), 7, size=64))\n")
    env = dict(os.environ, SP_DRAKE_CACHE=str(cache))
    procs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE,
                              text=True) for _ in range(2)]
    paths = {p.communicate(timeout=120)[0].strip() for p in procs}
    assert all(p.returncode == 0 for p in procs)
    files = sorted((cache / "textures").iterdir())
    assert len(paths) == 1 and [str(f) for f in files] == list(paths)
    assert np.array_equal(cv2.imread(str(files[0]))[..., ::-1],
                          textures.texture_image("stone", (0.5, 0.5, 0.52), 7, size=64))


@pytest.mark.parametrize("shape, size", [("box", (3.0, 0.1, 2.0)), ("cylinder", (0.3, 0.6)),
                                         ("sphere", (0.2,)), ("ellipsoid", (0.3, 0.15, 0.1))])
def test_uv_mesh_has_normals_physical_uvs_and_loads_in_drake(shape, size):
    tile = 0.25
    path = uv_meshes.uv_mesh_path(shape, size, tile)
    assert uv_meshes.uv_mesh_path(shape, size, tile) == path
    lines = path.read_text().splitlines()
    v = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("v ")])
    vn = [ln for ln in lines if ln.startswith("vn ")]
    vt = np.array([[float(x) for x in ln.split()[1:]] for ln in lines if ln.startswith("vt ")])
    faces = np.array([[int(k.split("/")[0]) - 1 for k in ln.split()[1:]]
                      for ln in lines if ln.startswith("f ")])
    assert len(vn) == len(v) == len(vt) and faces.max() < len(v)
    assert vt.min() >= -1e-6 and vt.max() <= 1 + 1e-6  # the renderer clamps, never repeats
    # One texture repeat covers tile x tile metres everywhere: uv area x tile^2 = area.
    a, b, c = v[faces[:, 0]], v[faces[:, 1]], v[faces[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    ta, tb, tc = vt[faces[:, 0]], vt[faces[:, 1]], vt[faces[:, 2]]
    e1, e2 = tb - ta, tc - ta
    uv_area = 0.5 * np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) * tile**2
    if shape != "ellipsoid":  # lat-long on a sphere stretches u by 1 / sin(latitude)
        ratio = np.pi / 2 if shape == "sphere" else 1.0
        assert uv_area.sum() == pytest.approx(ratio * area.sum(), rel=0.01)
    mesh = ReadObjToTriangleSurfaceMesh(str(path))
    if shape == "box":
        half = np.array(size) / 2
    elif shape == "cylinder":
        half = np.array([size[0], size[0], size[1] / 2])
    else:
        half = np.broadcast_to(np.array(size), 3)
    vertices = np.array([mesh.vertex(i) for i in range(mesh.num_vertices())])
    assert np.abs(vertices).max(axis=0) == pytest.approx(half, abs=1e-4)


def test_uv_mesh_rejects_bad_shapes():
    for shape, size in [("cone", (1.0,)), ("box", (1.0, 1.0)), ("sphere", (-1.0,))]:
        with pytest.raises(SceneError):
            uv_meshes.uv_mesh_path(shape, size, 0.5)


def _parts(textured: bool, *, curved: bool) -> list[Part]:
    def material(name):
        return name if textured else FLAT

    parts = [Part("box", (2.0, 2.0, 0.05), (0.0, 0.0, -0.025), rgba=(0.6, 0.45, 0.3, 1.0),
                  material=material("wood")),
             Part("box", (0.4, 0.3, 0.5), (-0.5, -0.5, 0.25), rgba=(0.5, 0.5, 0.5, 1.0),
                  material=material("stone"))]
    if curved:
        parts += [Part("cylinder", (0.3, 0.6), (0.6, -0.3, 0.3), rgba=(0.2, 0.3, 0.7, 1.0),
                       material=material("fabric")),
                  Part("sphere", (0.2,), (-0.4, 0.2, 0.4), rgba=(0.8, 0.2, 0.2, 1.0),
                       material=material("ceramic")),
                  Part("ellipsoid", (0.3, 0.15, 0.1), (0.2, 0.5, 0.2), rgba=(0.2, 0.5, 0.15, 1.0),
                       material=material("foliage"))]
    return parts


def _render_parts(parts: list[Part], eye) -> tuple[np.ndarray, np.ndarray]:
    """(rgb, labels) of `parts`, each its own label 10, 11, ..., at 160 x 120."""
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    for i, part in enumerate(parts):
        add_parts(plant, plant.world_body(), [part], label=10 + i, name=f"part{i}",
                  texture_seed=i)
    plant.Finalize()
    core = RenderCameraCore("vtk", CameraInfo(160, 120, np.pi / 3), ClippingRange(0.05, 20.0),
                            RigidTransform())
    sensor = builder.AddSystem(RgbdSensor(
        SceneGraph.world_frame_id(), look_at(eye, [0.0, 0.0, 0.3]),
        ColorRenderCamera(core, False), DepthRenderCamera(core, DepthRange(0.05, 20.0))))
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    diagram = builder.Build()
    context = sensor.GetMyContextFromRoot(diagram.CreateDefaultContext())
    rgb = sensor.color_image_output_port().Eval(context).data[..., :3].copy()
    labels = sensor.label_image_output_port().Eval(context).data[..., 0].copy()
    return rgb, labels


EYES = [(1.0, -1.0, 0.8), (0.5, 0.9, 1.2), (-1.2, 0.3, 0.5)]


@pytest.mark.parametrize("eye", EYES)
def test_textures_leave_box_labels_identical(eye):
    _, flat = _render_parts(_parts(False, curved=False), eye)
    _, textured = _render_parts(_parts(True, curved=False), eye)
    assert np.array_equal(flat, textured)


@pytest.mark.parametrize("eye", EYES)
def test_textures_move_curved_silhouettes_by_a_few_pixels_only(eye):
    _, flat = _render_parts(_parts(False, curved=True), eye)
    _, textured = _render_parts(_parts(True, curved=True), eye)
    assert set(np.unique(flat)) == set(np.unique(textured))
    assert (flat != textured).mean() <= CURVED_LABEL_TOLERANCE


def _floor_view(floor_material: str) -> np.ndarray:
    """Floor pixels (N, 3) of an empty room seen from above by a 64 x 48 camera."""
    scene = SceneSpec(room_type="kitchen",
                      room=RoomSpec(width=3.0, depth=3.0, floor_material=floor_material))
    renderer = SceneRenderer(scene, camera=CameraSpec(width=64, height=48, fov_y_deg=60))
    frame = renderer.render(look_at([1.5, 1.2, 1.6], [1.5, 1.8, 0.0]))
    floor = frame.labels == frame.labels[40, 32]
    assert floor.mean() > 0.5
    return frame.rgb, floor


def test_a_wood_floor_renders_textured_and_a_flat_one_plain():
    def roughness(rgb, mask):
        """Mean absolute difference of adjacent floor pixels: shading is smooth, a texture
        is not."""
        grey = rgb.astype(float).mean(axis=2)
        across = np.abs(np.diff(grey, axis=1))[mask[:, 1:] & mask[:, :-1]]
        down = np.abs(np.diff(grey, axis=0))[mask[1:] & mask[:-1]]
        return np.concatenate([across, down]).mean()

    flat = roughness(*_floor_view(FLAT))
    wood = roughness(*_floor_view("wood"))
    assert flat < 1.0
    assert wood > 4.0 * max(flat, 0.5)


def test_every_material_has_a_tile_size():
    assert set(TEXTURED) == set(textures._GENERATORS)
    assert all(MATERIAL_TILE_M[m] > 0 for m in TEXTURED)
