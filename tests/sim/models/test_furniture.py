"""Receptacles, every shape variant of every kind: shapes inside their box, surfaces on
real top faces, things rest on them, materials from the known set, and a rendered couch
carries its label."""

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
from sp_drake.sim.models.furniture import (
    RECEPTACLE_MATERIALS,
    RECEPTACLE_PALETTES,
    RECEPTACLE_SIZE_RANGES,
    RECEPTACLE_VARIANTS,
    build_receptacle,
)
from sp_drake.sim.models.materials import FLAT, MATERIALS
from sp_drake.sim.truth.labels import encode_label
from sp_drake.sim.models.objects import OBJECT_SIZE_RANGES, build_object
from sp_drake.sim.models.parts import add_model_body, spatial_inertia
from sp_drake.vocabulary import RECEPTACLE_CATEGORIES
from tests.sim.models.test_objects import FRACTIONS, size_at

SURFACE_NAMES = {"couch": ["seat"], "armchair": ["seat"], "bed": ["mattress"]}
KIND_VARIANTS = [(k, v) for k in RECEPTACLE_CATEGORIES for v in RECEPTACLE_VARIANTS[k]]
# Size fractions along (width, depth, height): the diagonal and two lopsided corners,
# since a sampler draws each dimension on its own.
SIZE_POINTS = [(f, f, f) for f in FRACTIONS] + [(0.0, 1.0, 0.0), (1.0, 0.0, 1.0)]
SEAM = 0.006  # a point this close to a supporting face is bridged (seams between cushions)


def sized(kind, fractions):
    return tuple(lo + f * (hi - lo) for (lo, hi), f in zip(RECEPTACLE_SIZE_RANGES[kind],
                                                             fractions))


def build(kind, f=0.5, variant="", fractions=None):
    color, accent = RECEPTACLE_PALETTES[kind][0]
    size = sized(kind, fractions) if fractions else size_at(RECEPTACLE_SIZE_RANGES[kind], f)
    return build_receptacle(kind, size, color, accent, variant=variant)


def test_tables_cover_every_kind():
    kinds = set(RECEPTACLE_CATEGORIES)
    assert set(RECEPTACLE_SIZE_RANGES) == kinds == set(RECEPTACLE_PALETTES)
    assert set(RECEPTACLE_VARIANTS) == kinds == set(RECEPTACLE_MATERIALS)
    assert all(len(v) >= 2 and len(set(v)) == len(v) for v in RECEPTACLE_VARIANTS.values())


@pytest.mark.parametrize("fractions", SIZE_POINTS)
@pytest.mark.parametrize("kind, variant", KIND_VARIANTS)
def test_parts_fill_the_declared_box(kind, variant, fractions):
    w, d, h = sized(kind, fractions)
    model = build(kind, variant=variant, fractions=fractions)
    assert model.footprint == (w, d) and model.height == h
    assert all(p.shape in ("box", "cylinder", "sphere", "ellipsoid") for p in model.parts)
    lows, highs = zip(*(p.bounds() for p in model.parts))
    assert np.all(np.array(lows) >= np.array([-w / 2, -d / 2, 0.0]) - 1e-9)
    assert np.all(np.array(highs) <= np.array([w / 2, d / 2, h]) + 1e-9)
    # The parts reach every face of the box: the declared size is the real size.
    np.testing.assert_allclose(np.min(lows, axis=0), [-w / 2, -d / 2, 0.0], atol=1e-9)
    np.testing.assert_allclose(np.max(highs, axis=0), [w / 2, d / 2, h], atol=1e-9)
    assert 5.0 < model.mass < 250.0


def _top_face_holds(part, z, xy, margin=1e-9) -> np.ndarray:
    """Which of the points `xy` (N x 2) the top face of upright colliding `part` holds
    at height z."""
    no = np.zeros(len(xy), bool)
    if not part.collision or any(abs(a) > 1e-12 for a in part.rpy):
        return no
    lo, hi = part.bounds()
    if abs(hi[2] - z) > 1e-9:
        return no
    if part.shape == "box":
        return np.all((lo[:2] - margin <= xy) & (xy <= hi[:2] + margin), axis=1)
    if part.shape == "cylinder":
        return np.hypot(*(xy - np.asarray(part.xyz[:2])).T) <= part.size[0] + margin
    return no


def _supporting_parts(model, surface):
    """The colliding parts whose top faces carry `surface`, or [] when any point of the
    rectangle (on a 1 cm grid) is off every face by more than a cushion seam."""
    cx, cy, z = surface.center
    sx, sy = surface.size
    xs = np.linspace(cx - sx / 2, cx + sx / 2, max(3, int(sx / 0.01)))
    ys = np.linspace(cy - sy / 2, cy + sy / 2, max(3, int(sy / 0.01)))
    xy = np.stack(np.meshgrid(xs, ys), axis=-1).reshape(-1, 2)
    exact = [_top_face_holds(p, z, xy) for p in model.parts]
    near = np.any([_top_face_holds(p, z, xy, SEAM) for p in model.parts], axis=0)
    if not near.all():
        return []
    return [p for p, held in zip(model.parts, exact) if held.any()]


@pytest.mark.parametrize("fractions", SIZE_POINTS)
@pytest.mark.parametrize("kind, variant", KIND_VARIANTS)
def test_surfaces_lie_on_top_faces(kind, variant, fractions):
    model = build(kind, variant=variant, fractions=fractions)
    names = [s.name for s in model.surfaces]
    if kind == "shelves":
        assert names == [f"shelf_{i}" for i in range(len(names) - 1)] + ["top"]
        assert len(names) >= 3
    else:
        assert names == SURFACE_NAMES.get(kind, ["top"])
    for surface in model.surfaces:
        assert min(surface.size) > 0.1
        assert _supporting_parts(model, surface), (kind, variant, surface)
        # Nothing solid above the surface lower than its clearance.
        centre, half = np.array(surface.center[:2]), np.array(surface.size) / 2
        z = surface.center[2]
        for part in model.parts:
            lo, hi = part.bounds()
            overlaps = (np.all(lo[:2] < centre + half - 1e-9)
                        and np.all(hi[:2] > centre - half + 1e-9))
            if overlaps and part.collision and lo[2] > z - 1e-9:
                assert lo[2] >= z + surface.clearance - 1e-9, (kind, surface.name, part)


@pytest.mark.parametrize("kind", RECEPTACLE_CATEGORIES)
def test_default_variant_is_the_first(kind):
    assert build(kind).parts == build(kind, variant=RECEPTACLE_VARIANTS[kind][0]).parts


@pytest.mark.parametrize("kind", RECEPTACLE_CATEGORIES)
def test_variants_of_a_kind_differ_in_geometry(kind):
    shapes = [sorted((p.shape, np.round(p.size, 4).tolist(), np.round(p.xyz, 4).tolist())
                     for p in build(kind, variant=v).parts) for v in RECEPTACLE_VARIANTS[kind]]
    assert all(a != b for i, a in enumerate(shapes) for b in shapes[i + 1:])


def test_unknown_variant_names_the_kind_and_the_choices():
    with pytest.raises(SceneError, match="table: unknown variant 'throne'") as info:
        build("table", variant="throne")
    assert all(v in str(info.value) for v in RECEPTACLE_VARIANTS["table"])


@pytest.mark.parametrize("kind, n_seat", [("couch", (2, 3)), ("armchair", (1,))])
def test_seats_have_separate_cushions_in_front_of_the_back(kind, n_seat):
    for variant in ("classic", "rolled_arms"):
        for f in FRACTIONS:
            model = build(kind, f, variant)
            assert len(_supporting_parts(model, model.surfaces[0])) in n_seat, (variant, f)


@pytest.mark.parametrize("kind, variant", [kv for kv in KIND_VARIANTS
                                           if kv[0] in ("couch", "armchair", "bed")])
def test_seating_and_bed_surfaces_are_in_front_of_the_back(kind, variant):
    model = build(kind, variant=variant)
    surface = model.surfaces[0]
    back_edge = surface.center[1] + surface.size[1] / 2
    assert back_edge < model.footprint[1] / 2 - 0.15  # backrest / pillows behind it
    front = 0.06 if variant == "footboard" else 0.03  # the duvet tucks in behind a footboard
    assert surface.center[1] - surface.size[1] / 2 == pytest.approx(-model.footprint[1] / 2,
                                                                     abs=front)


@pytest.mark.parametrize("variant", RECEPTACLE_VARIANTS["kitchen counter"])
def test_counter_top_stops_at_the_backsplash(variant):
    counter = build("kitchen counter", variant=variant)
    top = counter.surfaces[0]
    assert top.center[1] + top.size[1] / 2 < counter.footprint[1] / 2


@pytest.mark.parametrize("f", FRACTIONS)
@pytest.mark.parametrize("variant", RECEPTACLE_VARIANTS["shelves"])
def test_shelf_clearances_are_positive_and_consistent(variant, f):
    model = build("shelves", f, variant)
    shelves, top = model.surfaces[:-1], model.surfaces[-1]
    clearances = [s.clearance for s in shelves]
    assert all(0.25 < c < 0.45 for c in clearances)
    assert clearances == pytest.approx([clearances[0]] * len(clearances))
    zs = [s.center[2] for s in shelves]
    boards = np.diff(zs + [top.center[2]]) - clearances  # board (or top cap) thickness
    assert np.all(boards > 0.005) and np.all(boards < 0.05)
    assert top.clearance == float("inf") and top.center[2] == pytest.approx(model.height)


def test_material_tables_name_known_materials():
    for kind, (main, accent) in RECEPTACLE_MATERIALS.items():
        assert main and accent, kind
        assert set(main) | set(accent) <= set(MATERIALS) - {FLAT}, kind


@pytest.mark.parametrize("kind, variant", KIND_VARIANTS)
def test_parts_wear_the_main_and_accent_materials(kind, variant):
    main, accent = RECEPTACLE_MATERIALS[kind][0][0], RECEPTACLE_MATERIALS[kind][1][-1]
    color, trim = RECEPTACLE_PALETTES[kind][0]
    size = size_at(RECEPTACLE_SIZE_RANGES[kind], 0.5)
    model = build_receptacle(kind, size, color, trim, variant=variant, material=main,
                             accent_material=accent)
    worn = {p.material for p in model.parts}
    assert worn <= set(MATERIALS) - {FLAT} and {main, accent} <= worn
    for part in model.parts:
        if part.rgba[:3] == tuple(color):
            assert part.material == main, part
        elif part.rgba[:3] == tuple(trim):
            assert part.material == accent, part
    with pytest.raises(SceneError, match="unknown material"):
        build_receptacle(kind, size, color, trim, variant=variant, material="chrome")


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


@pytest.mark.parametrize("kind, variant", KIND_VARIANTS)
def test_objects_rest_on_every_surface_of_a_welded_receptacle(kind, variant):
    category, size = RESTING[kind]
    size = size or size_at(OBJECT_SIZE_RANGES[category], 0.0)
    receptacle = build(kind, variant=variant)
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
