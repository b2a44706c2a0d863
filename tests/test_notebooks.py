"""The notebooks run top to bottom (executed with nbclient, outputs discarded)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from sp_drake.perception.placer import SemanticPlacer

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"


@pytest.mark.slow
@pytest.mark.parametrize("name", ["semantic_placement.ipynb", "esp_episode.ipynb"])
def test_notebook_executes(name, tmp_path):
    if name == "semantic_placement.ipynb" and not SemanticPlacer.has_default():
        pytest.skip("the notebook uses the shipped model, which is not in models/sp_default")
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(tmp_path)}}).execute()
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors
