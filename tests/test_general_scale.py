# amaranth: UnusedElaboratable=no
"""Large general systems: the rule strengths' min/max trees stay linear in the rules (named,
shared nodes), the generator reports its long phases on stderr, and ``tb.bulk --exhaustive``
announces its count and time.

No timed assertions: the machine is shared. The figures measured for 256 .. 6,561 rules are in
docs/general.md §3.
"""

import itertools
import os
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from golden.general.plan import make_general_plan
from golden.general.spec_toml import to_toml
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.spec import SpecWarning
from hdl_gen import progress
from hdl_gen.general import GeneralTSFIM

from test_hdl_general import _check

ROOT = Path(__file__).resolve().parent.parent


def grid_system(k, m, *, n=8, t=4, extra=()):
    """k inputs on [-1, 1] with m triangles each (centres evenly from -1 to 1, feet at the
    neighbouring centres, 1 beyond the range at the ends), the full grid of
    m^k rules (row-major), each a linear consequent (coefficients j/64, j in -4..4, nine
    tuples in turn) with a constant of its own (multiples of 1/16); ``extra`` rules appended.
    docs/general.md §3 gives the generation times of grid_system(8, 2), (6, 3), (7, 3) and
    (8, 3)."""
    pts = [-1.0 + 2.0 * j / (m - 1) for j in range(m)]
    mfs = tuple(MF(f"m{j}", "tri", (pts[j - 1] if j else c - 1.0, c,
                                    pts[j + 1] if j < m - 1 else c + 1.0))
                for j, c in enumerate(pts))
    inputs = tuple(Input(f"x{i}", -1.0, 1.0, mfs) for i in range(k))
    rules = []
    for r, idx in enumerate(itertools.product(range(m), repeat=k)):
        coef = tuple(((r * 7 + i * 3) % 9 - 4) / 64 for i in range(k))
        rules.append(Rule(idx, (coef + (((r * 5) % 17 - 8) / 16,),)))
    return FuzzySystem(n=n, t=t, inputs=inputs, outputs=(Output("y", -1.0, 1.0),),
                       rules=tuple(rules) + tuple(extra))


def _cells(top, kind):
    from amaranth.back import rtlil

    text = rtlil.convert(top, name="top", emit_src=False)
    return sum(1 for line in text.splitlines() if line.strip().startswith(f"cell ${kind} "))


@pytest.mark.parametrize("stages", [None, ("mfm", "wm_in", "out")])
def test_strength_trees_are_shared_and_linear(stages):
    """8 inputs x 2 MFs (256 rules of 8 antecedents): a rule's min is a balanced tree of named
    nodes shared with every rule that has the same antecedents on the same inputs -- 4·4 + 2·16
    + 256 = 304 nodes, one comparison each, with the preset and with cuts outside OM (a cut
    of a placed machine among them). (An unnamed Mux chain reads its running minimum
    twice per level: 2^7 - 1 = 127 comparisons per rule, 32,512 in all; a tree per rule,
    unshared, 7 per rule, 1,792.)"""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = make_general_plan(grid_system(8, 2))
    top = GeneralTSFIM(plan=plan, arch="oneshot", stages=stages)
    lt = _cells(top, "lt")
    # besides the nodes, each of the 16 triangles compares a few times (its ramps' saturation,
    # the min of its two sides)
    assert 304 <= lt <= 304 + 16 * 4, lt


@pytest.mark.parametrize("op", ["min", "max"])
def test_shared_nodes_bit_exact(op):
    """Rules sharing sub-trees (the grid), negated leaves (keyed apart from the plain ones),
    OR rules (max nodes, keyed apart from min) and don't-cares, every cycle equal to the golden
    model."""
    extra = (Rule((0, None, 1, 1, None), ((0.0,) * 5 + (0.5,),), negated=(True,) * 5),
             Rule((1, 1, None, 0, 0), ((0.0,) * 5 + (-0.25,),)),
             Rule((0, 1, 0, 1, 0), ((0.0,) * 5 + (0.75,),), connective="or"),
             Rule((1, 1, 1, 0, None), ((0.0,) * 5 + (-0.5,),), connective="or",
                  negated=(False, True, False, True, False)))
    system = grid_system(5, 2, n=8, t=4, extra=extra if op == "max" else extra[:2])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = make_general_plan(system)
    _check(plan, GeneralTSFIM(plan=plan, arch="pipeline"), count=90, seed=3)


def test_progress_lines(capsys, monkeypatch):
    """A phase of a large design that takes longer than the threshold announces itself and
    reports its time; a quick one prints nothing; a small design's phase prints nothing
    however long it takes; the planning phase only closes; nothing at all unless enabled."""
    import time

    monkeypatch.delenv("HDL_GEN_PROGRESS_AFTER", raising=False)
    monkeypatch.setattr(progress, "AFTER", 0.2)
    monkeypatch.setattr(progress, "PLAN_AFTER", 0.3)
    with progress.phase("quiet", is_large=True):
        time.sleep(0.3)
    assert capsys.readouterr().err == ""
    progress.enable("prog")
    try:
        with progress.phase("quick", is_large=True):
            pass
        with progress.phase("small", is_large=progress.large(49)):
            time.sleep(0.3)
        with progress.phase("slow step", is_large=progress.large(256)):
            time.sleep(0.5)
        with progress.phase("plan", size_known=False):
            time.sleep(0.4)
        with progress.phase("quick plan", size_known=False):
            time.sleep(0.22)
    finally:
        progress.disable()
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "prog: slow step ..."
    assert err[1].startswith("prog: slow step: ") and err[1].endswith(" s")
    assert err[2].startswith("prog: plan: ") and err[2].endswith(" s")
    assert len(err) == 3, err
    progress.enable("prog", after=0.1)          # as HDL_GEN_PROGRESS_AFTER=0.1: every design
    try:
        with progress.phase("small", is_large=False):
            time.sleep(0.3)
    finally:
        progress.disable()
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "prog: small ..." and err[1].startswith("prog: small: ") and len(err) == 2


def test_generate_729_rules_reports_its_phases(tmp_path):
    """``generate`` of 6 inputs x 3 MFs (729 rules) finishes; with the threshold at 0 every
    phase prints its line (the default, 3 s, keeps small designs quiet)."""
    spec = tmp_path / "grid729.toml"
    spec.write_text(to_toml(grid_system(6, 3)))
    env = dict(os.environ, HDL_GEN_PROGRESS_AFTER="0")
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "generate", "--design", "tsfimm",
                          "--spec", str(spec), "-o", str(tmp_path / "out")], cwd=ROOT, env=env,
                         capture_output=True, text=True, timeout=1200)
    assert res.returncode == 0, res.stderr
    name = Path(res.stdout.splitlines()[0]).stem
    done = [ln for ln in res.stderr.splitlines() if ln.endswith(" s")]
    assert [ln.split(":")[1].strip() for ln in done] == [
        "planning tsfimm", f"elaboration and Verilog conversion of {name} (729 rules)",
        f"writing {name} and its testbench"], res.stderr
    assert all(ln.startswith("python -m hdl_gen: ") for ln in res.stderr.splitlines())


def test_generate_small_design_is_quiet(tmp_path):
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "generate", "--design", "tsfimm",
                          "--spec", "specs/approx_1in.toml", "-o", str(tmp_path)], cwd=ROOT,
                         capture_output=True, text=True, timeout=600)
    assert res.returncode == 0 and res.stderr == "", res.stderr


# -- tb.bulk: the count and the time first, an ETA while running -----------------------------

def test_bulk_estimate_and_eta_lines():
    from tb.bulk.check import duration, estimate_line, eta_line

    assert [duration(s) for s in (4.4, 59.6, 425, 3 * 3600 + 12 * 60 + 7)] == [
        "4 s", "1 min 0 s", "7 min 5 s", "3 h 12 min"]
    # N = 16: 2^17 x 2^17 pairs
    assert estimate_line(2 ** 34, "exhaustive", rate=1_600_000) == (
        "17,179,869,184 exhaustive samples; at about 1,600,000 samples/s (a quiet machine, "
        "reports/bench_sim.md) that is about 2 h 58 min")
    assert eta_line(2_500_000, 10_000_000, 0, 10.0) == (
        "2,500,000 of 10,000,000 samples checked (25.0 %), 0 mismatches so far; 250,000 "
        "samples/s, about 30 s left")
    assert eta_line(0, 10, 0, 0.0).endswith("0 samples/s")


def test_bulk_exhaustive_says_its_count_before_the_build(monkeypatch):
    """At N = 16 the first line (before the Verilator build) gives the count and the time."""
    import tb.bulk.verilated as verilated
    from tb.bulk.__main__ import build_parser, run

    class Stop(Exception):
        pass

    def no_build(*args, **kwargs):
        raise Stop

    monkeypatch.setattr(verilated, "build_library", no_build)
    lines = []
    args = build_parser().parse_args(["--design", "tsfimm", "--arch", "oneshot", "--n", "16",
                                      "--t", "10", "--exhaustive"])
    with pytest.raises(Stop):
        run(args, log=lines.append)
    assert len(lines) == 1
    assert lines[0].startswith("tsfimm_os_n16_t10: 17,179,869,184 exhaustive samples; at about ")
    assert " that is about " in lines[0]
