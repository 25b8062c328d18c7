"""The pieces of the one TS-FIM bench that run without a simulator: the system it reads
(:mod:`tb.tsfim_golden`), its input sets (:mod:`tb.stimuli`) and its configurations
(:mod:`tb.matrix`).

The paper's bench checked the breakpoints of each input against a sweep of the other, the
100 x 100 MSE grid and the saturation corners; the tests below hold the one bench's sets to
those, computed here from the v1 plan (``golden.plan``) and ``golden.quantise.to_fixed``.
"""

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from golden.general.spec_toml import to_toml
from golden.formats import Q
from golden.quantise import to_fixed
from golden.spec import paper_v1
from hdl_gen.generate import build
from tb import matrix, stimuli
from tb.tsfim_golden import check_meta, load_system, make_plan, output_ports

__all__ = []

pytestmark = pytest.mark.filterwarnings("ignore::golden.spec.SpecWarning")

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.parametrize("n,t", [(8, 4), (16, 10), (6, 8)])
def test_paper_sets_hold_the_paper_bench_sets(n, t):
    spec = paper_v1(n=n, t=t)
    system = load_system("", n=n, t=t)
    assert system == spec.system
    plan = make_plan(system)
    x = Q(1, n, True)                  # the v1 input format [s(N+1).N]
    lo, hi = x.min_int, x.max_int
    # the MSE grid: linspace(-1, 1, 100) rounded by to_fixed, x0 major
    axis = to_fixed(np.linspace(-1.0, 1.0, 100), x)
    x0, x1 = np.meshgrid(axis, axis, indexing="ij")
    assert np.array_equal(stimuli.mse_grid(system, plan),
                          np.column_stack([x0.ravel(), x1.ravel()]))
    # the breakpoints of input i (+-1 LSB), from the v1 MFs, each against the five fixed values
    for i in (0, 1):
        codes = set()
        for mf in (spec.mfs0, spec.mfs1)[i]:
            for p in (round(v * (1 << t)) for v in mf.points):     # units 2^-T
                cs = [p << (n - t)] if n >= t else (
                    [p >> (t - n)] if (p >> (t - n)) << (t - n) == p
                    else [p >> (t - n), (p >> (t - n)) + 1])
                codes |= {min(max(c + d, lo), hi) for c in cs for d in (-1, 0, 1)}
        assert set(stimuli.breakpoint_codes(plan, i).tolist()) == codes
        rows = {tuple(r) for r in stimuli.breakpoints(plan, np.random.default_rng(1)).tolist()}
        for b in codes:
            for v in (lo, -(1 << (n - 1)), 0, 1 << (n - 1), hi):
                assert ((b, v) if i == 0 else (v, b)) in rows
    # the corners: each input at -1, -1 + LSB, 1 - 2 LSB, 1 - LSB against those and 0
    corners = {tuple(r) for r in stimuli.corners(plan).tolist()}
    edge = (lo, lo + 1, hi - 1, hi)
    assert {(a, b) for a in edge for b in edge + (0,)} <= corners
    assert {(b, a) for a in edge for b in edge + (0,)} <= corners


@pytest.mark.parametrize("path,k,outputs", [
    ("specs/paper.toml", 2, 1), ("specs/sparse_3in.toml", 3, 1),
    ("specs/two_outputs.toml", 2, 2), ("tests/data/ctl_2in1out.fis", 2, 1),
    ("tests/data/imp_smooth3.fll", 3, 1), ("tb/data/smooth_2in.toml", 2, 1)])
def test_the_bench_reads_the_system_the_generator_built(path, k, outputs):
    system = load_system(ROOT / path)
    assert (system.k, len(system.outputs)) == (k, outputs)
    kind = Path(path).suffix[1:]
    if kind in ("fis", "fll"):
        from golden.general.importers import load_imported

        meta = build("tsfimm", "oneshot", spec=load_imported(ROOT / path, kind, snap=True)).meta
    else:
        meta = build("tsfimm", "oneshot", spec=str(ROOT / path)).meta
    check_meta(system, meta)
    assert [p for p in output_ports(system)] == [
        p["name"] for p in meta["ports"] if p["direction"] == "out" and p["name"] != "out_valid"]
    raw = stimuli.mse_grid(system, make_plan(system))
    assert raw.shape[1] == k and len(raw) >= 10_000
    assert raw.min() >= -(1 << system.n) and raw.max() <= (1 << system.n) - 1


def test_check_meta_refuses_another_system_or_other_ports():
    system = load_system("", n=8, t=4)
    meta = build("tsfimm", "oneshot", n=8, t=4).meta
    check_meta(system, meta)
    other = dataclasses.replace(system, t=5)
    with pytest.raises(AssertionError, match="another system"):
        check_meta(other, meta)
    bad = dict(meta, ports=[p for p in meta["ports"] if p["name"] != "x1"])
    with pytest.raises(AssertionError, match="ports"):
        check_meta(system, bad)
    assert meta["spec_toml"][0] == to_toml(system)


def test_matrix_covers_every_kind_in_ci_and_the_rest_is_slow(monkeypatch):
    for var in ("TB_N", "TB_T", "TB_RULES", "TB_SPECS", "TB_ARCH", "TB_SIM", "TB_DEEP",
                "TB_DEEP_FULL"):
        monkeypatch.delenv(var, raising=False)
    ci, slow = matrix.selected(), matrix.slow()
    ids = [c.id for c in ci + slow]
    assert len(ids) == len(set(ids))
    assert not set(ci) & set(slow)
    paper = [c for c in ci if c.spec is None]
    assert {(c.sim, c.arch) for c in paper} == {(s, a) for s in matrix.SIMS
                                                for a in matrix.ARCHS}
    assert any(c.rules == "active" for c in paper) and any(c.fmax for c in paper)
    files = {Path(c.spec).suffix for c in ci if c.spec}
    assert files == {".toml", ".fis", ".fll"}
    systems = [load_system(c.spec_path) for c in ci if c.spec]
    assert {s.k for s in systems} >= {1, 2, 3}
    assert any(len(s.outputs) > 1 for s in systems)
    assert any(not m.piecewise for s in systems for i in s.inputs for m in i.mfs)
    assert {c.sim for c in ci if c.spec} == set(matrix.SIMS)
    assert {c.divider for c in ci if c.spec} >= {None, "binary32"}
    # the slow share: the paper's full sweep and every system file on both of both axes
    every = {(c.n, c.t, c.arch, c.sim) for c in ci + slow if c.spec is None and c.rules == "all"
             and c.fmax is None and c.divider == "binary32"}
    assert every == {(n, t, a, s) for n in matrix.FULL_N for t in matrix.FULL_T
                     for a in matrix.ARCHS for s in matrix.SIMS}
    for f in matrix.system_files():
        assert {(c.arch, c.sim) for c in ci + slow if c.spec == f and c.divider is None} == \
            {(a, s) for a in matrix.ARCHS for s in matrix.SIMS}
    assert any(f.endswith(".fis") for f in matrix.system_files())
    assert any(f.endswith(".fll") for f in matrix.system_files())


def test_matrix_environment_selection(monkeypatch):
    monkeypatch.setenv("TB_N", "12")
    monkeypatch.setenv("TB_T", "6")
    monkeypatch.setenv("TB_SIM", "verilator")
    assert [c.id for c in matrix.selected()] == ["verilator-oneshot-n12-t6",
                                                 "verilator-pipeline-n12-t6"]
    assert matrix.slow() == []
    monkeypatch.delenv("TB_N")
    monkeypatch.delenv("TB_T")
    monkeypatch.setenv("TB_SPECS", str(ROOT / "tests/data/imp_ramp.fll"))
    monkeypatch.setenv("TB_ARCH", "pipeline")
    assert [c.id for c in matrix.selected()] == ["verilator-pipeline-imp_ramp.fll"]
    monkeypatch.setenv("TB_SIM", "modelsim")
    with pytest.raises(ValueError, match="TB_SIM must name icarus, verilator"):
        matrix.selected()


def test_axis_bench_reads_the_paper_controller_without_a_spec_file():
    """The AXI4-Stream bench's golden side of a TS-FIM top built from the paper's controller
    (``TB_SPEC`` empty, as ``tb/axis/configs.py`` runs it): the system of N, T, checked
    against the generator's ``spec_toml``."""
    import types

    from tb.axis.cocotb_axis import _general

    meta = build("tsfimm", "pipeline", n=8, t=4, interface="axis").meta
    plan, ports, divider = _general(types.SimpleNamespace(meta=meta, spec_path="", n=8, t=4))
    assert (plan.k, ports, divider) == (2, ["vd"], "binary32")
    with pytest.raises(AssertionError, match="another system"):
        _general(types.SimpleNamespace(meta=meta, spec_path="", n=8, t=5))


def test_exact_quotients_are_exact_and_found():
    """stimuli.exact_quotients: every sample it returns has an output whose fixed-divider
    quotient is an exact half before rounding (negative NUM among them), and the paper's
    controller at N = 8 has some; a wtsum system has no quotient."""
    from golden.general.convert import load_controller
    from golden.general.model import evaluate
    from golden.general.plan import make_general_plan

    plan = make_general_plan(load_controller(None, n=8, t=4).system)
    got = stimuli.exact_quotients(plan, np.random.default_rng(3), 500)
    assert 20 <= len(got) <= 500
    tr = evaluate(plan, got, trace=True, divider="fixed")
    num, den = (np.asarray(tr[k]).astype(object)[:, 0] for k in ("num", "den"))
    zf = plan.outputs[0].zf
    assert all(d != 0 and (2 * a * 256 + d * (1 << zf)) % (2 * d * (1 << zf)) == 0
               for a, d in zip(num, den))
    assert any(a < 0 for a in num) and any(a > 0 for a in num)
    from golden.general.importers import load_imported

    root = Path(__file__).resolve().parents[1]
    wtsum = make_general_plan(load_imported(str(root / "tests/data/imp_smooth3.fis"), "fis",
                                            n=8, t=6, snap=True))
    assert wtsum.defuzz == "wtsum"
    assert stimuli.exact_quotients(wtsum, np.random.default_rng(3), 10).shape == (0, 3)
