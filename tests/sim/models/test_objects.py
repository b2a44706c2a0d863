"""Objects: shapes inside their box, sane mass properties, and an upright rest when dropped."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import SpatialInertia
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from sp_drake.errors import CategoryError, SceneError, SPError
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.models.objects import OBJECT_PALETTES, OBJECT_SIZE_RANGES, build_object
from sp_drake.sim.models.parts import Model, Part, add_model_body, add_parts, spatial_inertia
from sp_drake.vocabulary import OBJECT_CATEGORIES

FRACTIONS = (0.0, 0.5, 1.0)


def size_at(ranges, f):
    return tuple(lo + f * (hi - lo) for lo, hi in ranges)


def build(category, f=0.5):
    color, accent = OBJECT_PALETTES[category][0]
    return build_object(category, size_at(OBJECT_SIZE_RANGES[category], f), color, accent)


def test_tables_cover_every_category():
    assert set(OBJECT_SIZE_RANGES) == set(OBJECT_CATEGORIES) == set(OBJECT_PALETTES)


@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_parts_fill_the_declared_box_from_z0(category, f):
    size = size_at(OBJECT_SIZE_RANGES[category], f)
    model = build(category, f)
    sx, sy, sz = size
    assert model.footprint == (sx, sy) and model.height == sz and model.surfaces == []
    for part in model.parts:
        lo, hi = part.bounds()
        assert np.all(lo >= np.array([-sx / 2, -sy / 2, 0.0]) - 1e-9), (category, part)
        assert np.all(hi <= np.array([sx / 2, sy / 2, sz]) + 1e-9), (category, part)
    colliding = [p for p in model.parts if p.collision]
    assert colliding
    assert min(p.bounds()[0][2] for p in colliding) == pytest.approx(0.0, abs=1e-12)
    assert max(p.bounds()[1][2] for p in model.parts) > 0.9 * sz


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_mid_size_mass_is_realistic(category):
    expected = {"cushion": 0.4, "potted plant": 2.0, "book": 0.6, "vase": 0.8, "alarm clock": 0.3,
                "laptop": 1.8, "table lamp": 1.5, "toaster": 1.5, "trash can": 1.0}[category]
    assert build(category).mass == pytest.approx(expected, rel=0.35)


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_spatial_inertia_has_the_mass_and_is_positive_definite(category):
    model = build(category)
    M = spatial_inertia(model)
    assert M.get_mass() == pytest.approx(model.mass)
    assert M.IsPhysicallyValid()
    assert np.all(np.linalg.eigvalsh(M.CopyToFullMatrix6()) > 0)
    com = M.get_com()
    assert 0 < com[2] < model.height


def test_spatial_inertia_matches_drake_solids_and_weights_by_density():
    box = Part("box", (0.2, 0.3, 0.4), (0.1, 0.0, 0.2))
    M = spatial_inertia(Model([box], (0.4, 0.3), 0.4, mass=2.0))
    expected = SpatialInertia.SolidBoxWithMass(2.0, 0.2, 0.3, 0.4).Shift([-0.1, 0.0, -0.2])
    np.testing.assert_allclose(M.CopyToFullMatrix6(), expected.CopyToFullMatrix6(), atol=1e-12)
    light = Part("box", (0.2, 0.3, 0.4), (-0.1, 0.0, 0.2), density=1.0 / 3.0)
    M = spatial_inertia(Model([box, light], (0.4, 0.3), 0.4, mass=2.0))
    assert M.get_com() == pytest.approx([0.05, 0.0, 0.2])  # 3:1 mass split


def test_upright_book_shows_its_spine_at_the_front():
    model = build_object("book", (0.03, 0.2, 0.25), (0.6, 0.1, 0.1), (0.95, 0.93, 0.85))
    front_parts = [p for p in model.parts if p.bounds()[0][1] == pytest.approx(-0.1)]
    assert all(p.rgba[:3] == (0.6, 0.1, 0.1) for p in front_parts)  # covers + spine, no pages
    pages = [p for p in model.parts if p.rgba[:3] == (0.95, 0.93, 0.85)]
    assert len(pages) == 1 and pages[0].bounds()[0][1] > -0.1


@pytest.mark.parametrize("category, size, color, error, words", [
    ("unicorn", (0.1, 0.1, 0.1), (1, 0, 0), CategoryError, "unknown object category"),
    ("vase", (0.1, 0.0, 0.2), (1, 0, 0), SceneError, "positive"),
    ("vase", (0.1, -0.1, 0.2), (1, 0, 0), SceneError, "positive"),
    ("vase", (0.1, float("nan"), 0.2), (1, 0, 0), SceneError, "positive"),
    ("vase", (0.1, 0.2), (1, 0, 0), SceneError, "three"),
    ("vase", (0.1, 0.1, 0.2), (2, 0, 0), SceneError, "colour"),
])
def test_bad_input_raises_a_clear_project_error(category, size, color, error, words):
    with pytest.raises(error, match=words) as info:
        build_object(category, size, color, (0.5, 0.5, 0.5))
    assert isinstance(info.value, SPError)


def drop_on_floor(model, category, height=0.02, seconds=1.0):
    """Drop `model` from `height` above a floor box; return its final pose and speed."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=2e-3, discrete_contact_approximation="sap"), builder)
    floor = [Part("box", (2.0, 2.0, 0.1), (0.0, 0.0, -0.05))]
    add_parts(plant, plant.world_body(), floor, label=encode_label("floor", 1), name="floor")
    body = add_model_body(plant, model, name=category, label=encode_label(category, 1))
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.SetFreeBodyPose(context, body, RigidTransform(RollPitchYaw(0.02, -0.02, 0.3),
                                                        [0.1, -0.05, height]))
    simulator.AdvanceTo(seconds)
    V = plant.EvalBodySpatialVelocityInWorld(context, body)
    return plant.EvalBodyPoseInWorld(context, body), np.linalg.norm(V.translational())


def tilt_deg(X):
    return np.degrees(np.arccos(np.clip(X.rotation().matrix()[2, 2], -1, 1)))


@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_dropped_object_comes_to_rest_upright(category, f):
    X, speed = drop_on_floor(build(category, f), category)
    assert speed < 0.01
    assert X.translation()[2] == pytest.approx(0.0, abs=3e-3)
    assert tilt_deg(X) < 5.0
    assert np.linalg.norm(X.translation()[:2] - [0.1, -0.05]) < 0.02


def test_dropped_upright_book_stays_upright():
    model = build_object("book", (0.03, 0.18, 0.23), (0.1, 0.2, 0.5), (0.95, 0.93, 0.85))
    X, speed = drop_on_floor(model, "book", height=0.005)
    assert speed < 0.01
    assert X.translation()[2] == pytest.approx(0.0, abs=3e-3)
    assert tilt_deg(X) < 5.0
