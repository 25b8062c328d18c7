"""``python -m tb.simulate``: simulate one generated design against the golden model (``make sim``).

It takes the generator's options (:mod:`hdl_gen.options`: ``--design --arch --n --t --spec
--fis --fll --stages --name --divider --rules --fmax --target`` ...) and builds exactly the
module that ``python -m hdl_gen generate`` writes for the same arguments (N and T default to the
spec's), then runs every cocotb test of the design on Icarus or Verilator, every output
compared with the golden model on every cycle. A TS-FIM of any system (the paper's controller,
a v1 or v2 ``--spec``, ``--fis``, ``--fll``) runs the one TS-FIM bench :mod:`tb.cocotb_tsfimm`
against ``golden.general.model`` (every output port), the bench reading the system from the
same file (:mod:`tb.tsfim_golden`); a ``fuzzypi`` runs
:mod:`tb.fuzzypi.cocotb_fuzzypi` (around a general system too, its plans from the v2 texts the
generator states); a ``--channels C`` top (``fuzzypi3`` too) runs
:mod:`tb.fuzzypi.cocotb_channels` (``run_channels``, one plan per channel). An ``--interface
axis`` top runs the
AXI4-Stream benches of :mod:`tb.axis.cocotb_axis` (cocotbext-axi source, sink and monitor,
random gaps and back-pressure, resets mid-stream).

Output: one line per result, e.g. ``tsfimm_os_n12_t4_s1a2b3c4d (verilator): 8 cocotb tests
passed, 41,290 valid outputs checked over 52,118 cycles, 0 mismatches (build 14.2 s, run
3.1 s)``; with ``--waves`` (or ``WAVES=1``) one more line names the wave file. The simulator's
own output goes to ``build.log`` / ``test.log`` in the build directory. Exit code 0 when every
output matched, 1 when a test failed (one line per failed test and the log's path), 2 for bad
parameters (one line naming the parameter).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

__all__ = ["DESIGNS", "TEST_MODULES", "CHANNELS_MODULE", "AXIS_MODULE", "MIN_SAMPLES", "parser", "main"]

#: cocotb module and number of tests of each design this command simulates.
#: The same for a ``--channels C`` top (``fuzzypi --channels C``, ``fuzzypi3``).
CHANNELS_MODULE = ("tb.fuzzypi.cocotb_channels", 3)
TEST_MODULES = {"tsfimm": ("tb.cocotb_tsfimm", 8),
                "fuzzypi": ("tb.fuzzypi.cocotb_fuzzypi", 7),
                "fuzzypi3": CHANNELS_MODULE}
DESIGNS = tuple(TEST_MODULES)
#: The same for an ``--interface axis`` top (any of :data:`DESIGNS`).
AXIS_MODULE = ("tb.axis.cocotb_axis", 6)
#: Fewest samples of ``--random`` and ``--short`` (a stream with gaps needs both valid and idle
#: cycles).
MIN_SAMPLES = 100


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m tb.simulate``."""
    from hdl_gen.options import add_generator_args

    from .launch import SIMULATORS

    p = _Parser(prog="python -m tb.simulate",
                description="Generate one design as `python -m hdl_gen generate` would and "
                            "check it against the golden model in cocotb, every output on "
                            "every cycle.")
    add_generator_args(p, designs=DESIGNS, design_default="tsfimm")
    p.add_argument("--sim", choices=SIMULATORS, default="verilator",
                   help="simulator (default verilator)")
    p.add_argument("--seed", type=int, default=None,
                   help="seed of the random stimuli, an integer >= 0")
    p.add_argument("--random", type=int, default=None, metavar="K",
                   help=f"samples of the long random stream, >= {MIN_SAMPLES} (default: "
                        "20000 on Verilator, 2500 on Icarus; a system from a file 50000 and 3000; "
                        "an AXI4-Stream top 8000 and 1500)")
    p.add_argument("--short", type=int, default=None, metavar="K",
                   help=f"samples of each shorter stream, >= {MIN_SAMPLES}")
    p.add_argument("--waves", action="store_true", default=None,
                   help="record a wave file (also WAVES=1)")
    return p


def _at_least(name, value, low):
    if value is not None and value < low:
        raise ValueError(f"--{name} must be an integer >= {low}, not {value}")


def _wave_file(build_dir: Path, since: float):
    found = [p for ext in ("fst", "vcd") for p in build_dir.glob(f"*.{ext}")
             if p.stat().st_mtime >= since - 1]
    return max(found, key=lambda p: p.stat().st_mtime) if found else None


def _first_line(text) -> str:
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    return lines[0] if lines else "failed"


def main(argv=None) -> int:
    """Entry point; returns the exit code."""
    import time

    from hdl_gen.cli import build_from_args

    from . import matrix
    from .launch import SIM_BUILD, Design, build, config_name, run, waves_requested

    p = parser()
    args = p.parse_args(argv)
    from golden.spec import one_line_warnings

    one_line_warnings(p.prog)
    prog = p.prog
    try:
        _at_least("seed", args.seed, 0)
        for name in ("random", "short"):
            _at_least(name, getattr(args, name), MIN_SAMPLES)
        gen = build_from_args(args)
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        return 2
    params = gen.meta["parameters"]
    waves = waves_requested() if args.waves is None else True
    design = Design(name=gen.name, verilog=gen.verilog, meta=gen.meta)
    build_dir = SIM_BUILD / config_name(gen.name, sim=args.sim, waves=waves)
    n, t = params["n"], params["t"]
    axis = "axis" in gen.meta
    source = args.spec or getattr(args, "fis", None) or getattr(args, "fll", None)
    spec = os.path.abspath(source) if source else ""
    random_samples, short = (matrix.SAMPLES if not source or args.design != "tsfimm"
                             else matrix.FULL_SYSTEM_SAMPLES)[args.sim]
    if axis:
        from .axis.configs import SAMPLES as AXIS_SAMPLES

        random_samples, short = AXIS_SAMPLES[args.sim]
        if "general" in gen.meta and not spec:   # the paper's: the v2 text the generator built
            spec_file = build_dir / "spec.toml"
            build_dir.mkdir(parents=True, exist_ok=True)
            if not spec_file.exists() or spec_file.read_text() != gen.meta["spec_toml"][0]:
                spec_file.write_text(gen.meta["spec_toml"][0])
            spec = str(spec_file)
    env = {"TB_DESIGN": args.design, "TB_ARCH": params["arch"], "TB_N": n, "TB_T": t,
           "TB_SPEC": spec,
           "TB_SEED": args.seed if args.seed is not None else 20260 + 100 * n + t,
           "TB_RANDOM": args.random or random_samples, "TB_SHORT": args.short or short}
    print(f"{gen.name}: {args.design} {params['arch']}, N = {n}, T = {t}, latency "
          f"{gen.meta['latency']}, spec {source or 'the paper'}"
          f"{', AXI4-Stream' if axis else ''}; building for {args.sim} "
          f"in {_rel(build_dir)} ...", file=sys.stderr, flush=True)
    try:
        handle = build(design, sim=args.sim, build_dir=build_dir, waves=waves, quiet=True)
    except Exception as exc:     # the simulator's compiler failed: its log says why
        print(f"{prog}: {gen.name}: the {args.sim} build failed ({_first_line(exc)}); see "
              f"{_rel(build_dir / 'build.log')}", file=sys.stderr)
        return 1
    if axis:
        module, expected = AXIS_MODULE
    elif int(gen.meta.get("channels", 1)) > 1:
        module, expected = CHANNELS_MODULE
    else:
        module, expected = TEST_MODULES[args.design]
    started = time.time()
    result = run(handle, test_module=module, env=env, quiet=True, check=False)
    log = _rel(build_dir / "test.log")
    mismatches = result.total("mismatches")
    if not result.tests:
        print(f"{prog}: {gen.name} ({args.sim}): the simulator ran no cocotb test; see {log}",
              file=sys.stderr)
        return 1
    if result.failed or mismatches or len(result.tests) != expected:
        for test, message in result.failed.items():
            print(f"FAIL {gen.name} ({args.sim}) {test}: {_first_line(message)}",
                  file=sys.stderr)
        if len(result.tests) != expected:
            print(f"FAIL {gen.name} ({args.sim}): {len(result.tests)} cocotb tests ran, "
                  f"{expected} expected", file=sys.stderr)
        print(f"{gen.name} ({args.sim}): {len(result.failed)} of {len(result.tests)} cocotb "
              f"tests failed, {mismatches:,} mismatching outputs; log: {log}", file=sys.stderr)
        return 1
    print(f"{gen.name} ({args.sim}): {len(result.tests)} cocotb tests passed, "
          f"{result.total('checked_valid'):,} valid outputs checked against the golden model "
          f"over {result.total('cycles'):,} cycles, 0 mismatches (build "
          f"{handle['build_seconds']:.1f} s{'' if handle['built'] else ', reused'}, run "
          f"{result.seconds:.1f} s)")
    if waves:
        wave = _wave_file(build_dir, started)
        print(f"waves: {_rel(wave)}" if wave else
              f"waves: none written in {_rel(build_dir)} (see {log})")
    return 0


def _rel(path) -> str:
    path = Path(path)
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


if __name__ == "__main__":
    sys.exit(main())
