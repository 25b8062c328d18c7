# amaranth: UnusedElaboratable=no
"""amaranth.sim tests of the TS-FIMM against the golden model (hdl_gen.tsfimm).

Cycle convention: in cycle c the bench sets the inputs, reads the outputs (settled), then waits
for the rising edge. A sample presented in cycle c must appear in cycle c + latency.
"""

from pathlib import Path

import numpy as np
import pytest

from sim_stream import stream
from golden import load_spec, make_plan, paper_controller, random_spec
from golden.tsfim import evaluate, trace
from hdl_gen.tsfimm import ARCH_STAGES, CUTS, PROBES, TSFIMM


def _stream(dut, x0, x1, valid, **kw):
    return stream(dut, {"x0": x0, "x1": x1}, valid, **kw)


def _random_inputs(plan, count, seed):
    rng = np.random.default_rng(seed)
    lo, hi = plan.x.min_int, plan.x.max_int
    x0 = rng.integers(lo, hi + 1, count)
    x1 = rng.integers(lo, hi + 1, count)
    corners = [(lo, lo), (lo, hi), (hi, lo), (hi, hi), (0, 0), (lo, 0), (0, hi)]
    for j, (a, b) in enumerate(corners[:count]):
        x0[j], x1[j] = a, b
    return x0, x1


def _check_stream(dut, plan, x0, x1, valid):
    rows = _stream(dut, x0, x1, valid)
    want = evaluate(plan, x0, x1)
    lat = dut.latency
    for c, row in enumerate(rows):
        s = c - lat
        ok = 0 <= s < len(x0) and bool(valid[s])
        assert row["out_valid"] == int(ok), f"cycle {c}: out_valid"
        expected = int(want[s]) if ok else 0       # vd is 0 whenever out_valid is 0
        assert row["vd"] == expected, f"cycle {c} (sample {s}): vd {row['vd']} != {expected}"
    return sum(1 for v in valid if v)


EXAMPLE = load_spec(Path(__file__).resolve().parent.parent / "specs" / "example_5x3.toml")

CONFIGS = [
    (paper_controller(n=8, t=4), "oneshot", None, 300),
    (paper_controller(n=8, t=4), "pipeline", None, 300),
    (paper_controller(n=16, t=10), "oneshot", None, 150),
    (paper_controller(n=16, t=10), "pipeline", None, 150),
    (random_spec(41, n=11, t=7), "pipeline", CUTS, 150),
    (random_spec(42, n=6, t=3), "oneshot", ("mfm", "sum", "div"), 150),
    (random_spec(43, n=14, t=12), "oneshot", (), 100),
    # guard bits on the coefficients and the degrees (docs/numerics.md "Guard bits")
    (EXAMPLE, "pipeline", None, 150),
    (EXAMPLE.with_resolution(n=6, t=4), "oneshot", ("mfm", "wm", "out"), 150),
]


def test_configs_cover_guard_bits():
    # the bit-exactness runs above include plans with guard bits on mu and on the coefficients
    plans = [make_plan(s).tsfim for s, *_ in CONFIGS]
    assert any(p.mu.frac_bits > p.n and p.coef.frac_bits > p.n for p in plans)
    assert any(p.mu.frac_bits == p.n and p.coef.frac_bits == p.n for p in plans)


@pytest.mark.parametrize("spec,arch,stages,count", CONFIGS,
                         ids=[f"n{s.n}_t{s.t}_{a}_{'-'.join(st) if st is not None else 'arch'}"
                              for s, a, st, _ in CONFIGS])
def test_random_stream_with_gaps_matches_golden(spec, arch, stages, count):
    plan = make_plan(spec).tsfim
    dut = TSFIMM(plan=plan, arch=arch, stages=stages)
    x0, x1 = _random_inputs(plan, count, spec.n * 17 + spec.t)
    rng = np.random.default_rng(count)
    # one per clock for the first half (initiation interval 1), random gaps afterwards
    valid = np.ones(count, dtype=bool)
    valid[count // 2:] = rng.random(count - count // 2) < 0.6
    checked = _check_stream(dut, plan, x0, x1, valid)
    assert checked == valid.sum() > count // 2


@pytest.mark.parametrize("arch,stages,expected", [("oneshot", None, 1), ("pipeline", None, 4),
                                                  ("oneshot", CUTS, 8), ("oneshot", (), 0),
                                                  ("pipeline", ("om", "div"), 2)])
def test_measured_latency_equals_property(arch, stages, expected):
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    dut = TSFIMM(plan=plan, arch=arch, stages=stages)
    assert dut.latency == expected
    count = 12
    valid = np.zeros(count, dtype=bool)
    valid[0] = True                                  # a single sample in cycle 0
    x0 = np.full(count, 37)
    x1 = np.full(count, -120)
    rows = _stream(dut, x0, x1, valid)
    seen = [c for c, r in enumerate(rows) if r["out_valid"]]
    assert seen == [dut.latency]
    assert rows[dut.latency]["vd"] == int(evaluate(plan, [37], [-120])[0])


def test_probes_match_golden_trace():
    spec = random_spec(44, n=9, t=5)
    plan = make_plan(spec).tsfim
    dut = TSFIMM(plan=plan, stages=CUTS)
    count = 40
    x0, x1 = _random_inputs(plan, count, 3)
    names = ("mu0", "mu1", "z", "o", "a", "num", "den", "a_f32", "b_f32")
    rows = _stream(dut, x0, x1, np.ones(count, dtype=bool), probes=names)
    tr = trace(plan, x0, x1)
    key = {"a": "wm"}
    for name in names:
        d = dut.probe_delay(name)
        got = [rows[s + d][name] for s in range(count)]
        want = tr[key.get(name, name)]
        assert np.array_equal(np.array(got, dtype=np.int64), want.astype(np.int64)), name
    assert [dut.probe_delay(p) for p in PROBES] == [1, 1, 1, 2, 3, 3, 4, 5, 5, 5, 6, 8]


def test_reset_clears_samples_in_flight():
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    dut = TSFIMM(plan=plan, arch="pipeline")
    count = 30
    x0, x1 = _random_inputs(plan, count, 9)
    valid = np.ones(count, dtype=bool)
    rows = _stream(dut, x0, x1, valid, reset_at=(10,))
    want = evaluate(plan, x0, x1)
    lat = dut.latency
    # the edge ending cycle 10 resets every register: samples 7..10 are lost
    for c, row in enumerate(rows):
        s = c - lat
        lost = 7 <= s <= 10
        ok = 0 <= s < count and not lost
        assert row["out_valid"] == int(ok), c
        assert row["vd"] == (int(want[s]) if ok else 0), c


def test_properties():
    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    dut = TSFIMM(plan=plan, arch="pipeline")
    assert dut.stages == ARCH_STAGES["pipeline"] == ("in", "mfm", "om", "out")
    assert dut.arch == "pipeline" and dut.multipliers == 49 and dut.plan is plan
    assert TSFIMM(plan=plan).arch == "oneshot" and TSFIMM(plan=plan).latency == 1
    assert TSFIMM(plan=plan, stages=("in",)).arch == "custom"
    assert len(dut.mu0) == 7 and len(dut.o) == 49 and len(dut.z) == 49 and len(dut.a) == 49
    with pytest.raises(AttributeError):
        dut.latency = 3


def test_bad_parameters():
    plan = make_plan(paper_controller(n=8, t=4))
    with pytest.raises(TypeError, match="TSFIMPlan"):
        TSFIMM(plan=plan)
    with pytest.raises(ValueError, match="arch must be one of 'oneshot', 'pipeline'"):
        TSFIMM(plan=plan.tsfim, arch="fast")
    with pytest.raises(ValueError, match="unknown cut 'ofm'"):
        TSFIMM(plan=plan.tsfim, stages=("in", "ofm"))
    with pytest.raises(ValueError, match="repeated"):
        TSFIMM(plan=plan.tsfim, stages=("in", "in"))
    with pytest.raises(ValueError, match="pipeline order"):
        TSFIMM(plan=plan.tsfim, stages=("out", "in"))
    with pytest.raises(TypeError, match="sequence of cut names"):
        TSFIMM(plan=plan.tsfim, stages="in,out")
    with pytest.raises(ValueError, match="probe must be one of"):
        TSFIMM(plan=plan.tsfim).probe_delay("q")


def test_the_stream_check_can_fail():
    # one LSB more in one rule's C (hardware built from a mutated plan) must be caught
    import dataclasses

    plan = make_plan(paper_controller(n=8, t=4)).tsfim
    rules = list(plan.rules)
    rules[24] = dataclasses.replace(rules[24], cq=rules[24].cq + 1)    # rule ZZ/ZZ
    mutated = dataclasses.replace(plan, rules=tuple(rules))
    dut = TSFIMM(plan=mutated, arch="pipeline")
    rng = np.random.default_rng(7)
    x0 = rng.integers(-40, 40, 40)                  # near the centre, where rule 24 fires
    x1 = rng.integers(-40, 40, 40)
    with pytest.raises(AssertionError, match="vd"):
        _check_stream(dut, plan, x0, x1, np.ones(40, dtype=bool))


@pytest.mark.parametrize("divider,n,t", [("binary32", 8, 4), ("fixed", 8, 4), ("fixed", 16, 10)])
def test_reset_in_a_deep_pipeline_without_data_reset(divider, n, t):
    """A placement for a target clock is elaborated with data registers that do not reset
    (hdl_gen.pipeline.control_reset_only): a reset still loses exactly the samples in flight,
    and vd stays 0 while out_valid is 0, though stale data sits in the registers. At N = 16 the
    ECP5 placement splits the products in tiles, the top one multiplied in the fabric."""
    from hdl_gen.pipeline import control_reset_only
    from hdl_gen.tsfimm import place_tsfimm as place

    plan = make_plan(paper_controller(n=n, t=t)).tsfim
    stages = place(plan, divider=divider, target="ecp5", fmax_mhz=150 if n == 8 else 100).stages
    assert (n == 16) == ("wm_pp" in stages)
    dut = TSFIMM(plan=plan, stages=stages, divider=divider)
    lat = dut.latency
    assert lat > 12
    count = 60
    x0, x1 = _random_inputs(plan, count, 5)
    at = 30
    with control_reset_only():
        rows = _stream(dut, x0, x1, np.ones(count, dtype=bool), reset_at=(at,))
    want = evaluate(plan, x0, x1, divider=divider)
    for c, row in enumerate(rows):
        s = c - lat
        lost = at - lat + 1 <= s <= at
        ok = 0 <= s < count and not lost
        assert row["out_valid"] == int(ok), c
        assert row["vd"] == (int(want[s]) if ok else 0), c


@pytest.mark.parametrize("n,t", [(8, 4), (16, 10)])
def test_probes_of_the_row_replicated_structure(n, t):
    """With wm_in (ECP5 placements) MFM, consequents and OM are built once per row of rules;
    the probes (μ0_l from its row, μ1_k from row 0, every Z_g and O_g) match the golden trace
    and vd the golden model."""
    from hdl_gen.tsfimm import place_tsfimm as place

    spec = random_spec(45, n=n, t=t) if n == 8 else paper_controller(n=n, t=t)
    plan = make_plan(spec).tsfim
    stages = place(plan, divider="fixed", target="ecp5", fmax_mhz=100).stages
    assert "wm_in" in stages
    dut = TSFIMM(plan=plan, stages=stages, divider="fixed")
    count = 40
    x0, x1 = _random_inputs(plan, count, 8)
    names = ("mu0", "mu1", "z", "o")
    rows = _stream(dut, x0, x1, np.ones(count, dtype=bool), probes=names)
    tr = trace(plan, x0, x1, divider="fixed")
    for name in names:
        d = dut.probe_delay(name)
        got = [rows[s + d][name] for s in range(count)]
        assert np.array_equal(np.array(got, dtype=np.int64), tr[name].astype(np.int64)), name
    want = evaluate(plan, x0, x1, divider="fixed")
    assert [rows[s + dut.latency]["vd"] for s in range(count)] == [int(v) for v in want]
