"""One line that names the machine, for the benchmarks and reports of the golden model."""

from __future__ import annotations

import os
import platform

import numpy as np

__all__ = ["machine"]


def machine() -> str:
    """One line naming the CPU, the OS and the Python/numpy versions."""
    cpu = platform.processor() or ""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    cores = os.cpu_count() or 1
    return (f"{cpu or platform.machine()} ({cores} cores), {platform.system()} "
            f"{platform.machine()}; Python {platform.python_version()}, numpy {np.__version__}")
