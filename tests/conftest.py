"""A tiny generated dataset shared by the tests (3 scenes, 64x48 renders); the profiles of
the property-based tests."""

import os

import pytest
from hypothesis import HealthCheck, settings

from sp_drake.sim.render.llvm_guard import load_triton_first

# Some tests build their own VTK render engines; triton must be loaded before any of them
# (see sp_drake/sim/render/llvm_guard.py).
load_triton_first()

from sp_drake.data.config import DatasetConfig, ViewpointConfig
from sp_drake.data.generate import generate_dataset
from sp_drake.sim.render.cameras import CameraSpec


def tiny_config(scenes: int = 3) -> DatasetConfig:
    return DatasetConfig(seed=5, scenes=scenes,
                         splits={"train": 0.34, "val": 0.33, "test": 0.33},
                         camera=CameraSpec(width=64, height=48),
                         views=ViewpointConfig(views_per_object=1, candidates_per_object=4,
                                               random_views_per_scene=1))


@pytest.fixture(scope="session")
def tiny_dataset(tmp_path_factory):
    root = tmp_path_factory.mktemp("tiny") / "sp"
    records = generate_dataset(root, tiny_config(), workers=1, progress=False)
    return root, records


# Property-based tests: few, bounded examples in the suite (CI); HYPOTHESIS_PROFILE=deep
# searches longer.
settings.register_profile("ci", max_examples=15, deadline=None, derandomize=True,
                          suppress_health_check=[HealthCheck.too_slow,
                                                 HealthCheck.data_too_large])
settings.register_profile("deep", max_examples=400, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
