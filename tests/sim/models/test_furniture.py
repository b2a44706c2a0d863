"""Receptacles: shapes inside their box, surfaces on real top faces, things rest on them,
and a rendered couch carries its label."""

import numpy as np
import pytest
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from sp_drake.errors import CategoryError, SceneError, SPError
from sp_drake.sim.models.furniture import RECEPTACLE_PALETTES, RECEPTACLE_SIZE_RANGES, build_receptacle
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.models.objects import OBJECT_SIZE_RANGES, build_object
from sp_drake.sim.models.parts import add_model_body, spatial_inertia
from sp_drake.vocabulary import RECEPTACLE_CATEGORIES
from tests.sim.models.test_objects import FRACTIONS, size_at

SURFACE_NAMES = {"couch": ["seat"], "armchair": ["seat"], "bed": ["mattress"]}


def build(kind, f=0.5):
    color, accent = RECEPTACLE_PALETTES[kind][0]
    return build_receptacle(kind, size_at(RECEPTACLE_SIZE_RANGES[kind], f), color, accent)


def test_tables_cover_every_kind():
    assert set(RECEPTACLE_SIZE_RANGES) == set(RECEPTACLE_CATEGORIES) == set(RECEPTACLE_PALETTES)


@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("kind", RECEPTACLE_CATEGORIES)
def test_parts_fill_the_declared_box(kind, f):
    w, d, h = size_at(RECEPTACLE_SIZE_RANGES[kind], f)
    model = build(kind, f)
    assert model.footprint == (w, d) and model.height == h
    lows, highs = zip(*(p.bounds() for p in model.parts))
    assert np.all(np.array(lows) >= np.array([-w / 2, -d / 2, 0.0]) - 1e-9)
    assert np.all(np.array(highs) <= np.array([w / 2, d / 2, h]) + 1e-9)
    # The parts reach every face of the box: the declared size is the real size.
    np.testing.assert_allclose(np.min(lows, axis=0), [-w / 2, -d / 2, 0.0], atol=1e-9)
    np.testing.assert_allclose(np.max(highs, axis=0), [w / 2, d / 2, h], atol=1e-9)
    assert 5.0 < model.mass < 250.0


def _supporting_part(model, surface):
    """The colliding box whose top face holds `surface`, or None."""
    cx, cy, z = surface.center
    sx, sy = surface.size
    for part in model.parts:
        lo, hi = part.bounds()
        if (part.collision and part.shape == "box" and abs(hi[2] - z) < 1e-9
                and lo[0] - 1e-9 <= cx - sx / 2 and cx + sx / 2 <= hi[0] + 1e-9
                and lo[1] - 1e-9 <= cy - sy / 2 and cy + sy / 2 <= hi[1] + 1e-9):
            return part
    return None


@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("kind", RECEPTACLE_CATEGORIES)
def test_surfaces_lie_on_top_faces(kind, f):
    model = build(kind, f)
    names = [s.name for s in model.surfaces]
    if kind == "shelves":
        assert names == [f"shelf_{i}" for i in range(len(names) - 1)] + ["top"]
        assert len(names) >= 3
    else:
        assert names == SURFACE_NAMES.get(kind, ["top"])
    for surface in model.surfaces:
        assert min(surface.size) > 0.1
        assert _supporting_part(model, surface) is not None, (kind, surface)
        # Nothing solid above the surface lower than its clearance.
        centre, half = np.array(surface.center[:2]), np.array(surface.size) / 2
        z = surface.center[2]
        for part in model.parts:
            lo, hi = part.bounds()
            overlaps = (np.all(lo[:2] < centre + half - 1e-9)
                        and np.all(hi[:2] > centre - half + 1e-9))
            if overlaps and part.collision and lo[2] > z - 1e-9:
                assert lo[2] >= z + surface.clearance - 1e-9, (kind, surface.name, part)


def test_seating_and_bed_surfaces_are_in_front_of_the_back():
    for kind in ("couch", "armchair", "bed"):
        model = build(kind)
        surface = model.surfaces[0]
        back_edge = surface.center[1] + surface.size[1] / 2
        assert back_edge < model.footprint[1] / 2 - 0.15  # backrest / pillows behind it
        assert surface.center[1] - surface.size[1] / 2 == pytest.approx(-model.footprint[1] / 2,
                                                                         abs=0.03)
    counter = build("kitchen counter")
    top = counter.surfaces[0]
    assert top.center[1] + top.size[1] / 2 < counter.footprint[1] / 2  # backsplash behind


@pytest.mark.parametrize("f", FRACTIONS)
def test_shelf_clearances_are_positive_and_consistent(f):
    model = build("shelves", f)
    shelves, top = model.surfaces[:-1], model.surfaces[-1]
    clearances = [s.clearance for s in shelves]
    assert all(0.25 < c < 0.45 for c in clearances)
    assert clearances == pytest.approx([clearances[0]] * len(clearances))
    zs = [s.center[2] for s in shelves]
    boards = np.diff(zs + [top.center[2]]) - clearances  # board (or top cap) thickness
    assert np.all(boards > 0.005) and np.all(boards < 0.05)
    assert top.clearance == float("inf") and top.center[2] == pytest.approx(model.height)


@pytest.mark.parametrize("kind, size, color, error, words", [
    ("throne", (1, 1, 1), (0.5, 0.5, 0.5), CategoryError, "unknown receptacle"),
    ("table", (1.2, 0.0, 0.75), (0.5, 0.5, 0.5), SceneError, "positive"),
    ("table", (1.2, -0.8, 0.75), (0.5, 0.5, 0.5), SceneError, "positive"),
    ("table", (1.2, 0.8, float("inf")), (0.5, 0.5, 0.5), SceneError, "positive"),
    ("table", "big", (0.5, 0.5, 0.5), SceneError, "three"),
    ("table", (1.2, 0.8, 0.75), (0.5, 0.5), SceneError, "colour"),
])
def test_bad_input_raises_a_clear_project_error(kind, size, color, error, words):
    with pytest.raises(error, match=words) as info:
        build_receptacle(kind, size, color, (0.5, 0.5, 0.5))
    assert isinstance(info.value, SPError)


def test_synonyms_build_the_canonical_kind():
    size = size_at(RECEPTACLE_SIZE_RANGES["couch"], 0.5)
    model = build_receptacle("Sofa", size, (0.4, 0.4, 0.4), (0.6, 0.6, 0.6))
    assert [s.name for s in model.surfaces] == ["seat"]


@pytest.mark.parametrize("kind", RECEPTACLE_CATEGORIES)
def test_spatial_inertia_has_the_mass_and_is_positive_definite(kind):
    model = build(kind)
    M = spatial_inertia(model)
    assert M.get_mass() == pytest.approx(model.mass)
    assert M.IsPhysicallyValid()
    assert np.all(np.linalg.eigvalsh(M.CopyToFullMatrix6()) > 0)
    assert 0 < M.get_com()[2] < model.height


# One valid, small object per receptacle; a book stands upright on shelves.
RESTING = {
    "couch": ("cushion", None), "armchair": ("cushion", None), "bed": ("laptop", None),
    "coffee table": ("vase", None), "table": ("potted plant", None), "desk": ("laptop", None),
    "chest of drawers": ("table lamp", None), "shelves": ("book", (0.03, 0.18, 0.23)),
    "kitchen counter": ("toaster", None), "bedside table": ("alarm clock", None),
}


@pytest.mark.parametrize("kind", RECEPTACLE_CATEGORIES)
def test_objects_rest_on_every_surface_of_a_welded_receptacle(kind):
    category, size = RESTING[kind]
    size = size or size_at(OBJECT_SIZE_RANGES[category], 0.0)
    receptacle = build(kind)
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=2e-3, discrete_contact_approximation="sap"), builder)
    add_model_body(plant, receptacle, name=kind, label=encode_label(kind, 1),
                   X_WM=RigidTransform())
    placed = []
    for i, surface in enumerate(receptacle.surfaces):
        obj = build_object(category, size, (0.5, 0.5, 0.5), (0.8, 0.8, 0.8))
        assert size[2] < surface.clearance
        body = add_model_body(plant, obj, name=f"{category}_{i}",
                              label=encode_label(category, i + 1))
        placed.append((body, surface))
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    for body, surface in placed:
        x, y, z = surface.center
        plant.SetFreeBodyPose(context, body, RigidTransform([x, y, z + 0.01]))
    simulator.AdvanceTo(0.8)
    for body, surface in placed:
        X = plant.EvalBodyPoseInWorld(context, body)
        V = plant.EvalBodySpatialVelocityInWorld(context, body)
        assert np.linalg.norm(V.translational()) < 0.01, surface.name
        assert X.translation()[2] == pytest.approx(surface.center[2], abs=3e-3), surface.name
        np.testing.assert_allclose(X.translation()[:2], surface.center[:2], atol=0.02)
        assert X.rotation().matrix()[2, 2] > np.cos(np.radians(5.0)), surface.name


def test_rendered_couch_carries_its_label():
    model = build("couch")
    builder = DiagramBuilder()
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(time_step=1e-3), builder)
    scene_graph.AddRenderer("vtk", MakeRenderEngineVtk(RenderEngineVtkParams()))
    label = encode_label("couch", 1)
    add_model_body(plant, model, name="couch", label=label, X_WM=RigidTransform())
    plant.Finalize()
    # Camera 3 m in front of the couch (at -y, looking toward +y), slightly above it.
    eye, target = np.array([0.0, -3.0, 1.2]), np.array([0.0, 0.0, 0.4])
    z = (target - eye) / np.linalg.norm(target - eye)
    x = np.cross(z, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    X_WC = RigidTransform(RotationMatrix(np.column_stack([x, np.cross(z, x), z])), eye)
    core = RenderCameraCore("vtk", CameraInfo(160, 120, np.radians(60)), ClippingRange(0.05, 20),
                            RigidTransform())
    camera = builder.AddSystem(RgbdSensor(scene_graph.world_frame_id(), X_WC,
                                          ColorRenderCamera(core),
                                          DepthRenderCamera(core, DepthRange(0.1, 15))))
    builder.Connect(scene_graph.get_query_output_port(), camera.query_object_input_port())
    diagram = builder.Build()
    context = camera.GetMyContextFromRoot(diagram.CreateDefaultContext())
    labels = camera.label_image_output_port().Eval(context).data[..., 0]
    fraction = np.mean(labels == label)
    # A 2 m couch at 3 m fills about a third of the width of a 60 degree view.
    assert 0.08 < fraction < 0.45
    rows, cols = np.nonzero(labels == label)
    assert abs(cols.mean() - 80) < 8  # centred left-right
