"""The wheel carries the shipped model: built from a copy of the sources, installed into a
folder of its own and imported from elsewhere, it finds and reads the model with no repo in
sight; an editable install reads the repo's `models/sp_default` instead."""

import json
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
import safetensors

from sp_drake.errors import CheckpointError
from sp_drake.shipped import IN_REPO, shipped_model_dir

REPO = Path(__file__).resolve().parents[1]
MODEL_FILES = ("model.safetensors", "config.json", "MODEL_CARD.md")
# Where torch, safetensors & co. are installed; never the repo.
SITE_PACKAGES = str(Path(safetensors.__file__).resolve().parents[1])

# Run with -I -S: no PYTHONPATH, no cwd, no .pth files (so no editable-install finder), and
# only `target` plus the dependencies' folder on sys.path.
CHECK = """
import json, sys
from pathlib import Path
target, site = sys.argv[1:3]
sys.path[:0] = [target, site]
if sys.argv[3] == "editable":
    import site as site_module
    site_module.addsitedir(target)
import sp_drake
from safetensors import safe_open
from sp_drake.shipped import shipped_model_dir
folder = shipped_model_dir()
config = json.loads((folder / "config.json").read_text())
with safe_open(str(folder / "model.safetensors"), framework="np") as f:
    keys = list(f.keys())
    first = f.get_tensor(keys[0])
print(json.dumps({"package": sp_drake.__file__, "folder": str(folder), "config": config,
                  "tensors": len(keys), "first_shape": list(first.shape)}))
"""


def _sources(tmp_path) -> Path:
    """A copy of what the build reads, so that building leaves nothing in the repo."""
    src = tmp_path / "src"
    src.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy2(REPO / name, src / name)
    ignore = shutil.ignore_patterns("__pycache__", "*.pyc")
    shutil.copytree(REPO / "sp_drake", src / "sp_drake", ignore=ignore)
    shutil.copytree(IN_REPO, src / "models" / "sp_default", ignore=ignore)
    return src


def _pip(*args, cwd):
    run = subprocess.run([sys.executable, "-m", "pip", "--disable-pip-version-check",
                          "--no-input", "--no-cache-dir", "-q", *args, "--no-deps",
                          "--no-build-isolation", "--no-index"],
                         cwd=cwd, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def _check(target: Path, mode: str, cwd: Path) -> dict:
    run = subprocess.run([sys.executable, "-I", "-S", "-c", CHECK, str(target), SITE_PACKAGES,
                          mode], cwd=cwd, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    return json.loads(run.stdout)


def test_missing_model_is_a_clear_error(monkeypatch, tmp_path):
    import sp_drake.shipped as shipped

    monkeypatch.setattr(shipped, "INSTALLED", tmp_path / "a")
    monkeypatch.setattr(shipped, "IN_REPO", tmp_path / "b")
    with pytest.raises(CheckpointError, match="shipped model is missing"):
        shipped_model_dir()
    assert shipped_model_dir(missing_ok=True) == tmp_path / "b"


@pytest.mark.skipif(not (IN_REPO / "config.json").is_file(), reason="no shipped model")
def test_source_checkout_uses_the_repo_models_folder():
    assert shipped_model_dir() == IN_REPO


@pytest.mark.slow
@pytest.mark.skipif(not (IN_REPO / "config.json").is_file(), reason="no shipped model")
def test_wheel_carries_the_shipped_model(tmp_path):
    src = _sources(tmp_path)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()

    _pip("wheel", "-w", str(tmp_path / "dist"), str(src), cwd=elsewhere)
    (wheel,) = (tmp_path / "dist").glob("sp_drake-*.whl")
    names = zipfile.ZipFile(wheel).namelist()
    model = {n.split("/", 3)[-1] for n in names if n.startswith("sp_drake/_models/")}
    assert model == set(MODEL_FILES)
    packages = {str(p.parent.relative_to(src)) for p in (src / "sp_drake").rglob("__init__.py")}
    missing = packages - {str(Path(n).parent) for n in names}
    assert not missing, f"packages left out of the wheel (list them in pyproject.toml): {missing}"

    site = tmp_path / "site"
    _pip("install", "--target", str(site), str(wheel), cwd=elsewhere)
    found = _check(site, "wheel", elsewhere)
    assert Path(found["package"]).is_relative_to(site)
    assert Path(found["folder"]) == site / "sp_drake" / "_models" / "sp_default"
    assert found["config"] == json.loads((IN_REPO / "config.json").read_text())
    assert found["tensors"] > 0 and found["first_shape"]

    editable = tmp_path / "editable"
    _pip("install", "--target", str(editable), "--editable", str(src), cwd=elsewhere)
    found = _check(editable, "editable", elsewhere)
    assert Path(found["package"]).is_relative_to(src)
    assert Path(found["folder"]) == src / "models" / "sp_default"
