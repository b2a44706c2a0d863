"""Load triton (if installed) before the first VTK render.

The headless renderer runs on Mesa's llvmpipe, which brings its own LLVM; the CUDA build of
torch ships triton, which brings another. Importing triton *after* a render has run
crashes the process (segmentation fault while triton loads `libtriton`), and torch imports
triton lazily (e.g. `import torchvision.models` -> `torch._dynamo`), so a script that renders
and then uses a model dies. In the other order both work, so the renderer loads triton
first (~0.2 s, once).
"""

import importlib.util
import logging

logger = logging.getLogger(__name__)


def load_triton_first() -> None:
    if importlib.util.find_spec("triton") is None:
        return
    try:
        import triton  # noqa: F401
    except ImportError as e:  # a broken triton cannot crash a render either
        logger.debug("triton present but not importable: %s", e)
