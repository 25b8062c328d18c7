"""Generate, build and run one RTL-in-the-loop configuration (:mod:`tb.loop.cocotb_loop`).

Used by the pytest launcher (``tb/test_loop.py``) and by ``python -m tb.loop``. The top is
``hdl_gen.generate.build("fuzzypi3", arch=..., n=..., t=...)`` (the paper's controller with the
per-joint torque limits of docs/spec.md §6, the three joints on one time-multiplexed core); it
is built in the same directory as the other benches of
that configuration (``tb/sim_build/fuzzypi3_<arch>_n<N>_t<T>_<sim>/``, see
:func:`tb.launch.config_name`), so a configuration is compiled once whichever bench comes first;
``python -m tb.loop`` uses its own (suffix ``_robot``) so that a long run does not hold the
shared directory's lock.
"""

from __future__ import annotations

import dataclasses
import time

from tb.launch import SIM_BUILD, SIMULATORS, build, config_name, generate, run, waves_requested
from tb.loop.cocotb_loop import STREAM
from tb.loop.settings import LoopSettings

__all__ = ["ARCHS", "ENGINES", "TEST_MODULE", "LoopRun", "run_loop"]

#: Architectures of the Fuzzy-PI tops.
ARCHS = ("oneshot", "pipeline")
#: How the top is driven: the cocotb scheduler, or ctypes calls (tb.loop.direct).
ENGINES = ("cocotb", "direct")
#: The cocotb module.
TEST_MODULE = "tb.loop.cocotb_loop"


@dataclasses.dataclass
class LoopRun:
    """Outcome of one run.

    Attributes
    ----------
    sim, arch : str
    n, t : int
    settings : LoopSettings
    record : dict or None
        The ``closed_loop`` summary record of the cocotb test (None if it wrote none).
    failures : dict
        cocotb test name -> failure message, for the tests that failed.
    build_seconds : float
        Compile time (0 when the build directory was up to date).
    run_seconds : float
        Wall time of the simulator process (start-up, golden tables, loop).
    wall_seconds : float
        Generate, build and run together.
    name : str
        Top-level module name.
    """

    sim: str
    arch: str
    n: int
    t: int
    settings: LoopSettings
    record: dict | None
    failures: dict
    build_seconds: float
    run_seconds: float
    wall_seconds: float
    name: str

    @property
    def passed(self) -> bool:
        """No cocotb failure and a record with zero mismatches over every sample."""
        r = self.record
        return (not self.failures and r is not None and r["mismatches"] == 0
                and r["apply_error"] is None and r["checked_valid"] == self.settings.samples)


def run_loop(*, sim: str, arch: str, n: int, t: int = 10, settings: LoopSettings,
             tag: str = "", verilog_mutant: str | None = None,
             quiet: bool = False, engine: str = "cocotb") -> LoopRun:
    """Run the closed loop of one configuration; never raises on a mismatch (see ``passed``).

    Parameters
    ----------
    sim : {"icarus", "verilator"}
    arch : {"oneshot", "pipeline"}
    n, t : int
        Resolutions N and T of the controllers.
    settings : LoopSettings
        Samples and the optional mutant.
    tag : str
        Build-directory suffix; empty shares the directory of the configuration's other
        benches. A long run holds its directory's lock throughout, so the command line gives
        its own (``robot``).
    verilog_mutant : str, optional
        A mutant of :mod:`tb.loop.mutant` to simulate instead of the generated Verilog (built
        in its own directory, suffix ``mutant_<name>``); the run must then fail.
    quiet : bool
        Send the simulator's output to ``test.log`` in the build directory.
    engine : {"cocotb", "direct"}
        ``"direct"`` (Verilator only) calls the Verilated top through ctypes
        (:mod:`tb.loop.direct`) instead of the cocotb scheduler.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, not {engine!r}")
    if engine == "direct" and sim != "verilator":
        raise ValueError(f"engine direct runs on verilator, not {sim!r}")
    if sim not in SIMULATORS:
        raise ValueError(f"sim must be one of {', '.join(SIMULATORS)}, not {sim!r}")
    if arch not in ARCHS:
        raise ValueError(f"arch must be one of {', '.join(ARCHS)}, not {arch!r}")
    if not isinstance(settings, LoopSettings):
        raise TypeError(f"settings must be a LoopSettings, not {settings!r}")
    t0 = time.perf_counter()
    design = generate("fuzzypi3", arch=arch, n=n, t=t)
    if verilog_mutant is not None:
        from tb.loop.mutant import mutate

        design = mutate(design, mutant=verilog_mutant)
        tag = "_".join(x for x in (tag, "mutant", verilog_mutant) if x)
    if engine == "direct":
        from tb.loop.direct import run_direct

        record, build_s = run_direct(gen=design, settings=settings,
                                     log=lambda m: print(m, flush=True))
        wall = time.perf_counter() - t0
        return LoopRun(sim=sim, arch=arch, n=n, t=t, settings=settings, record=record,
                       failures={}, build_seconds=build_s,
                       run_seconds=wall - build_s, wall_seconds=wall, name=design.name)
    waves = waves_requested()
    build_dir = SIM_BUILD / config_name("fuzzypi3", sim=sim, arch=arch, n=n, t=t, tag=tag,
                                        waves=waves)
    handle = build(design, sim=sim, build_dir=build_dir, waves=waves)
    env = {"TB_DESIGN": "fuzzypi3", "TB_ARCH": arch, "TB_N": n, "TB_T": t} | settings.env()
    result = run(handle, test_module=TEST_MODULE, env=env, quiet=quiet, check=False)
    records = [s for s in result.summaries if s.get("stream") == STREAM]
    failures = result.failed
    if not result.tests:
        failures = {"(none)": "the simulator ran no cocotb test"}
    return LoopRun(sim=sim, arch=arch, n=n, t=t, settings=settings,
                   record=records[-1] if records else None, failures=failures,
                   build_seconds=handle["build_seconds"], run_seconds=result.seconds,
                   wall_seconds=time.perf_counter() - t0, name=design.name)
