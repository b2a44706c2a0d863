"""Rendering, then loading a model (torch imports triton lazily), in one process."""

import subprocess
import sys

SCRIPT = """
from sp_drake.sim.render.renderer import SceneRenderer
from sp_drake.sim.scene.sampler import sample_scene
from sp_drake.sim.render.cameras import CameraSpec
from sp_drake.sim.truth.view_ground_truth import default_camera_pose
scene = sample_scene(7, "living_room")
r = SceneRenderer(scene, camera=CameraSpec(width=32, height=24))
r.render(default_camera_pose(scene))
import torchvision.models  # imports torch._dynamo, which imports triton when installed
print("ok")
"""


def test_render_then_torch_model_does_not_crash():
    run = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    assert run.stdout.strip().endswith("ok")
