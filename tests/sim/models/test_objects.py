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
from sp_drake.sim.models.materials import FLAT, MATERIALS
from sp_drake.sim.models.objects import (
    OBJECT_MATERIALS,
    OBJECT_PALETTES,
    OBJECT_SIZE_RANGES,
    OBJECT_VARIANTS,
    build_object,
    object_size_ranges,
)
from sp_drake.sim.models.parts import Model, Part, add_model_body, add_parts, spatial_inertia
from sp_drake.vocabulary import OBJECT_CATEGORIES

FRACTIONS = (0.0, 0.5, 1.0)
VARIANTS = [(c, v) for c in OBJECT_CATEGORIES for v in OBJECT_VARIANTS[c]]


def size_at(ranges, f):
    return tuple(lo + f * (hi - lo) for lo, hi in ranges)


def build(category, f=0.5):
    color, accent = OBJECT_PALETTES[category][0]
    return build_object(category, size_at(OBJECT_SIZE_RANGES[category], f), color, accent)


def build_variant(category, variant, size, material=FLAT, accent_material=FLAT):
    color, accent = OBJECT_PALETTES[category][0]
    return build_object(category, size, color, accent, variant=variant, material=material,
                        accent_material=accent_material)


def test_tables_cover_every_category():
    assert (set(OBJECT_SIZE_RANGES) == set(OBJECT_CATEGORIES) == set(OBJECT_PALETTES)
            == set(OBJECT_VARIANTS) == set(OBJECT_MATERIALS))


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_every_category_has_three_variants_and_the_first_is_the_default(category):
    variants = OBJECT_VARIANTS[category]
    assert len(variants) >= 3 and len(set(variants)) == len(variants)
    assert object_size_ranges(category, "") == OBJECT_SIZE_RANGES[category]
    assert object_size_ranges(category, variants[0]) == OBJECT_SIZE_RANGES[category]
    size = size_at(OBJECT_SIZE_RANGES[category], 0.5)
    assert build(category).parts == build_variant(category, variants[0], size).parts
    for variant in variants:
        ranges = object_size_ranges(category, variant)
        assert len(ranges) == 3 and all(0 < lo <= hi for lo, hi in ranges)


def assert_inside_its_box(model, size, what):
    sx, sy, sz = size
    assert model.footprint == (sx, sy) and model.height == sz and model.surfaces == []
    for part in model.parts:
        lo, hi = part.bounds()
        assert np.all(lo >= np.array([-sx / 2, -sy / 2, 0.0]) - 1e-9), (what, part)
        assert np.all(hi <= np.array([sx / 2, sy / 2, sz]) + 1e-9), (what, part)
        assert all(v > 0 for v in part.size), (what, part)
    colliding = [p for p in model.parts if p.collision]
    assert colliding, what
    assert min(p.bounds()[0][2] for p in colliding) == pytest.approx(0.0, abs=1e-12), what
    assert max(p.bounds()[1][2] for p in model.parts) > 0.9 * sz, what


@pytest.mark.parametrize("category, variant", VARIANTS)
def test_every_variant_fills_its_box_from_z0_across_its_range(category, variant):
    ranges = object_size_ranges(category, variant)
    corners = [tuple(r[i] for r, i in zip(ranges, idx)) for idx in np.ndindex(2, 2, 2)]
    for size in corners + [size_at(ranges, 0.5)]:
        assert_inside_its_box(build_variant(category, variant, size), size, (variant, size))


@pytest.mark.parametrize("category, variant", VARIANTS)
def test_variant_mass_is_the_box_at_bulk_density_and_plausible(category, variant):
    ranges = object_size_ranges(category, variant)
    small, large = (build_variant(category, variant, size_at(ranges, f)) for f in (0.0, 1.0))
    volume = np.prod(size_at(ranges, 1.0)) / np.prod(size_at(ranges, 0.0))
    assert large.mass / small.mass == pytest.approx(volume)
    mid = build_variant(category, variant, size_at(ranges, 0.5))
    assert 0.1 < mid.mass < 6.0
    M = spatial_inertia(mid)
    assert M.IsPhysicallyValid() and 0 < M.get_com()[2] < mid.height


def signature(model):
    """The parts' shapes and their poses and sizes relative to the box: the same for two
    variants only if one is the other scaled."""
    box = np.array([*model.footprint, model.height])
    return sorted((p.shape, tuple(np.round(np.asarray(p.xyz) / box, 2)),
                   tuple(np.round(p.half_extents() / box, 2))) for p in model.parts)


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_variants_of_a_category_differ_in_geometry(category):
    variants = OBJECT_VARIANTS[category]
    shared = size_at(OBJECT_SIZE_RANGES[category], 0.5)
    own = [build_variant(category, v, size_at(object_size_ranges(category, v), 0.5))
           for v in variants]
    same_box = [build_variant(category, v, shared) for v in variants]
    for i in range(len(variants)):
        for j in range(i + 1, len(variants)):
            assert signature(own[i]) != signature(own[j]), (variants[i], variants[j])
            assert signature(same_box[i]) != signature(same_box[j]), (variants[i], variants[j])


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_unknown_variant_names_the_category_and_the_known_ones(category):
    size = size_at(OBJECT_SIZE_RANGES[category], 0.5)
    for call in (lambda: build_variant(category, "cubist", size),
                 lambda: object_size_ranges(category, "cubist")):
        with pytest.raises(SceneError, match="cubist") as info:
            call()
        assert category in str(info.value)
        assert all(v in str(info.value) for v in OBJECT_VARIANTS[category])


@pytest.mark.parametrize("category", OBJECT_CATEGORIES)
def test_materials_are_known_and_go_to_the_parts_of_their_colour(category):
    mains, accents = OBJECT_MATERIALS[category]
    assert mains and accents and set(mains) | set(accents) <= set(MATERIALS)
    for variant in OBJECT_VARIANTS[category]:
        size = size_at(object_size_ranges(category, variant), 0.5)
        for material, accent_material in ((m, a) for m in mains for a in accents):
            model = build_variant(category, variant, size, material, accent_material)
            used = {p.material for p in model.parts}
            assert used <= set(MATERIALS), (variant, used)
            assert material in used, variant
        model = build_variant(category, variant, size, "tiles", "carpet")
        main, trim = (tuple(c) + (1.0,) for c in OBJECT_PALETTES[category][0])
        for p in model.parts:
            if p.material == "tiles":
                assert p.rgba == main or category == "book", (variant, p)
            if p.material == "carpet":
                assert p.rgba != main, (variant, p)


def test_an_unknown_material_is_refused():
    with pytest.raises(SceneError, match="velvet"):
        build_variant("vase", "", (0.1, 0.1, 0.3), material="velvet")
    with pytest.raises(SceneError, match="velvet"):
        build_variant("vase", "", (0.1, 0.1, 0.3), accent_material="velvet")


def test_a_book_stack_holds_two_to_four_books_lying_in_it():
    ranges = object_size_ranges("book", "stack")
    assert ranges[2][0] > OBJECT_SIZE_RANGES["book"][2][1] - 0.02  # taller than one book
    counts = []
    for sz in (0.05, 0.1, 0.15):
        model = build_variant("book", "stack", (0.2, 0.25, sz))
        covers = {p.rgba for p in model.parts if p.collision and p.size[2] < 0.01}
        counts.append(len({round(p.bounds()[0][2], 4) for p in model.parts}))
        assert len(covers) >= 2  # the books differ in colour
    assert counts == sorted(counts) and counts[0] < counts[-1]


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


def test_every_variant_rests_where_it_is_put():
    """Every variant in its most tippable box (narrowest footprint, greatest height), set
    down slightly askew side by side on one floor: after 0.6 s none has moved 1 cm or
    tilted 5 degrees."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=2e-3, discrete_contact_approximation="sap"), builder)
    floor = [Part("box", (10.0, 10.0, 0.1), (0.0, 0.0, -0.05))]
    add_parts(plant, plant.world_body(), floor, label=encode_label("floor", 1), name="floor")
    placed = []
    for i, (category, variant) in enumerate(VARIANTS):
        (x, _), (y, _), (_, z) = object_size_ranges(category, variant)
        body = add_model_body(plant, build_variant(category, variant, (x, y, z)),
                              name=f"{category}/{variant}", label=encode_label(category, 1 + i))
        placed.append((body, RigidTransform(RollPitchYaw(0.02, -0.02, 0.3 * i),  # a nudge
                                            [0.9 * (i % 6), 0.9 * (i // 6), 0.002])))
    plant.Finalize()
    simulator = Simulator(builder.Build())
    context = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    for body, X in placed:
        plant.SetFreeBodyPose(context, body, X)
    simulator.AdvanceTo(0.6)
    for body, X in placed:
        X_after = plant.EvalBodyPoseInWorld(context, body)
        assert np.linalg.norm(X_after.translation() - X.translation()) < 0.01, body.name()
        assert tilt_deg(X_after) < 5.0, body.name()
