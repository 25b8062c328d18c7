"""One line that names the machine, for the benchmarks and reports of the golden model."""

from __future__ import annotations

import os
import platform

import numpy as np

__all__ = ["cpu_model", "machine"]


def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` knows."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def machine() -> str:
    """One line naming the CPU, the OS and the Python/numpy versions."""
    cpu = cpu_model()
    cores = os.cpu_count() or 1
    return (f"{cpu} ({cores} cores), {platform.system()} "
            f"{platform.machine()}; Python {platform.python_version()}, numpy {np.__version__}")
