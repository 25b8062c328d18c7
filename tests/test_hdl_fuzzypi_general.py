"""The Fuzzy-PI controller around a general system (docs/fuzzypi.md, "A general system"):
amaranth.sim of :class:`hdl_gen.fuzzypi.FuzzyPI` on the general machine against
``golden.fuzzypi.run`` of ``golden.general.plan.make_system_plan`` every cycle, and that golden model
against the paper's controller read from its v1 file for the paper's controller written as v2."""

import dataclasses

import numpy as np
import pytest

from golden import fuzzypi as golden_fuzzypi
from golden.general.convert import controller_system_plan, load_controller
from golden.general.spec_toml import load_system, loads_system, to_toml
from golden.general.system import Output
from golden.general.plan import make_system_plan
from golden.spec import paper_controller
from tests.test_hdl_fuzzypi import (controller_stimulus, expected_outputs, left_a_limit,
                                    run_controller)

SPECS = "specs"


def _stream(plan, count, seed):
    """A stimulus of the v1 tests, ysp/y in the plan's sensor format."""
    return controller_stimulus(plan, count, seed)


# -- golden: the paper's controller as v2 is its v1 file's Fuzzy-PI, bit for bit ----------------

@pytest.mark.parametrize("n,t", [(8, 4), (16, 10)])
@pytest.mark.parametrize("divider", ["binary32", "fixed"])
def test_paper_v2_is_the_v1_fuzzypi(n, t, divider):
    v1 = controller_system_plan(load_controller(f"{SPECS}/paper.toml", n=n, t=t).system)
    v2 = make_system_plan(load_system(f"{SPECS}/paper_v2.toml", n=n, t=t))
    assert v2.ipm == v1.ipm and v2.im == v1.im
    rng = np.random.default_rng(n + t)
    ysp, y, valid, _ = _stream(v1, 4000, seed=n)
    # plus uniform samples over the whole sensor range and small errors (the linear bands)
    lo, hi = v1.ipm.y.min_int, v1.ipm.y.max_int
    ysp = np.concatenate([ysp, rng.integers(lo, hi + 1, 2000), np.zeros(2000, np.int64)])
    y = np.concatenate([y, rng.integers(lo, hi + 1, 2000),
                        rng.integers(-(1 << n), (1 << n) + 1, 2000)])
    valid = np.concatenate([valid, rng.random(4000) < 0.9])
    a = golden_fuzzypi.run(v1, ysp, y, valid, divider=divider)
    b = golden_fuzzypi.run(v2, ysp, y, valid, divider=divider)
    for key in golden_fuzzypi.RUN_KEYS:
        assert np.array_equal(a[key], b[key]), key
    # the stream reached both saturations and both limits
    assert {-(1 << n), (1 << n) - 1} <= set(a["x0"].tolist())
    assert {v1.im.vmin_q, v1.im.vmax_q} <= set(a["r"].tolist())


def test_paper_controller_gives_the_v1_constants():
    # by hand at N = 12: kp_q = 40·2^12, ki_q = rhu(0.3·4096 = 1228.8) = 1229, vmin_q =
    # rhu(-2867.2) = -2867, vmax_q = rhu(1638.4) = 1638; inputs and output of scale 1: the gains
    # shift by N, U = VD
    spec = paper_controller(n=12, t=6, kp=40.0, ki=0.3, vmin=-0.7, vmax=0.4)
    v2 = make_system_plan(spec)
    assert controller_system_plan(spec) == v2
    assert (v2.ipm.kp_q, v2.ipm.ki_q) == (40 << 12, 1229)
    assert (v2.ipm.x0_gain.shift, v2.ipm.x1_gain.shift) == (12, 12)
    assert (v2.im.vmin_q, v2.im.vmax_q, v2.im.u_shift, v2.im.u_offset) == (-2867, 1638, 0, 0)
    assert v2.im.r.frac_bits == 12


# -- golden: the scales of a general system --------------------------------------------------

def _general():
    return load_system(f"{SPECS}/pi_general.toml")


def _rhu(num, den):
    """Round half up of num/den (den > 0), exact."""
    return (2 * num + den) // (2 * den)


def test_general_scales_reference():
    """X0, X1 and U from the physical formulas (Fractions), not from the plan's integers."""
    from fractions import Fraction

    system = _general()
    plan = make_system_plan(system)
    n = system.n
    s0, s1 = (ip.scale for ip in plan.tsfim.inputs)
    so = plan.tsfim.outputs[0].scale
    assert (s0.scale, s1.scale, so.center, so.scale) == (4.0, 0.5, 0.5, 2.0)
    ysp, y, valid, _ = _stream(plan, 1500, seed=3)
    got = golden_fuzzypi.run(plan, ysp, y, valid, divider="fixed")
    kp_q = 3 << n                                           # kp = 3 at N bits: exact
    ki_q = _rhu(int(Fraction(0.7) * 2 ** 60), 2 ** (60 - n))  # rhu(0.7·2^N)
    lo, hi = -(1 << n), (1 << n) - 1
    sat = lambda v: min(max(v, lo), hi)
    for i in np.flatnonzero(valid):
        e, ed = int(got["e"][i]), int(got["ed"][i])
        # X = rhu(Kq·v·2^-N / s), units 2^-N of the scale: s0 = 4, s1 = 1/2
        x0 = sat(_rhu(kp_q * ed, 4 * 2 ** n))
        x1 = sat(_rhu(ki_q * e * 2, 2 ** n))
        assert (got["x0"][i], got["x1"][i]) == (x0, x1)
    fr = plan.im.r.frac_bits
    assert fr == n
    vd = got["vd"][valid]
    u = (Fraction(so.center) + Fraction(so.scale) * vd.astype(object) / 2 ** n) * 2 ** fr
    r_prev, rs = 0, []
    for uk in u:
        assert uk.denominator == 1
        r_prev = min(max(r_prev + int(uk), plan.im.vmin_q), plan.im.vmax_q)
        rs.append(r_prev)
    assert rs == got["r"][valid].tolist()


def test_small_output_scale_widens_r():
    """An output of scale 1/4: r gets N + 2 fractional bits, U = VD + c·2^(N+2), exact."""
    system = _general()
    small = dataclasses.replace(system, outputs=(Output(name="u", lo=-0.25, hi=0.25),),
                                rules=tuple(dataclasses.replace(
                                    r, consequents=(tuple(v / 16 for v in r.consequents[0]),))
                                    for r in system.rules))
    plan = make_system_plan(small)
    osc = plan.tsfim.outputs[0].scale
    assert osc.scale == 0.25
    assert plan.im.r.frac_bits == small.n + 2
    assert plan.im.u_shift == 0 and plan.im.u_offset == int(osc.center * 2 ** (small.n + 2))
    assert plan.im.vmax_q == int(np.floor(0.3 * 2 ** (small.n + 2) + 0.5))


# -- one-line refusals ----------------------------------------------------------------------

def _refused(system, match):
    with pytest.raises(ValueError, match=match) as info:
        make_system_plan(system)
    assert "\n" not in str(info.value)


def test_refusals():
    system = _general()
    _refused(dataclasses.replace(system, fuzzypi=None), r"needs the \[fuzzypi\] table")
    three = load_system(f"{SPECS}/sparse_3in.toml")
    _refused(dataclasses.replace(three, fuzzypi=system.fuzzypi), "two inputs .* has 3 inputs")
    two_out = load_system(f"{SPECS}/two_outputs.toml")
    _refused(dataclasses.replace(two_out, fuzzypi=system.fuzzypi), "one output")
    text = to_toml(system).replace("range = [-0.5, 0.5]", "range = [0.0, 0.5]", 1)
    _refused(loads_system(text), r"input 1 \('E'\).*centre 0\.25")


def test_pi_defaults_paper_in_a_v2_table():
    text = to_toml(_general())
    head = text[:text.index("[fuzzypi]")]
    s = loads_system(head + '[fuzzypi]\npi_defaults = "paper"\nkp = 3.0\n')
    assert s.fuzzypi == {"kp": 3.0, "ki": 0.1, "ymax": 180.0, "vmin": -0.2, "vmax": 0.2}
    assert loads_system(to_toml(s)).fuzzypi == s.fuzzypi
    with pytest.raises(ValueError, match="missing ki"):
        loads_system(head + "[fuzzypi]\nkp = 3.0\n")


# -- amaranth.sim of the FuzzyPI on the general machine against the golden model -------------

CASES = [
    pytest.param("paper_v2", 8, 4, "oneshot", "fixed", "all", 200, id="paper_v2-n8-os-fixed"),
    pytest.param("paper_v2", 8, 4, "pipeline", "binary32", "all", 250,
                 id="paper_v2-n8-p-b32"),
    pytest.param("pi_general", None, None, "oneshot", "fixed", "all", 200,
                 id="pi_general-os-fixed"),
    pytest.param("pi_general", None, None, "pipeline", "binary32", "all", 250,
                 id="pi_general-p-b32"),
    pytest.param("paper_v2", 8, 4, "pipeline", "fixed", "active", 250,
                 id="paper_v2-n8-p-active"),
]


@pytest.mark.parametrize("name,n,t,arch,divider,rules,count", CASES)
def test_fuzzypi_general_against_golden(name, n, t, arch, divider, rules, count):
    from hdl_gen.fuzzypi import FuzzyPI

    plan = make_system_plan(load_system(f"{SPECS}/{name}.toml", n=n, t=t))
    dut = FuzzyPI(plan=plan, arch=arch, divider=divider, rules=rules)
    check_general(plan, dut, count, divider)


def check_general(plan, dut, count, divider):
    extra = 40
    ysp, y, valid, rst = _stream(plan, count, seed=plan.n + len(dut.arch))
    got = run_controller(dut, {"ysp": ysp, "y": y, "in_valid": valid, "rst": rst},
                         ("out_valid", "r"), count, extra)
    ov, rr = expected_outputs(plan, dut.latency, ysp, y, valid, rst, extra, divider=divider)
    assert got["out_valid"] == ov
    assert got["r"] == rr
    gold = golden_fuzzypi.run(plan, ysp, y, valid, divider=divider)
    lo, hi = -(1 << plan.n), (1 << plan.n) - 1
    for key in ("x0", "x1"):
        assert {lo, hi} <= set(gold[key].tolist()), key
    vmin, vmax = plan.im.vmin_q, plan.im.vmax_q
    assert vmax in rr and vmin in rr
    assert left_a_limit(rr, vmin, vmax)


@pytest.mark.parametrize("ipm", [("ipm_e", "ipm_p"), ("ipm_y",), ("ipm_y", "ipm_e")])
def test_fuzzypi_general_explicit_stages(ipm):
    """IPM cuts (E alone, then E_prev and ED after its register: ipm_y) and fine general
    cuts: the parallel IM, latency len(stages) + 1."""
    from hdl_gen.fuzzypi import FuzzyPI

    plan = make_system_plan(_general())
    stages = ipm + ("in", "mfm", "om", "wm", "sum", "out")
    dut = FuzzyPI(plan=plan, arch="pipeline", stages=stages, divider="fixed")
    assert dut.latency == len(stages) + 1
    check_general(plan, dut, 200, "fixed")
