"""What machine a benchmark ran on, recorded beside its figures."""

import os
import platform
from importlib.metadata import version


def machine_info() -> dict:
    cpu = ""
    try:
        for line in open("/proc/cpuinfo"):
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": cpu or platform.processor(), "cores": os.cpu_count(),
            "python": platform.python_version(), "drake": version("drake"),
            "torch": version("torch")}
