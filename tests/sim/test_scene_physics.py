"""Sampled scenes are physically at rest: simulated, no object moves or tips over."""

import numpy as np
import pytest
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.scene.scene_builder import add_scene


def _settle(scene, seconds: float):
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlant(MultibodyPlantConfig(time_step=0.002,
                                                      discrete_contact_approximation="sap"),
                                 builder)
    handles = add_scene(plant, scene)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    context = plant.GetMyContextFromRoot(simulator.get_mutable_context())
    bodies = [handles.bodies[n] for n in handles.object_names]
    before = [plant.EvalBodyPoseInWorld(context, b) for b in bodies]
    simulator.AdvanceTo(seconds)
    after = [plant.EvalBodyPoseInWorld(context, b) for b in bodies]
    return handles.object_names, before, after


@pytest.mark.parametrize("seed, room", [(0, "living_room"), (1, "bedroom"), (2, "kitchen"),
                                        (3, "office"), (7, "living_room")])
def test_sampled_objects_stay_at_rest(seed, room):
    names, before, after = _settle(sample_scene(seed, room), 0.6)
    for name, a, b in zip(names, before, after):
        moved = np.linalg.norm(b.translation() - a.translation())
        up = b.rotation().matrix()[:, 2]
        assert moved < 0.01, f"{name} moved {moved:.3f} m"
        assert np.degrees(np.arccos(np.clip(up[2], -1, 1))) < 5.0, f"{name} tipped"
