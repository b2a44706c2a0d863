"""What machine a benchmark ran on, recorded beside its figures: two machines that both
call themselves "AMD EPYC" can differ by 2x (clock, AVX-512), so those are recorded too."""

import os
import platform
from importlib.metadata import version

VECTOR_FLAGS = ("avx2", "avx512f", "avx512_bf16", "amx_bf16")


def _cpuinfo() -> dict:
    fields = {}
    try:
        for line in open("/proc/cpuinfo"):
            key, _, value = line.partition(":")
            fields.setdefault(key.strip(), value.strip())
    except OSError:
        pass
    return fields


def machine_info() -> dict:
    cpu = _cpuinfo()
    flags = set(cpu.get("flags", "").split())
    return {"cpu": cpu.get("model name") or platform.processor(), "cores": os.cpu_count(),
            "mhz": round(float(cpu["cpu MHz"])) if "cpu MHz" in cpu else None,
            "vector": [f for f in VECTOR_FLAGS if f in flags],
            "python": platform.python_version(), "drake": version("drake"),
            "torch": version("torch")}
