"""Loading the optional learned models (LaMa, Stable Diffusion) from local files only.

Nothing is downloaded: a model runs only when the user names its weights, and `diffusers`
is imported only then, so the package works without it. Every failure is one SPError that
says what to pass or install.
"""

from pathlib import Path

from sp_drake.errors import CheckpointError, ConfigError


def local_weights(path: str, what: str, flag: str) -> Path:
    if not path:
        raise ConfigError(f"{what} needs local weights: pass {flag} PATH "
                          "(nothing is downloaded)")
    p = Path(path)
    if not p.exists():
        raise CheckpointError(f"{what}: weights {p} do not exist")
    return p


def diffusers_pipeline(kind: str, path: str, flag: str):
    """A diffusers pipeline (`inpaint` or `img2img`) from a local model folder, on CPU."""
    weights = local_weights(path, f"Stable Diffusion {kind}", flag)
    try:
        import diffusers
    except ImportError:
        raise ConfigError(f"Stable Diffusion {kind} needs the optional packages diffusers "
                          "and transformers (pip install diffusers transformers)") from None
    cls = {"inpaint": diffusers.StableDiffusionInpaintPipeline,
           "img2img": diffusers.StableDiffusionImg2ImgPipeline}[kind]
    try:
        pipe = cls.from_pretrained(str(weights), local_files_only=True)
    except (OSError, ValueError) as e:
        raise CheckpointError(f"{weights}: not a diffusers {kind} model folder ({e})") from None
    pipe.set_progress_bar_config(disable=True)
    return pipe


def torchscript_model(path: str, what: str, flag: str):
    """A TorchScript module (code and tensors; unlike a pickle it runs no Python)."""
    import torch

    weights = local_weights(path, what, flag)
    try:
        return torch.jit.load(str(weights), map_location="cpu").eval()
    except (RuntimeError, ValueError) as e:
        raise CheckpointError(f"{weights}: not a TorchScript {what} model ({e})") from None
