"""Show that the benches can fail: one-LSB and control mutants of the generated Verilog.

``python -m tb.mutation_check [--n 8] [--t 4] [--arch oneshot] [--sims icarus,verilator]
[--report reports/mutation.md]``

Each mutant is a small edit of the generated Verilog text, written to its own build directory
(``tb/sim_build/mutant_*``; the generator and ``rtl_out/`` are untouched). The unmutated
design must pass and every mutant must be caught (some cocotb test fails) on every simulator;
the script exits 1 otherwise. Not part of the CI selection (it is not collected by pytest).

TS-FIMM mutants:

``vd_plus_one_lsb``
    the output register loads ``vd + 1`` on every cycle that carries a valid result;
``f2fp_tiny_threshold``
    the F2FP flushes to 0 from one binade higher, so results that should round to +-1 LSB
    become 0 (a one-LSB change of the rounding inside the datapath);
``vd_not_cleared``
    ``vd`` is no longer forced to 0 on cycles without a valid result;
``out_valid_not_reset``
    the ``out_valid`` register ignores ``rst``.

With ``--divider fixed`` the TS-FIMM is generated with the fixed divider and
``f2fp_tiny_threshold`` (there is no F2FP) gives way to

``fixed_tie_rounding``
    the rounding bias of a negative quotient loses its −1 (``~A`` becomes ``−A``), so exact
    halves of negative quotients round away from +inf: one LSB, on ties only;
``fixed_last_step_strict``
    the last step of the fixed divider subtracts only when the remainder exceeds the divisor
    (``>`` for ``>=``): exact quotients come out one LSB low.

binary32 unit mutant (FP2F, FDiv, F2FP): ``output_plus_one_lsb``, the registered output plus
one unit in the last place on valid cycles.

``--rules active`` checks the active-rule TS-FIMM with the same mutants and one of its own:

``segment_bound_low``
    the segment finder of x0 compares its first bound one LSB (of the 2^-F grid) lower, so the
    input just below that breakpoint is given the next segment and loses a non-zero degree.

General designs (spec v2) have their own mutants and command: ``python -m tb.general.mutation``
(:mod:`tb.general.mutation`, which reuses this module's helpers).
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
from pathlib import Path

__all__ = ["EXCLUDED_OPTIONS", "MutationSiteNotFound", "TSFIMM_MUTANTS", "FIXED_MUTANTS",
           "UNIT_MUTANTS", "ACTIVE_MUTANTS", "mutate", "parser", "main"]


class MutationSiteNotFound(RuntimeError):
    """The generated Verilog does not hold the text a mutant edits."""


def _top(text: str, name: str) -> tuple:
    """(start, end) of the top module's text."""
    m = re.search(rf"^module {re.escape(name)}\(.*?^endmodule", text, re.S | re.M)
    if m is None:
        raise MutationSiteNotFound(f"no module {name}")
    return m.start(), m.end()


def _sub(pattern, repl, text, what, count=1, flags=0):
    new, k = re.subn(pattern, repl, text, count=count, flags=flags)
    if k == 0:
        raise MutationSiteNotFound(what)
    return new


def _register_source(top_text: str, port: str) -> str:
    m = re.search(rf"^\s*{re.escape(port)} <= (\S+) ;", top_text, re.M)
    if m is None:
        raise MutationSiteNotFound(f"no register assignment '{port} <= ...'")
    return m.group(1)


def _plus_one_on_valid(text, meta, port):
    """``port <= src + out_valid_next``: one LSB more exactly on cycles with a valid result."""
    a, b = _top(text, meta["name"])
    top = text[a:b]
    width = next(p["width"] for p in meta["ports"] if p["name"] == port)
    src = _register_source(top, port)
    ov = _register_source(top, "out_valid")
    top = _sub(rf"^(\s*){re.escape(port)} <= {re.escape(src)} ;",
               lambda m: f"{m.group(1)}{port} <= {src}  + {{{{{width - 1}{{1'b0}}}}, {ov} }};",
               top, f"{port} register", flags=re.M)
    return text[:a] + top + text[b:]


def _vd_plus_one_lsb(text, meta):
    return _plus_one_on_valid(text, meta, "vd")


def _f2fp_tiny_threshold(text, meta):
    """In the F2FP submodule: ``tiny = t > K`` becomes ``t > K - 1``."""
    m = re.search(rf"^module \\{re.escape(meta['name'])}\.(?:ofm\.)?f2fp .*?^endmodule", text,
                  re.S | re.M)
    if m is None:
        raise MutationSiteNotFound("no F2FP submodule")
    body = m.group(0)

    def lower(mt):
        width, value = mt.group(2), int(mt.group(3), 16)
        return f"{mt.group(1)}{width}'h{value - 1:x};"

    body = _sub(r"(assign tiny = .*? > )(\d+)'h([0-9a-f]+);", lower, body, "F2FP tiny flag")
    return text[:m.start()] + body + text[m.end():]


def _vd_not_cleared(text, meta):
    """Every ``vd = valid ? value : 0`` gate (OFM output, pipeline output stage) passes value."""
    gate = r"(assign (?:vd|\S+) += )\S+ +\? (\S+) +: \d+'h0+;"
    a, b = _top(text, meta["name"])
    top = text[a:b]
    src = _register_source(top, "vd")
    # the comb process feeding the register: "src_reg = X ;" then the reset override
    m = re.search(rf"^\s*{re.escape(src)} += (\S+) ;", top, re.M)
    changed = 0
    if m is not None:
        feed = m.group(1)
        top, k = re.subn(rf"(assign {re.escape(feed)} += )\S+ +\? (\S+) +: \d+'h0+;",
                         r"\1\2 ;", top)
        changed += k
    text = text[:a] + top + text[b:]
    text, k = re.subn(r"(assign vd += )\S+ +\? (\S+) +: \d+'h0+;", r"\1\2 ;", text)
    changed += k
    if not changed:
        raise MutationSiteNotFound(f"no valid gate on vd ({gate})")
    return text


def _out_valid_not_reset(text, meta):
    a, b = _top(text, meta["name"])
    top = text[a:b]
    ov = _register_source(top, "out_valid")
    top = _sub(rf"\n\s*if \(rst\) begin\s*\n\s*{re.escape(ov)} += 1'h0;\s*\n\s*end", "", top,
               "reset of out_valid")
    return text[:a] + top + text[b:]


def _fixed_module(text):
    m = re.search(r"^module [^\n]*\n(?:(?!^endmodule).)*?q_a2(?:(?!^endmodule).)*?^endmodule",
                  text, re.S | re.M)
    if m is None:
        raise MutationSiteNotFound("no fixed-divider module (q_a2)")
    return m.start(), m.end()


def _fixed_tie_rounding(text, meta):
    """``X = (A < 0 ? ~A' : A') + B'`` becomes ``-A'``: ties of negative quotients round down."""
    a, b = _fixed_module(text)
    body = _sub(r"(assign \S+ += )~ q_a2;", r"\1- q_a2;", text[a:b], "~ q_a2")
    return text[:a] + body + text[b:]


def _fixed_last_step_strict(text, meta):
    """The last divider step subtracts when R > B instead of R >= B (``- den`` becomes
    ``- den - 1``): exact quotients lose one LSB."""
    a, b = _fixed_module(text)
    body = text[a:b]
    sites = list(re.finditer(r"^(\s*assign q_diff\d+ = .+? - )(\S+);$", body, re.M))
    if not sites:
        raise MutationSiteNotFound("no divider step (q_diff)")
    mt = sites[-1]
    body = body[:mt.start()] + f"{mt.group(1)}{mt.group(2)} - 1'h1;" + body[mt.end():]
    return text[:a] + body + text[b:]


def _output_plus_one_lsb(text, meta):
    out = next(p["name"] for p in meta["ports"]
               if p["direction"] == "out" and p["name"] != "out_valid")
    return _plus_one_on_valid(text, meta, out)


def _segment_bound_low(text, meta):
    """In the x0 segment finder: the first ``>= $signed(W'hK)`` becomes ``>= K - 1``."""
    m = re.search(rf"^module \\{re.escape(meta['name'])}\.find0 .*?^endmodule", text,
                  re.S | re.M)
    if m is None:
        raise MutationSiteNotFound("no segment finder find0")
    body = m.group(0)

    def lower(mt):
        width, value = int(mt.group(2)), int(mt.group(3), 16)
        if value >= 1 << (width - 1):
            value -= 1 << width                       # the constant is signed
        value -= 1
        return f"{mt.group(1)}$signed({width + 1}'h{value & ((1 << (width + 1)) - 1):x})"

    body = _sub(r"(>= )\$signed\((\d+)'h([0-9a-f]+)\)", lower, body, "segment bound")
    return text[:m.start()] + body + text[m.end():]


TSFIMM_MUTANTS = {"vd_plus_one_lsb": _vd_plus_one_lsb,
                  "f2fp_tiny_threshold": _f2fp_tiny_threshold,
                  "vd_not_cleared": _vd_not_cleared,
                  "out_valid_not_reset": _out_valid_not_reset}
FIXED_MUTANTS = {"vd_plus_one_lsb": _vd_plus_one_lsb,
                 "fixed_tie_rounding": _fixed_tie_rounding,
                 "fixed_last_step_strict": _fixed_last_step_strict,
                 "vd_not_cleared": _vd_not_cleared,
                 "out_valid_not_reset": _out_valid_not_reset}
UNIT_MUTANTS = {"output_plus_one_lsb": _output_plus_one_lsb}
ACTIVE_MUTANTS = {"segment_bound_low": _segment_bound_low}


def mutate(design, mutant: str):
    """A copy of ``design`` (:class:`tb.launch.Design`) with ``mutant`` applied."""
    from tb.launch import Design

    fn = {**TSFIMM_MUTANTS, **FIXED_MUTANTS, **UNIT_MUTANTS, **ACTIVE_MUTANTS}[mutant]
    text = fn(design.verilog, design.meta)
    if text == design.verilog:
        raise MutationSiteNotFound(f"{mutant} changed nothing")
    return Design(name=design.name, verilog=text, meta=design.meta)


def _check(design, *, sim, label, test_module, env, test_filter=None):
    from tb.launch import SIM_BUILD, build, config_name, run

    build_dir = SIM_BUILD / "mutants" / config_name(design.name, sim=sim, tag=label)
    shutil.rmtree(build_dir, ignore_errors=True)
    handle = build(design, sim=sim, build_dir=build_dir)
    result = run(handle, test_module=test_module, env=env, quiet=True, check=False,
                 test_filter=test_filter)
    row = {"design": design.name, "mutant": label, "sim": sim, "tests": len(result.tests),
           "failed": sorted(k.rsplit(".", 1)[-1] for k in result.failed),
           "mismatches": result.total("mismatches"), "checked": result.total("checked_valid")}
    if not result.failed:
        shutil.rmtree(build_dir, ignore_errors=True)
    return row


def run_all(*, n, t, arch, sims, divider="binary32", fmax=None, target=None,
            rules="all") -> list:
    from tb.launch import generate

    rows = []
    base_env = {"TB_SEED": 11, "TB_RANDOM": 2000, "TB_SHORT": 600}
    opts = {"divider": divider} if fmax is None else {"divider": divider, "fmax": fmax,
                                                     "target": target}
    if rules != "all":
        opts["rules"] = rules
    ts = generate("tsfimm", arch=arch, n=n, t=t, **opts)
    ts_env = base_env | {"TB_DESIGN": "tsfimm", "TB_ARCH": arch, "TB_N": n, "TB_T": t}
    # the binary32 units are the same for both rule sets: checked with rules="all"
    units = ([generate("fp2f", n=n, t=t), generate("fdiv"), generate("f2fp", n=n)]
             if divider == "binary32" and rules == "all" else [])
    mutants = dict(TSFIMM_MUTANTS if divider == "binary32" else FIXED_MUTANTS)
    if rules == "active":
        mutants.update(ACTIVE_MUTANTS)
    for sim in sims:
        for label in ["none"] + list(mutants):
            design = ts if label == "none" else mutate(ts, label)
            rows.append(_check(design, sim=sim, label=label, test_module="tb.cocotb_tsfimm",
                               env=ts_env))
            print(_line(rows[-1]), flush=True)
        for unit in units:
            kind = unit.meta["design"]
            for label in ["none"] + list(UNIT_MUTANTS):
                design = unit if label == "none" else mutate(unit, label)
                rows.append(_check(design, sim=sim, label=label,
                                   test_module="tb.cocotb_float32",
                                   env=base_env | {"TB_DESIGN": kind},
                                   test_filter=rf"\.{kind}_against_numpy\b"))
                print(_line(rows[-1]), flush=True)
    return rows


def _ok(row) -> bool:
    if row["mutant"] == "none":
        return row["tests"] > 0 and not row["failed"] and row["checked"] > 0
    return row["tests"] > 0 and bool(row["failed"])


def _line(row) -> str:
    verdict = ("pass (as it must)" if row["mutant"] == "none" else "caught") if _ok(row) \
        else "NOT AS EXPECTED"
    return (f"{row['design']} {row['mutant']} on {row['sim']}: {len(row['failed'])} of "
            f"{row['tests']} cocotb tests failed {row['failed']}, {row['mismatches']} "
            f"mismatching cycles -> {verdict}")


def report_markdown(rows, command) -> str:
    lines = ["# Mutation check: the benches catch one-LSB changes of the generated Verilog", "",
             f"Command: `{command}`", "",
             "Each mutant edits the generated Verilog text in its own build directory "
             "(see `tb/mutation_check.py` for the edits); `none` is the unmutated design, "
             "which must pass.", "",
             "| top | mutant | simulator | cocotb tests failed | mismatching cycles | verdict |",
             "|---|---|---|---|---:|---|"]
    for r in rows:
        verdict = ("pass" if r["mutant"] == "none" else "caught") if _ok(r) else "NOT EXPECTED"
        failed = ", ".join(r["failed"]) or "-"
        lines.append(f"| {r['design']} | {r['mutant']} | {r['sim']} | "
                     f"{len(r['failed'])}/{r['tests']}: {failed} | {r['mismatches']} | "
                     f"{verdict} |")
    return "\n".join(lines) + "\n"


#: Generator options this check does not take (it mutates the paper's TS-FIMM and the
#: binary32 units, with flat ports).
EXCLUDED_OPTIONS = ("design", "spec", "fis", "fll", "stages", "interface", "width", "frac",
                    "name")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m tb.mutation_check`` (the design options are the
    generator's, :mod:`hdl_gen.options`)."""
    from hdl_gen.options import add_generator_args

    ap = _Parser(prog="python -m tb.mutation_check",
                 description="the benches catch mutants of the Verilog")
    add_generator_args(ap, exclude=EXCLUDED_OPTIONS,
                       defaults={"n": 8, "t": 4, "arch": "oneshot", "divider": "binary32",
                                 "rules": "all"})
    ap.add_argument("--sims", default="icarus,verilator",
                    help="simulators, comma-separated (default icarus,verilator)")
    ap.add_argument("--report", default="", help="also write a Markdown table here")
    return ap


def main(argv=None) -> int:
    args = parser().parse_args(argv)
    sims = [s for s in args.sims.split(",") if s]
    rows = run_all(n=args.n, t=args.t, arch=args.arch, sims=sims, divider=args.divider,
                   fmax=args.fmax, target=args.target, rules=args.rules)
    if args.report:
        command = (f"python -m tb.mutation_check --n {args.n} --t {args.t} --arch {args.arch} "
                   f"--sims {','.join(sims)}")
        if args.divider != "binary32":
            command += f" --divider {args.divider}"
        if args.fmax is not None:
            command += f" --fmax {args.fmax:g} --target {args.target}"
        if args.rules != "all":
            command += f" --rules {args.rules}"
        path = Path(args.report)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(report_markdown(rows, command))
    bad = [r for r in rows if not _ok(r)]
    print(f"mutation check: {len(rows)} runs, {len(bad)} not as expected")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
