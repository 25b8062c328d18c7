"""Configuration of a cocotb bench, read from the ``TB_*`` environment variables.

The pytest launchers (:mod:`tb.launch`) set these variables; a cocotb module reads them with
:meth:`BenchConfig.from_env`:

=================  ==========================================================================
``TB_META``        path of the generator's meta JSON (latency, ports, parameters)
``TB_DESIGN``      design name (``tsfimm``, ``fp2f``, ...)
``TB_ARCH``        ``oneshot`` or ``pipeline`` (empty for the binary32 units)
``TB_N``, ``TB_T`` resolutions N and T
``TB_SPEC``        the system's file (TOML spec; ``.fis``/``.fll`` for the TS-FIM bench);
                   empty for the paper's controller
``TB_SEED``        seed of every random stimulus (printed in the log)
``TB_RANDOM``      random samples of the long one-per-clock stream
``TB_SHORT``       samples of each shorter stream (valid gaps, resets, unit tests)
``TB_SUMMARY``     JSON-lines file where each checked stream appends its counts
=================  ==========================================================================
"""

from __future__ import annotations

import dataclasses
import json
import os
from pathlib import Path

__all__ = ["BenchConfig"]


def _int_env(name: str, default: int | None) -> int | None:
    raw = os.environ.get(name, "").strip()
    if not raw:
        return default
    try:
        return int(raw, 0)
    except ValueError:
        raise ValueError(f"{name} must be an integer, not {raw!r}") from None


@dataclasses.dataclass(frozen=True)
class BenchConfig:
    """What one simulator run tests.

    Attributes
    ----------
    meta : dict
        The generator's meta data of the top under test.
    design, arch : str
    n, t : int or None
    spec_path : str
        TOML spec file, or ``""`` for the paper's controller.
    seed : int
    random_samples, short_samples : int
    grid_step : int
        The MSE grid's stride: every ``grid_step``-th point of each input's axis (and its
        last), ``TB_GRID_STEP``; 1 (default) the whole grid.
    """

    meta: dict
    design: str
    arch: str
    n: int | None
    t: int | None
    spec_path: str
    seed: int
    random_samples: int
    short_samples: int
    grid_step: int = 1

    @classmethod
    def from_env(cls) -> "BenchConfig":
        meta_path = os.environ.get("TB_META", "")
        if not meta_path:
            raise RuntimeError("TB_META is not set: run the bench through its pytest launcher")
        meta = json.loads(Path(meta_path).read_text())
        return cls(meta=meta, design=os.environ.get("TB_DESIGN", ""),
                   arch=os.environ.get("TB_ARCH", ""), n=_int_env("TB_N", None),
                   t=_int_env("TB_T", None), spec_path=os.environ.get("TB_SPEC", ""),
                   seed=_int_env("TB_SEED", 1), random_samples=_int_env("TB_RANDOM", 2000),
                   short_samples=_int_env("TB_SHORT", 1000),
                   grid_step=max(1, _int_env("TB_GRID_STEP", 1)))

    @property
    def divider(self) -> str:
        """The TS-FIM divider the top was generated with (``binary32`` unless stated; ``fixed``
        for a Fuzzy-PI around a general system that states none, a ``wtsum`` one)."""
        default = "fixed" if "system" in self.meta else "binary32"
        return self.meta.get("parameters", {}).get("divider", default)

    def system_plans(self) -> tuple:
        """A Fuzzy-PI around general systems (``meta["system"]``): the
        ``golden.general.plan.make_system_plan`` of each joint, from the v2 texts the generator states
        (``meta["spec_toml"]``: one, or three with the joints' limits); of a ``--channels C``
        top, the C plans of its one text (``make_channel_plans``)."""
        from golden.general.spec_toml import loads_system
        from golden.general.plan import make_channel_plans

        systems = [loads_system(text, source=f"spec_toml[{j}]")
                   for j, text in enumerate(self.meta["spec_toml"])]
        channels = int(self.meta.get("channels", 1))
        if channels > 1:
            # one plan per channel, its own constants from [[fuzzypi.channels]]
            return make_channel_plans(systems[0], channels)
        return tuple(make_channel_plans(system)[0] for system in systems)

    @property
    def latency(self) -> int:
        """Latency stated by the generator (never hard-coded in a bench)."""
        return int(self.meta["latency"])

    def plan(self):
        """The Fuzzy-PI plan of the top (joint 0 of ``fuzzypi3``): :meth:`system_plans` of the
        systems the generator states (``meta["system"]``, ``meta["spec_toml"]``), a
        ``golden.plan.GeneralControllerPlan``."""
        if "system" not in self.meta:
            raise ValueError(f"{self.meta.get('name', 'this top')}: its meta states no system "
                             f"(not a Fuzzy-PI top)")
        return self.system_plans()[0]

    def rng(self, salt: int = 0):
        """A numpy generator seeded from ``TB_SEED`` and a per-test ``salt``."""
        import numpy as np

        return np.random.default_rng([self.seed, salt])
