"""Show that the general bench can fail: one-LSB mutants of a generated general design.

``python -m tb.general.mutation [--spec specs/two_outputs.toml] [--arch pipeline]
[--sims icarus,verilator] [--report reports/mutation_general.md]``

As :mod:`tb.mutation_check`: each mutant edits the generated Verilog text in its own build
directory (``tb/sim_build/mutants/``), the unmutated design must pass and every mutant must make
some test of :mod:`tb.general.cocotb_general` fail, on every simulator. Mutants:

``<port>_plus_one_lsb``
    the output register of ONE output port (the last one of the design) loads its value + 1 on
    every cycle that carries a valid result; the other outputs are untouched;
``ramp_breakpoint_plus_one``
    the first breakpoint constant of the first ramp of x0 (``delta = X - LO·2^(F-T)`` or
    ``HI·2^(F-T) - X``, a constant of the top module) is one unit of the 2^-F grid larger, so
    that ramp starts one input code later (or earlier);
``table_sample_up``
    (designs with a smooth MF only) the first ROM word of a table whose sample S_i is not at
    0 or 1 has S_i one LSB of the port resolution (2^-N, i.e. 2^(M-N) units of the degree's
    2^-M) larger. A change of one unit of 2^-M, M = N + 4 in the fixture, moves the outputs
    by about a sixteenth of an LSB and shows only where it crosses a rounding tie: the
    cocotb streams did not catch it (measured, reports/general.md), which says more about
    the size of the change than about the bench;
``out_valid_not_reset``
    the ``out_valid`` register ignores ``rst``.
"""

from __future__ import annotations

import re
from pathlib import Path

from tb.mutation_check import (MutationSiteNotFound, _check, _line, _ok, _out_valid_not_reset,
                               _plus_one_on_valid, _top, report_markdown)

__all__ = ["DEFAULT_SPEC", "mutants_of", "mutate", "run_all"]

DEFAULT_SPEC = "specs/two_outputs.toml"


def _output_ports(meta) -> list:
    return [p["name"] for p in meta["ports"]
            if p["direction"] == "out" and p["name"] != "out_valid"]


def _signed(value: int, width: int) -> int:
    return value - (1 << width) if value >> (width - 1) & 1 else value


def _const(value: int, width: int) -> str:
    """``$signed(W'hK)`` holding the signed ``value``, one bit wider than ``width`` needs."""
    w = max(width, value.bit_length() + 1, (-value - 1).bit_length() + 1) + 1
    return f"$signed({w}'h{value % (1 << w):x})"


def _ramp_breakpoint_plus_one(text, meta):
    """``assign A = $signed(B ) - $signed(W'hK);`` with B the sign-extended x0 (or its input
    register), the rise side X - LO: K + 1; or ``$signed(W'hK) - $signed(B )``, the fall side
    HI - X: K + 1. The first such site of the top module."""
    a, b = _top(text, meta["name"])
    top = text[a:b]
    ext = {m.group(1) for m in re.finditer(
        r"^\s*assign (\S+) += \{ (\S*x0)\[\d+\], \2 \};", top, re.M)}
    if not ext:
        raise MutationSiteNotFound("no sign-extended x0 feeding a ramp")
    pat = re.compile(r"^(\s*assign \S+ += )(?:\$signed\((\S+) \) ([-+]) \$signed\((\d+)'h"
                     r"([0-9a-f]+)\)|\$signed\((\d+)'h([0-9a-f]+)\) - \$signed\((\S+) \));$",
                     re.M)
    for m in pat.finditer(top):
        if m.group(2) in ext:
            width = int(m.group(4))
            value = _signed(int(m.group(5), 16), width)
            value += 1 if m.group(3) == "-" else -1          # X - (K + 1), X + (-K - 1)
            repl = f"{m.group(1)}$signed({m.group(2)} ) {m.group(3)} {_const(value, width)};"
        elif m.group(8) in ext:
            width = int(m.group(6))
            value = _signed(int(m.group(7), 16), width) + 1
            repl = f"{m.group(1)}{_const(value, width)} - $signed({m.group(8)} );"
        else:
            continue
        top = top[:m.start()] + repl + top[m.end():]
        return text[:a] + top + text[b:]
    raise MutationSiteNotFound("no ramp breakpoint constant on x0")


def _table_sample_up(text, meta):
    """The first ROM word of a smooth MF's table whose sample S_i lies in
    [2^(M-N), 2^M - 2^(M-N)): S_i + 2^(M-N), one LSB at the input and output resolution 2^-N
    (a word is {D_i, S_i}, S_i in the low M + 1 bits, docs/numerics.md §2.1; D_i is left
    alone, so every input of segment i gets a degree 2^-N higher)."""
    g = meta["general"]
    m_bits, n = int(g["m"]), int(g["n"])
    low, step = (1 << (m_bits + 1)) - 1, 1 << max(0, m_bits - n)
    word = re.compile(r"^(\s*)(\S+)\[(\d+)\] = (\d+)'h([0-9a-f]+);$", re.M)
    for m in word.finditer(text):
        width, value = int(m.group(4)), int(m.group(5), 16)
        if step <= (value & low) < (1 << m_bits) - step:
            repl = f"{m.group(1)}{m.group(2)}[{m.group(3)}] = {width}'h{value + step:x};"
            return text[:m.start()] + repl + text[m.end():]
    raise MutationSiteNotFound("no table ROM word with 2^(M-N) <= S_i < 2^M - 2^(M-N)")


def mutants_of(design) -> dict:
    """The mutants that apply to ``design`` (a :class:`tb.launch.Design`), by label."""
    port = _output_ports(design.meta)[-1]
    out = {f"{port}_plus_one_lsb": lambda text, meta: _plus_one_on_valid(text, meta, port)}
    x0 = design.meta["general"]["inputs"][0]["mfs"]
    if any(mf["kind"] in ("rt", "lt", "tri", "trap") for mf in x0):
        out["ramp_breakpoint_plus_one"] = _ramp_breakpoint_plus_one
    if any(mf.get("table_bits") for inp in design.meta["general"]["inputs"] for mf in inp["mfs"]):
        out["table_sample_up"] = _table_sample_up
    out["out_valid_not_reset"] = _out_valid_not_reset
    return out


def mutate(design, label: str):
    """A copy of ``design`` with the mutant ``label`` applied."""
    from tb.launch import Design

    text = mutants_of(design)[label](design.verilog, design.meta)
    if text == design.verilog:
        raise MutationSiteNotFound(f"{label} changed nothing")
    return Design(name=design.name, verilog=text, meta=design.meta)


def run_all(*, spec: str, arch: str, sims, seed: int = 11, random_samples: int = 1000,
            short: int = 400) -> list:
    """Every mutant of the design of ``spec`` on every simulator; one row per run."""
    import warnings

    from golden.spec import SpecWarning
    from tb.launch import generate

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        design = generate("tsfimm", arch=arch, spec=spec)
    params = design.meta["parameters"]
    env = {"TB_DESIGN": "tsfimm", "TB_ARCH": arch, "TB_N": params["n"], "TB_T": params["t"],
           "TB_SPEC": str(Path(spec).resolve()), "TB_SEED": seed, "TB_RANDOM": random_samples,
           "TB_SHORT": short}
    rows = []
    for sim in sims:
        for label in ["none"] + list(mutants_of(design)):
            d = design if label == "none" else mutate(design, label)
            rows.append(_check(d, sim=sim, label=label,
                               test_module="tb.general.cocotb_general", env=env))
            print(_line(rows[-1]), flush=True)
    return rows


def main(argv=None) -> int:
    """``python -m tb.general.mutation``: run, optionally write the report."""
    import argparse

    ap = argparse.ArgumentParser(prog="python -m tb.general.mutation",
                                 description="the general bench catches mutants of a general "
                                             "design's Verilog")
    ap.add_argument("--spec", default=None, help=f"the v2 spec (default {DEFAULT_SPEC})")
    ap.add_argument("--arch", default="oneshot", choices=("oneshot", "pipeline"))
    ap.add_argument("--sims", default="icarus,verilator")
    ap.add_argument("--report", default="", help="also write a Markdown table here")
    args = ap.parse_args(argv)
    sims = [s for s in args.sims.split(",") if s]
    spec = args.spec or DEFAULT_SPEC
    rows = run_all(spec=spec, arch=args.arch, sims=sims)
    if args.report:
        command = (f"python -m tb.general.mutation --spec {spec} --arch {args.arch} "
                   f"--sims {','.join(sims)}")
        text = report_markdown(rows, command).replace(
            "# Mutation check: the benches catch one-LSB changes of the generated Verilog",
            "# Mutation check of the general bench: one-LSB changes of a general design")
        path = Path(args.report)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text.replace("`tb/mutation_check.py`", "`tb/general/mutation.py`"))
    bad = [r for r in rows if not _ok(r)]
    print(f"mutation check (general): {len(rows)} runs, {len(bad)} not as expected")
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
