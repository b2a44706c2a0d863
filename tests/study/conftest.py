"""Small studies made from synthetic images, and a real study server on a free port:
in a thread of the test process, or `sp-drake study serve` in a process of its own."""

import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

from sp_drake.study.make import StudyImage, write_study
from sp_drake.study.server import StudyServer

# Labels that would be easy to spot in a page if they leaked.
METHODS = ["methodalpha", "methodbeta", "methodgamma"]


def synthetic_images(n: int, size=(24, 32)) -> list[StudyImage]:
    """`n` tiny images; each method's mask is a different band, so overlays differ."""
    rng = np.random.default_rng(0)
    h, w = size
    images = []
    for i in range(n):
        rgb = rng.integers(0, 255, (h, w, 3), dtype=np.uint8)
        masks = {}
        for j, m in enumerate(METHODS):
            mask = np.zeros((h, w), bool)
            mask[j * h // 3:(j + 1) * h // 3] = True
            masks[m] = mask
        images.append(StudyImage(f"sample-{i}", "cushion", rgb, masks))
    return images


def make_tiny_study(root, *, images: int = 6, per_participant: int = 3, seed: int = 0):
    return write_study(synthetic_images(images), root, methods=list(METHODS),
                       sources={"from": "test", "methods": {m: {} for m in METHODS}},
                       per_participant=per_participant, seed=seed)


@pytest.fixture
def tiny_study(tmp_path):
    return make_tiny_study(tmp_path / "study")


@pytest.fixture
def server(tiny_study):
    """The study served on 127.0.0.1 on a free port, in a thread of this process."""
    srv = StudyServer(tiny_study.root, port=0)
    thread = threading.Thread(target=srv.serve_forever, daemon=True)
    thread.start()
    yield srv
    srv.shutdown()
    thread.join(timeout=5)


def serve_in_process(root) -> tuple[subprocess.Popen, str]:
    """`sp-drake study serve` in its own process on a free port; (process, base URL)."""
    # Ctrl-C must reach it even when the tests run as a background job, whose SIGINT a
    # shell sets to "ignore" (a Python started so never raises KeyboardInterrupt).
    proc = subprocess.Popen([sys.executable, "-m", "sp_drake.cli", "study", "serve",
                             str(root), "--port", "0"], stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    line = proc.stdout.readline()
    assert "participants open http://127.0.0.1:" in line, line
    return proc, line.split()[-1].rstrip("/")


def stop_served(proc: subprocess.Popen) -> int:
    """Ctrl-C, as a person stops it; its exit status (killed if it does not stop)."""
    proc.send_signal(signal.SIGINT)
    try:
        return proc.wait(timeout=10)
    finally:
        proc.kill()
        proc.stdout.close()


@pytest.fixture
def served_url(tiny_study):
    """The base URL of the tiny study served by the CLI in its own process, so that the
    test process runs no server threads."""
    proc, url = serve_in_process(tiny_study.root)
    yield url
    stop_served(proc)
