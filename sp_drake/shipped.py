"""Where the shipped SP model is. A wheel carries it inside the package as
`sp_drake/_models/sp_default`; a source checkout or an editable install reads the repo's
`models/sp_default`, its one copy (pyproject.toml maps one onto the other)."""

from pathlib import Path

from sp_drake.errors import CheckpointError

_PACKAGE = Path(__file__).resolve().parent
INSTALLED = _PACKAGE / "_models" / "sp_default"
IN_REPO = _PACKAGE.parent / "models" / "sp_default"
# What read_model needs from a model folder.
_NEEDED = ("model.safetensors", "config.json")


def shipped_model_dir(missing_ok: bool = False) -> Path:
    """The folder of the shipped model. When neither place has it: CheckpointError, or with
    `missing_ok` the repo's place (for callers that only ask whether it is there)."""
    for folder in (INSTALLED, IN_REPO):
        if all((folder / name).is_file() for name in _NEEDED):
            return folder
    if missing_ok:
        return IN_REPO
    raise CheckpointError(
        f"the shipped model is missing: neither {INSTALLED} nor {IN_REPO} holds "
        f"{' and '.join(_NEEDED)}; train one with `sp-drake train` or pass a checkpoint path")
