"""Show that the benches can fail: one-LSB and control mutants of the generated Verilog.

``python -m tb.mutation_check [--spec FILE | --fis FILE | --fll FILE] [--arch oneshot]
[--n N] [--t T] [--divider ...] [--rules ...] [--stages ...] [--fmax MHZ --target T]
[--sims icarus,verilator] [--report reports/mutation.md]``

The design is the TS-FIM the generator builds from these options (the paper's controller at
N = 8, T = 4 when no spec is given; a spec's own N and T otherwise, unless ``--n``/``--t``).
Each mutant is a small edit of its Verilog text, written to its own build directory
(``<SIM_BUILD>/mutants/``; the generator and ``rtl_out/`` are untouched), and runs every test of
:mod:`tb.cocotb_tsfimm` against the golden side's own reading of the spec. The
unmutated design (``none``) must pass and every mutant must be caught (some cocotb test fails)
on every simulator; the script exits 1 otherwise, and 2, with one line, on a bad option. Which
mutants a design gets follows from what its meta data says it has (outputs, MF kinds, divider,
rule set); each mutant's edit must then find its site in the Verilog, and one that finds none
is an error (exit 1, before any simulation), never a mutant silently left out. Not part of the
CI selection (pytest does not collect this module).

Mutants of every design:

``<port>_plus_one_lsb``
    one per output port (``vd``, or ``vd_<name>`` per output): that output register loads its
    value + 1 on every cycle that carries a valid result; the other outputs are untouched;
``<port>_not_cleared``
    (the last output port) its ``valid ? value : 0`` gate passes the value on cycles without a
    valid result;
``out_valid_not_reset``
    the ``out_valid`` register ignores ``rst``.

Where the design has the part they edit:

``ramp_breakpoint_plus_one``
    (x0 has a piecewise MF) the first breakpoint constant of a ramp of x0 (``X - LO·2^(F-T)``
    or ``HI·2^(F-T) - X``) is one unit of the 2^-F grid larger;
``table_sample_up``
    (a smooth MF) the first ROM word of a table whose sample S_i is not at 0 or 1 has S_i one
    LSB of the port resolution (2^(M-N) units of the degree's 2^-M) larger;
``f2fp_tiny_threshold``
    (``--divider binary32``) the F2FP flushes to 0 from one binade higher, so results that
    should round to +-1 LSB become 0;
``fixed_tie_rounding``
    (``--divider fixed``, a wtaver system) the rounding bias of a negative quotient loses its
    −1 (``~A`` becomes ``−A``): exact halves of negative quotients round away from +inf;
``fixed_last_step_strict``
    (idem) the last divider step takes the divisor plus one, so it subtracts only when the
    remainder exceeds the divisor: exact quotients come out one LSB low;
``pair_bound_high``
    (``--rules active``) the segment finder of x0 compares one bound one LSB higher, at a
    bound where the input on it then keeps the pair below and loses an MF whose degree there
    is not 0 (``golden.general.active.active_grid`` says which; lowering a bound would be no
    change where the bound sits at the end of a stretch where either pair is right).

With the paper's controller and the binary32 divider the paper's binary32 units (FP2F at
N = 16, T = 10 as ``tb/test_float32.py`` has it, FDiv, F2FP at the design's N) are checked too
(:mod:`tb.cocotb_float32`): ``output_plus_one_lsb``, the registered output plus one unit in the
last place on valid cycles.

``--report FILE`` writes the table of this configuration as one section of FILE, headed by its
command; sections of other configurations already in the file are kept.
"""

from __future__ import annotations

import argparse
import re
import shutil
import sys
import warnings
from pathlib import Path

__all__ = ["EXCLUDED_OPTIONS", "PROG", "MutationSiteNotFound", "UNIT_MUTANTS", "golden_system",
           "mutants_of", "mutate", "run_all", "report_markdown", "merge_report", "parser",
           "main"]

PROG = "python -m tb.mutation_check"


class MutationSiteNotFound(RuntimeError):
    """The generated Verilog does not hold the text a mutant edits."""


# -- text helpers ---------------------------------------------------------------------------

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


def _signed(value: int, width: int) -> int:
    return value - (1 << width) if value >> (width - 1) & 1 else value


def _const(value: int, width: int) -> str:
    """``$signed(W'hK)`` holding the signed ``value``, one bit wider than ``width`` needs."""
    w = max(width, value.bit_length() + 1, (-value - 1).bit_length() + 1) + 1
    return f"$signed({w}'h{value % (1 << w):x})"


def _output_ports(meta) -> list:
    return [p["name"] for p in meta["ports"]
            if p["direction"] == "out" and p["name"] != "out_valid"]


# -- the mutants ----------------------------------------------------------------------------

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


def _not_cleared(text, meta, port):
    """The ``valid ? value : 0`` gate feeding the register of ``port`` passes the value."""
    a, b = _top(text, meta["name"])
    top = text[a:b]
    src = _register_source(top, port)
    # the comb process feeding the register: "src = X ;" then the reset override
    m = re.search(rf"^\s*{re.escape(src)} += (\S+) ;", top, re.M)
    if m is None:
        raise MutationSiteNotFound(f"no comb process feeding the {port} register ({src})")
    top = _sub(rf"(assign {re.escape(m.group(1))} += )\S+ +\? (\S+) +: \d+'h0+;", r"\1\2 ;",
               top, f"no valid gate on {port}")
    return text[:a] + top + text[b:]


def _out_valid_not_reset(text, meta):
    a, b = _top(text, meta["name"])
    top = text[a:b]
    ov = _register_source(top, "out_valid")
    top = _sub(rf"\n\s*if \(rst\) begin\s*\n\s*{re.escape(ov)} += 1'h0;\s*\n\s*end", "", top,
               "reset of out_valid")
    return text[:a] + top + text[b:]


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


def _f2fp_tiny_threshold(text, meta):
    """In the (first) F2FP submodule: ``tiny = t > K`` becomes ``t > K - 1``."""
    m = re.search(rf"^module \\{re.escape(meta['name'])}\.(?:\S+\.)?f2fp .*?^endmodule", text,
                  re.S | re.M)
    if m is None:
        raise MutationSiteNotFound("no F2FP submodule")
    body = m.group(0)

    def lower(mt):
        width, value = mt.group(2), int(mt.group(3), 16)
        return f"{mt.group(1)}{width}'h{value - 1:x};"

    body = _sub(r"(assign tiny = .*? > )(\d+)'h([0-9a-f]+);", lower, body, "F2FP tiny flag")
    return text[:m.start()] + body + text[m.end():]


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
    """The last divider step subtracts when R > B instead of R >= B (its sum, P ± B, less one
    unit: ``q_sum`` holds it shifted left by one, so 2 less): exact quotients lose one LSB."""
    a, b = _fixed_module(text)
    body = text[a:b]
    sites = list(re.finditer(r"^(\s*assign q_sum\d+ = .+?) ?;$", body, re.M))
    if not sites:
        raise MutationSiteNotFound("no divider step (q_sum)")
    mt = sites[-1]
    body = body[:mt.start()] + f"{mt.group(1)} - 2;" + body[mt.end():]
    return text[:a] + body + text[b:]


def _pair_bound(system):
    """The bound of x0's segment finder that ``pair_bound_high`` raises: the first one at which
    an MF of the pair that starts there, not of the pair below, has a non-zero degree (so
    the input at the bound, given the pair below, loses it); None when there is none (or x0
    is not a grid input)."""
    import numpy as np

    from golden.general.active import active_grid
    from golden.general.model import degree
    from tb.tsfim_golden import make_plan

    plan = make_plan(system)
    grid = active_grid(plan)
    if not grid.inputs or grid.inputs[0] != 0:
        return None
    pairs = grid.pairs[0]
    for i, bound in enumerate(pairs.bounds):
        below, above = pairs.values[i], pairs.values[i + 1]
        for j in sorted({above, above + 1} - {below, below + 1}):
            if j < pairs.count and int(degree(plan.inputs[0].mfs[j],
                                              np.array([bound]), plan=plan)[0]) > 0:
                return int(bound)
    return None


def _pair_bound_high(bound):
    def edit(text, meta):
        """``$signed(X0) >= $signed(W'hK)`` with K = ``bound`` becomes ``>= K + 1``."""
        a, b = _top(text, meta["name"])
        top = text[a:b]
        pat = re.compile(r"(\$signed\(([^\s()]*x0) ?\) >= )\$signed\((\d+)'h([0-9a-f]+)\)")
        for m in pat.finditer(top):
            width = int(m.group(3))
            if _signed(int(m.group(4), 16), width) == bound:
                top = top[:m.start()] + f"{m.group(1)}{_const(bound + 1, width)}" + top[m.end():]
                return text[:a] + top + text[b:]
        raise MutationSiteNotFound(f"no segment-finder compare of x0 with the bound {bound}")
    return edit


def _output_plus_one_lsb(text, meta):
    return _plus_one_on_valid(text, meta, _output_ports(meta)[0])


#: The mutant of the paper's binary32 units.
UNIT_MUTANTS = {"output_plus_one_lsb": _output_plus_one_lsb}


def mutants_of(design, system=None) -> dict:
    """The mutants of ``design`` (a :class:`tb.launch.Design` of the TS-FIM), by label, chosen
    by what its meta data says it has; ``system`` (its golden system) places
    ``pair_bound_high`` of an active-rule design."""
    meta = design.meta
    g = meta["general"]
    ports = _output_ports(meta)
    out = {}
    for port in ports:
        out[f"{port}_plus_one_lsb"] = (lambda p: lambda t, m: _plus_one_on_valid(t, m, p))(port)
    out[f"{ports[-1]}_not_cleared"] = lambda t, m: _not_cleared(t, m, ports[-1])
    out["out_valid_not_reset"] = _out_valid_not_reset
    mfs = [mf for inp in g["inputs"] for mf in inp["mfs"]]
    if any(mf["kind"] in ("rt", "lt", "tri", "trap") for mf in g["inputs"][0]["mfs"]):
        out["ramp_breakpoint_plus_one"] = _ramp_breakpoint_plus_one
    if any(mf.get("table_bits") for mf in mfs):
        out["table_sample_up"] = _table_sample_up
    if g.get("defuzz") == "wtaver":
        if g.get("divider") == "binary32":
            out["f2fp_tiny_threshold"] = _f2fp_tiny_threshold
        else:
            out["fixed_tie_rounding"] = _fixed_tie_rounding
            out["fixed_last_step_strict"] = _fixed_last_step_strict
    if g.get("rule_set") == "active":
        if system is None:
            raise ValueError("an active-rule design's mutants need its golden system")
        bound = _pair_bound(system)
        if bound is not None:
            out["pair_bound_high"] = _pair_bound_high(bound)
    return out


def mutate(design, label: str, system=None):
    """A copy of ``design`` with the mutant ``label`` applied (a TS-FIM mutant of
    :func:`mutants_of`, or ``output_plus_one_lsb`` of a binary32 unit); raises
    :class:`MutationSiteNotFound` when the edit finds its site nowhere."""
    from tb.launch import Design

    if label in UNIT_MUTANTS and "general" not in design.meta:
        fn = UNIT_MUTANTS[label]
    else:
        table = mutants_of(design, system)
        if label not in table:
            raise ValueError(f"{design.name} has no mutant {label!r} (it has: "
                             f"{', '.join(table)})")
        fn = table[label]
    text = fn(design.verilog, design.meta)
    if text == design.verilog:
        raise MutationSiteNotFound(f"{label} changed nothing")
    return Design(name=design.name, verilog=text, meta=design.meta)


# -- running --------------------------------------------------------------------------------

def golden_system(spec, *, n=None, t=None):
    """The golden side's own system of ``spec`` (None: the paper's controller; a FuzzySystem,
    e.g. an imported file; a v1 or v2 TOML path) at ``n``, ``t`` (None: the spec's): the
    system of :func:`golden.general.convert.load_controller`."""
    from golden.general.convert import load_controller

    return load_controller(spec, n=n, t=t).system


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


def prepare(kwargs: dict, *, n=None, t=None):
    """``(design, system, mutants, units)``: the TS-FIM of the generator keywords ``kwargs``
    (``design`` excluded), its golden system, every mutant applied (a mutant whose edit
    finds no site raises :class:`MutationSiteNotFound` here, before any simulation) and the
    binary32 units to check beside it."""
    from tb.launch import generate

    kwargs = dict(kwargs)
    arch = kwargs.pop("arch", None) or "oneshot"
    spec = kwargs.pop("spec", None)
    from golden.spec import SpecWarning

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        design = generate("tsfimm", arch=arch, n=n, t=t, spec=spec, **kwargs)
        system = golden_system(spec, n=n, t=t)
    mutants = {}
    for label in mutants_of(design, system):
        try:
            mutants[label] = mutate(design, label, system)
        except MutationSiteNotFound as exc:
            raise MutationSiteNotFound(f"{label} in {design.name}: {exc}") from None
    units = []
    g = design.meta["general"]
    if (design.meta["parameters"].get("spec") == "paper" and g.get("divider") == "binary32"
            and g.get("rule_set") != "active"):
        # the FP2F at N = 16, T = 10 as tb/test_float32.py: the numerator of a small N fits
        # binary32 exactly, so its bench has no rounding halves to feed it
        units = [generate("fp2f", n=16, t=10), generate("fdiv"), generate("f2fp", n=g["n"])]
    return design, system, mutants, units


def run_all(kwargs: dict | None = None, *, n=None, t=None, sims=("icarus", "verilator"),
            seed: int = 11, random_samples: int = 2000, short: int = 600, prepared=None,
            **more) -> list:
    """Every mutant of the TS-FIM of the generator keywords ``kwargs`` (and ``more``: e.g.
    ``spec=``, ``arch=``) on every simulator; one row per run."""
    from golden.general.spec_toml import to_toml
    from tb.launch import SIM_BUILD

    kwargs = dict(kwargs or {}, **more)
    design, system, mutants, units = prepared or prepare(kwargs, n=n, t=t)
    spec_dir = SIM_BUILD / "mutants"
    spec_dir.mkdir(parents=True, exist_ok=True)
    spec_path = spec_dir / f"{design.name}.toml"
    spec_path.write_text(to_toml(system))
    env = {"TB_DESIGN": "tsfimm", "TB_ARCH": design.meta["parameters"]["arch"],
           "TB_N": system.n, "TB_T": system.t, "TB_SPEC": str(spec_path), "TB_SEED": seed,
           "TB_RANDOM": random_samples, "TB_SHORT": short}
    unit_env = {"TB_SEED": seed, "TB_RANDOM": random_samples, "TB_SHORT": short}
    rows = []
    for sim in sims:
        for label, d in [("none", design)] + list(mutants.items()):
            rows.append(_check(d, sim=sim, label=label,
                               test_module="tb.cocotb_tsfimm", env=env))
            print(_line(rows[-1]), flush=True)
        for unit in units:
            kind = unit.meta["design"]
            for label in ["none"] + list(UNIT_MUTANTS):
                d = unit if label == "none" else mutate(unit, label)
                rows.append(_check(d, sim=sim, label=label, test_module="tb.cocotb_float32",
                                   env=unit_env | {"TB_DESIGN": kind},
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


_TITLE = "# Mutation check: the benches catch one-LSB changes of the generated Verilog"
_INTRO = ("Each mutant edits the generated Verilog text in its own build directory (the edits "
          "and which designs get which mutant: `tb/mutation_check.py`); `none` is the "
          "unmutated design, which must pass every test of `tb/cocotb_tsfimm.py` "
          "(the binary32 units: `tb/cocotb_float32.py`), and every mutant must make some test "
          "fail. One section per configuration, headed by its command.")


def report_markdown(rows, command) -> str:
    """The section of one configuration: its command and one row per run."""
    lines = [f"## `{command}`", "",
             "| top | mutant | simulator | cocotb tests failed | mismatching cycles | verdict |",
             "|---|---|---|---|---:|---|"]
    for r in rows:
        verdict = ("pass" if r["mutant"] == "none" else "caught") if _ok(r) else "NOT EXPECTED"
        failed = ", ".join(r["failed"]) or "-"
        lines.append(f"| {r['design']} | {r['mutant']} | {r['sim']} | "
                     f"{len(r['failed'])}/{r['tests']}: {failed} | {r['mismatches']} | "
                     f"{verdict} |")
    return "\n".join(lines) + "\n"


def merge_report(old: str | None, section: str) -> str:
    """The report text with ``section`` (its first line is its heading) replacing the section
    of the same heading in ``old``, or appended."""
    heading = section.splitlines()[0]
    sections = []
    if old:
        parts = re.split(r"^(?=## )", old, flags=re.M)
        sections = [p.rstrip("\n") + "\n" for p in parts[1:]]
    for i, s in enumerate(sections):
        if s.splitlines()[0] == heading:
            sections[i] = section
            break
    else:
        sections.append(section)
    return "\n".join([_TITLE, "", _INTRO, ""] + sections)


#: Generator options this check does not take: it checks the flat-port TS-FIM (``--design``
#: and ``--interface`` are its own; ``--width``/``--frac`` are the fp2f unit's; the module
#: name is the generator's).
EXCLUDED_OPTIONS = ("design", "interface", "width", "frac", "name")


class _Parser(argparse.ArgumentParser):
    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message}\n")


def parser() -> argparse.ArgumentParser:
    """The argument parser of ``python -m tb.mutation_check`` (the design options are the
    generator's, :mod:`hdl_gen.options`)."""
    from hdl_gen.options import add_generator_args

    ap = _Parser(prog=PROG, description="the benches catch mutants of the Verilog")
    add_generator_args(ap, exclude=EXCLUDED_OPTIONS,
                       helps={"n": "fractional bits N, 4..20 (default: the spec's; 8 for the "
                                   "paper's controller)",
                              "t": "fractional bits T, 2..12 (default: the spec's; 4 for the "
                                   "paper's controller)"})
    ap.add_argument("--sims", default="icarus,verilator",
                    help="simulators, comma-separated (default icarus,verilator)")
    ap.add_argument("--samples", type=int, default=2000,
                    help="random samples one per clock (default 2000, at least 1)")
    ap.add_argument("--report", default="",
                    help="also write this configuration's table as a section of this "
                         "Markdown file")
    return ap


def _command(argv) -> str:
    return " ".join([PROG] + list(argv))


def main(argv=None) -> int:
    from hdl_gen.options import generator_kwargs
    from tb.launch import SIMULATORS

    argv = list(sys.argv[1:] if argv is None else argv)
    ap = parser()
    args = ap.parse_args(argv)
    sims = [s for s in args.sims.split(",") if s]
    bad_sims = [s for s in sims if s not in SIMULATORS]
    if not sims or bad_sims:
        ap.error(f"--sims must name simulators from {', '.join(SIMULATORS)}, not "
                 f"{args.sims!r}")
    if args.samples < 1:
        ap.error(f"--samples must be at least 1, not {args.samples}")
    if args.spec is None and args.fis is None and args.fll is None:
        args.n = 8 if args.n is None else args.n
        args.t = 4 if args.t is None else args.t
    try:
        kwargs = generator_kwargs(args)
        kwargs.pop("design", None)
        n, t = kwargs.pop("n", None), kwargs.pop("t", None)
        prepared = prepare(kwargs, n=n, t=t)
    except MutationSiteNotFound as exc:
        print(f"{PROG}: error: a mutant finds no site in the generated Verilog: {exc}",
              file=sys.stderr)
        return 1
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"{PROG}: error: {exc}", file=sys.stderr)
        return 2
    print(f"{prepared[0].name}: mutants {', '.join(prepared[2])}"
          + (f"; units {', '.join(u.name for u in prepared[3])}" if prepared[3] else ""),
          flush=True)
    rows = run_all(prepared=prepared, sims=sims, random_samples=args.samples)
    if args.report:
        path = Path(args.report)
        path.parent.mkdir(parents=True, exist_ok=True)
        old = path.read_text() if path.exists() else None
        path.write_text(merge_report(old, report_markdown(rows, _command(argv))))
    bad = [r for r in rows if not _ok(r)]
    print(f"mutation check: {len(rows)} runs, {len(bad)} not as expected")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
