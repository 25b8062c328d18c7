"""``--tunable consequents``: the formats of a retunable core, its plan, its hardware in
amaranth.sim, the generator's options and sidecar (docs/tunable.md)."""

import json
import re
import subprocess
import sys
import warnings

import numpy as np
import pytest

from golden.general.convert import load_controller
from golden.general.model import evaluate
from golden.general.plan import make_general_plan
from golden.general.tunable import (field_names, structure, structure_violation,
                                    tunable_formats, tunable_plan)
from golden.spec import SpecWarning
from tb.launch import REPO_ROOT

SYSTEMS = [(None, 8, 4), (None, 12, 8), ("specs/two_outputs.toml", None, None),
           ("specs/prod_tnorm.toml", None, None), ("specs/sparse_3in.toml", None, None),
           ("tests/data/ctl_2in1out.fis", 10, 6)]


def _system(spec, n=None, t=None):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        if spec is not None and spec.endswith(".fis"):
            from golden.general.importers import load_imported

            return load_imported(str(REPO_ROOT / spec), "fis", n=n, t=t, snap=True), "fixed"
        loaded = load_controller(None if spec is None else str(REPO_ROOT / spec), n=n, t=t)
    sys_ = loaded.system
    return sys_, loaded.divider if sys_.defuzz == "wtaver" else "fixed"


def _raw(system, count, seed=1):
    rng = np.random.default_rng(seed)
    return rng.integers(-(1 << system.n), 1 << system.n, size=(count, system.k))


@pytest.mark.parametrize("spec,n,t", SYSTEMS)
def test_untouched_plan_equals_none(spec, n, t):
    """The generating spec in the core's (widest) formats computes the none machine's outputs
    bit for bit: a power-up core is the none core."""
    system, divider = _system(spec, n, t)
    formats = tunable_formats(system)
    plan = tunable_plan(system, formats)
    base = make_general_plan(system)
    x = _raw(system, 20000)
    np.testing.assert_array_equal(evaluate(plan, x, divider=divider)["vd"],
                                  evaluate(base, x, divider=divider)["vd"])
    assert plan.cf == system.n + 6 and formats.coef_width == 1 + formats.coef_int + plan.cf
    assert all(rp.w_bits == formats.w_bits for rp in plan.rules)
    assert structure_violation(structure(plan), base) is None


def test_formats_hold_any_field_value():
    """Z, O·Z, NUM and DEN are sized for the extreme field values, not the spec's."""
    system, _ = _system(None, 8, 4)
    fm = tunable_formats(system)
    plan = tunable_plan(system, fm)
    lo, hi = fm.coef_range
    assert (fm.cf, fm.coef_int, fm.w_bits) == (14, 1, 12)
    for op in plan.outputs:
        for tm in op.terms:
            zlo, zhi = fm.zfull_range(8, 2)
            assert (tm.zfull.min_int, tm.zfull.max_int) == \
                (min(tm.zfull.min_int, zlo), max(tm.zfull.max_int, zhi))
            assert tm.zfull.min_int <= zlo and tm.zfull.max_int >= zhi
    for rp in plan.rules:
        assert rp.o_max == ((1 << rp.s_frac) * fm.w_max) << rp.shift


def test_value_out_of_field_range_is_one_line():
    system, _ = _system(None, 8, 4)
    fm = tunable_formats(system)
    import dataclasses

    rule = system.rules[3]
    big = dataclasses.replace(rule, consequents=((5.0, 0.0, 0.0),))
    other = dataclasses.replace(system, rules=system.rules[:3] + (big,) + system.rules[4:])
    with pytest.raises(ValueError, match=r"rule 4, output 'vd', coefficient of input 0: 5 "
                                         r"output units is outside") as info:
        tunable_plan(other, fm)
    assert "\n" not in str(info.value)


def test_structure_violation_names_the_difference():
    system, _ = _system(None, 8, 4)
    core = structure(tunable_plan(system, tunable_formats(system)))
    other, _ = _system("specs/paper_v2.toml", 8, 4)
    assert structure_violation(core, make_general_plan(other)) is None
    two, _ = _system("specs/two_outputs.toml")
    assert structure_violation(core, make_general_plan(two))


def test_field_names_order():
    system, _ = _system("specs/two_outputs.toml")
    plan = tunable_plan(system, tunable_formats(system))
    names = [f[0] for f in field_names(plan)]
    assert names[0] == "r0_w" and len(set(names)) == len(names)
    per_rule = sum(1 + sum(1 for op in plan.outputs if r in op.rules) * (plan.k + 1)
                   for r in range(len(plan.rules)))
    assert len(names) == per_rule


def _simulate(top, x):
    from amaranth.sim import Simulator

    got = []
    sim = Simulator(top)
    sim.add_clock(1e-6)

    async def bench(ctx):
        for j in range(len(x) + top.latency):
            ctx.set(top.in_valid, int(j < len(x)))
            if j < len(x):
                for i, port in enumerate(top.inputs):
                    ctx.set(port, int(x[j, i]))
            await ctx.tick()
            if ctx.get(top.out_valid):
                got.append([ctx.get(o) for o in top.outputs])

    sim.add_testbench(bench)
    sim.run()
    return np.array(got)


@pytest.mark.parametrize("spec,n,t,stages", [
    (None, 6, 4, None), (None, 6, 4, ("in", "mfm", "om", "out")),
    ("specs/two_outputs.toml", 6, 4, ("in", "mfm_1", "mfm", "om_1", "om", "wm_in", "wm", "sum",
                                      "out")),
    ("specs/prod_tnorm.toml", 6, 4, ("mfm", "om", "wm", "out")),
])
def test_untouched_hardware_equals_none_golden(spec, n, t, stages):
    from hdl_gen.general import GeneralTSFIM

    system, divider = _system(spec, n, t)
    plan = tunable_plan(system, tunable_formats(system))
    top = GeneralTSFIM(plan=plan, stages=stages or ("out",), divider=divider)
    assert top.regbank.switch_interval == top.latency
    x = _raw(system, 150, seed=3)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


@pytest.mark.parametrize("spec,target", [(None, "ecp5"), ("specs/two_outputs.toml", "xc6v")])
def test_placed_untouched_equals_none_golden(spec, target):
    """Placed for 100 MHz (--fmax): the multipliers of the fields are steps of the lanes the
    placer sees; the untouched core still equals the none golden."""
    from hdl_gen.general import GeneralTSFIM
    from hdl_gen.generate import _placement

    system, divider = _system(spec, 8, 4)
    plan = tunable_plan(system, tunable_formats(system))
    placement = _placement(plan, None, "all", target, 100.0, divider)
    top = GeneralTSFIM(plan=plan, stages=placement.stages, divider=divider, target=target,
                       reset="control")
    assert top.latency > 8 and top.regbank.switch_interval == top.latency
    x = _raw(system, 80, seed=4)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


def _generate(tmp_path, *args):
    return subprocess.run([sys.executable, "-m", "hdl_gen", "generate", "-o", str(tmp_path),
                           *args], capture_output=True, text=True, cwd=REPO_ROOT)


def test_tunable_all_refusals(tmp_path):
    """Smooth MFs are tunable; the active machine still needs its precondition: gaussmf,
    gbellmf, sigmf are nowhere 0, three MFs of an input overlap (one line, exit 2)."""
    from golden.general.spec_toml import to_toml

    (tmp_path / "a.toml").write_text(to_toml(_smooth("smooth_2in")))
    res = _generate(tmp_path, "--design", "tsfimm", "--tunable", "all", "--rules", "active",
                    "--spec", str(tmp_path / "a.toml"))
    assert res.returncode == 2, res.stderr
    errors = [ln for ln in res.stderr.splitlines() if "error:" in ln]
    assert len(errors) == 1 and "--rules active" in errors[0] and "n, m, p" in errors[0], \
        res.stderr


# -- --tunable all: the breakpoints and slopes of the piecewise MFs are fields too -----------

ALL_SYSTEMS = [s for s in SYSTEMS] + [("specs/prod_3in.toml", None, None)]


@pytest.mark.parametrize("spec,n,t", ALL_SYSTEMS)
def test_all_untouched_plan_equals_none(spec, n, t):
    """--tunable all: M = N + 4, every ramp at the core's G (the exact ramp), the breakpoint
    and slope fields at the spec's values: the none machine's outputs bit for bit."""
    system, divider = _system(spec, n, t)
    fm = tunable_formats(system, "all")
    plan = tunable_plan(system, fm)
    base = make_general_plan(system)
    x = _raw(system, 20000)
    np.testing.assert_array_equal(evaluate(plan, x, divider=divider)["vd"],
                                  evaluate(base, x, divider=divider)["vd"])
    assert plan.m == system.n + 4 == fm.m
    assert fm.point_width == 2 * system.t + 1 and fm.k_width == fm.k_max.bit_length()
    names = field_names(plan)
    kinds = [f[1] for f in names]
    assert "p" in kinds and "k" in kinds and len({f[0] for f in names}) == len(names)
    from hdl_gen.tunable import consequent_fields

    for f in consequent_fields(plan):      # every power-up value fits its field
        lo, hi = ((-(1 << (f.width - 1)), (1 << (f.width - 1)) - 1) if f.signed
                  else (0, (1 << f.width) - 1))
        assert lo <= f.init <= hi, f
    # B's breakpoints move: the same structure, other outputs
    from tb.tunable import variant

    b = variant(system, 4, mfs=True)
    plan_b = tunable_plan(b, fm)
    assert structure_violation(structure(plan), plan_b) is None
    assert [mf.points for ip in plan_b.inputs for mf in ip.mfs] != \
        [mf.points for ip in plan.inputs for mf in ip.mfs]


def test_all_structure_keeps_vertical_edges():
    """A B whose vertical edge (equal neighbouring points) becomes a ramp is another
    structure: one line naming the MF."""
    import dataclasses

    system, _ = _system("specs/sparse_3in.toml")
    fm = tunable_formats(system, "all")
    plan = tunable_plan(system, fm)
    inp = system.inputs[0]
    mf = inp.mfs[0]                     # trap (0, 0, 2, 4): a vertical rise
    moved = dataclasses.replace(mf, params=(0.0, 0.5) + mf.params[2:])
    b = dataclasses.replace(system, inputs=(dataclasses.replace(
        inp, mfs=(moved,) + inp.mfs[1:]),) + system.inputs[1:])
    why = structure_violation(structure(plan), tunable_plan(b, fm))
    assert why and "input 0, MF 0" in why and "vertical" in why


@pytest.mark.parametrize("spec,n,t,stages", [
    (None, 6, 4, None), (None, 6, 4, ("in", "mfm_1", "mfm_2", "mfm", "om", "out")),
    ("specs/two_outputs.toml", 6, 4, ("in", "mfm_1", "mfm", "om_1", "om", "wm_in", "wm", "sum",
                                      "out")),
    ("specs/sparse_3in.toml", 8, 5, ("mfm", "om", "wm", "out")),
])
def test_all_untouched_hardware_equals_none_golden(spec, n, t, stages):
    """The --tunable all core in amaranth.sim, its slave idle: the none golden model."""
    from hdl_gen.general import GeneralTSFIM

    system, divider = _system(spec, n, t)
    plan = tunable_plan(system, tunable_formats(system, "all"))
    top = GeneralTSFIM(plan=plan, stages=stages or ("out",), divider=divider)
    assert top.regbank.switch_interval == top.latency
    ramps = sum(1 for i, j in {(i, j) for r in plan.rules for i, j, _ in r.antecedents}
                for sp in plan.inputs[i].mfs[j].sides if sp.lo != sp.hi)
    fm = plan.tunable
    # the consequents core's multipliers, then one delta·k per ramp side
    assert top.multipliers == len(top.multiplier_widths)
    assert top.multiplier_widths[-ramps:] == tuple(
        (sp.delta.width, fm.k_width) for i, j in sorted(
            {(i, j) for r in plan.rules for i, j, _ in r.antecedents})
        for sp in plan.inputs[i].mfs[j].sides if sp.lo != sp.hi)
    x = _raw(system, 150, seed=3)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


@pytest.mark.parametrize("rules", ["all", "active"])
def test_all_placed_untouched_equals_none_golden(rules):
    """--tunable all placed for 100 MHz on ECP5: the slope products (and, active, the
    priority encoder of the segments) are steps the placer sees; the untouched core equals
    the none golden."""
    from hdl_gen.general import GeneralTSFIM
    from hdl_gen.general_active import ActiveGeneralTSFIM
    from hdl_gen.generate import _placement

    system, divider = _system(None, 8, 4)
    plan = tunable_plan(system, tunable_formats(system, "all"))
    placement = _placement(plan, None, rules, "ecp5", 100.0, divider)
    cls = ActiveGeneralTSFIM if rules == "active" else GeneralTSFIM
    top = cls(plan=plan, stages=placement.stages, divider=divider, target="ecp5",
              reset="control")
    assert top.latency > 8 and top.regbank.switch_interval == top.latency
    x = _raw(system, 80, seed=4)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


@pytest.mark.parametrize("spec,stages", [(None, ("out",)),
                                         (None, ("in", "mfm", "om_1", "om", "wm", "sum", "out")),
                                         ("specs/approx_1in.toml", ("in", "mfm", "om", "out"))])
def test_active_all_untouched_equals_none_golden(spec, stages):
    """--rules active --tunable all: the segments found from the degrees (a priority
    encoder), not from constant bounds; the untouched core equals the none golden."""
    from hdl_gen.general_active import ActiveGeneralTSFIM

    system, divider = _system(spec, 8, 4)
    plan = tunable_plan(system, tunable_formats(system, "all"))
    top = ActiveGeneralTSFIM(plan=plan, stages=stages, divider=divider)
    x = _raw(system, 120, seed=6)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


def test_active_all_checks_the_loaded_precondition(tmp_path):
    """golden eval --for / regmap --for an active-rule --tunable all core: a B whose moved
    breakpoints make three MFs overlap is refused in one line (exit 2); a B whose points keep
    their order is taken."""
    from golden.general.spec_toml import to_toml
    from golden.general.tunable import core_plan
    from tb.tunable import variant

    res = _generate(tmp_path, "--design", "tsfimm", "--rules", "active", "--n", "8", "--t",
                    "4", "--tunable", "all", "--name", "core")
    assert res.returncode == 0, res.stderr
    meta = json.loads((tmp_path / "core.json").read_text())
    assert meta["tunable"]["rule_set"] == "active"
    system_a, _ = _system(None, 8, 4)
    good, bad = variant(system_a, 1, mfs=True, ordered=True), variant(system_a, 1, mfs=True)
    core_plan(meta, good)
    with pytest.raises(ValueError, match="precondition"):
        core_plan(meta, bad)
    (tmp_path / "bad.toml").write_text(to_toml(bad))
    (tmp_path / "good.toml").write_text(to_toml(good))
    for spec, rc in (("good.toml", 0), ("bad.toml", 2)):
        res = subprocess.run([sys.executable, "-m", "hdl_gen", "regmap", "--for",
                              str(tmp_path / "core.json"), "--spec", str(tmp_path / spec)],
                             capture_output=True, text=True, cwd=REPO_ROOT)
        assert res.returncode == rc, res.stderr
    assert "precondition" in res.stderr
    assert len([ln for ln in res.stderr.splitlines() if "error:" in ln]) == 1


def test_all_golden_eval_and_regmap_for_design(tmp_path):
    """golden eval --spec B --for and hdl_gen regmap --for a --tunable all core, B with moved
    breakpoints: B in the core's formats; the image holds B's breakpoints and slopes."""
    from golden.general.spec_toml import to_toml
    from golden.general.tunable import core_plan
    from hdl_gen.tunable import image
    from tb.tunable import variant

    res = _generate(tmp_path, "--design", "tsfimm", "--spec",
                    str(REPO_ROOT / "specs/sparse_3in.toml"), "--n", "8", "--t", "5",
                    "--tunable", "all", "--name", "core")
    assert res.returncode == 0, res.stderr
    meta = json.loads((tmp_path / "core.json").read_text())
    assert meta["tunable"]["kind"] == "all" and meta["tunable"]["formats"]["m"] == 12
    from hdl_gen.regmap import Field, layout, rdl_available

    fields = [Field(f["name"], f["width"], f["signed"], f["init"])
              for f in meta["tunable"]["fields"]]
    assert layout(fields).to_dict() == meta["regmap"] and fields[0].name == "i0_m0_p0"
    if rdl_available():
        root = layout(fields).compile_rdl("core")
        assert len(list(root.top.registers())) == len(meta["regmap"]["registers"]) + 1
    system_a, _ = _system("specs/sparse_3in.toml", 8, 5)
    system_b = variant(system_a, 3, mfs=True)
    (tmp_path / "b.toml").write_text(to_toml(system_b))
    plan_b = core_plan(meta, system_b)
    names = [inp.name for inp in system_a.inputs]
    header, lines = _eval_for(tmp_path, system_a, plan_b, 8)
    cols = [header.index(f"{o.name}_int") for o in system_a.outputs]
    got = np.array([[int(line.split(",")[c]) for c in cols] for line in lines[1:]])
    xcols = [header.index(f"{nm}_int") for nm in names]
    x = np.array([[int(line.split(",")[c]) for c in xcols] for line in lines[1:]])
    want = evaluate(plan_b, x, divider="fixed")["vd"]
    np.testing.assert_array_equal(got, want)
    assert (want != evaluate(core_plan(meta, system_a), x)["vd"]).any()
    img = _regmap_image(tmp_path)
    want_img = image(meta, plan_b)
    assert [(w["addr"], w["data"]) for w in img["writes"]] == want_img
    words = dict(want_img[:-1])
    value = {}
    for r in meta["regmap"]["registers"]:         # a field's words, low word first
        got, n = value.get(r["field"], (0, 0))
        value[r["field"]] = (got | words[r["addr"]] << (32 * n), n + 1)
    p = plan_b.inputs[1].mfs[1].points[1]
    assert p < 0 and value["i1_m1_p1"][0] == p & ((1 << (2 * 5 + 1)) - 1)
    assert value["i1_m1_k_rise"] == (plan_b.inputs[1].mfs[1].sides[0].k, 2)


def test_sidecar_and_rdl(tmp_path):
    res = _generate(tmp_path, "--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t",
                    "4", "--tunable", "consequents")
    assert res.returncode == 0, res.stderr
    name = "tsfimm_p_n8_t4_tc"
    meta = json.loads((tmp_path / f"{name}.json").read_text())
    assert meta["parameters"]["tunable"] == "consequents"
    assert meta["tunable"]["switch_interval"] == meta["latency"] == 4
    assert meta["regmap"]["bus"] == "axi4-lite" and meta["regmap"]["commit_addr"] == 0
    assert len(meta["regmap"]["registers"]) == 49 * 4
    names = [p["name"] for p in meta["ports"]]
    from hdl_gen.regbank import AXIL_PORTS

    assert all(p in names for p, _, _ in AXIL_PORTS)
    assert (tmp_path / f"{name}.rdl").is_file()
    from hdl_gen.regmap import Field, layout, rdl_available

    fields = [Field(f["name"], f["width"], f["signed"], f["init"])
              for f in meta["tunable"]["fields"]]
    assert layout(fields).to_dict() == meta["regmap"]
    if rdl_available():
        root = layout(fields).compile_rdl(name)
        assert len(list(root.top.registers())) == 49 * 4 + 1
    # the generator is deterministic: a second run writes the same files
    again = tmp_path / "again"
    _generate(again, "--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t", "4",
              "--tunable", "consequents")
    for suffix in (".v", ".json", ".rdl"):
        assert (again / f"{name}{suffix}").read_text() == \
            (tmp_path / f"{name}{suffix}").read_text()


def test_none_is_todays_machine():
    from hdl_gen.generate import build

    a = build("tsfimm", "pipeline", n=8, t=4)
    b = build("tsfimm", "pipeline", n=8, t=4, tunable="none")
    assert a.verilog == b.verilog and a.meta == b.meta
    assert "tunable" not in a.meta and "regmap" not in a.meta


def _golden_eval(*args):
    return subprocess.run([sys.executable, "-m", "golden", "eval", *args], capture_output=True,
                          text=True, cwd=REPO_ROOT)


def _regmap_image(tmp_path):
    """``hdl_gen regmap --for core.json --spec b.toml -o image.json`` (all in ``tmp_path``):
    the image it wrote."""
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "regmap", "--for",
                          str(tmp_path / "core.json"), "--spec", str(tmp_path / "b.toml"), "-o",
                          str(tmp_path / "image.json")], capture_output=True, text=True,
                         cwd=REPO_ROOT)
    assert res.returncode == 0, res.stderr
    return json.loads((tmp_path / "image.json").read_text())


def _eval_for(tmp_path, system_a, plan_b, n, seed=9):
    """``golden eval --spec b.toml --for core.json`` (both in ``tmp_path``) on 200 random raw
    inputs of ``system_a`` written in physical units of ``plan_b``'s scales at N = ``n``:
    ``(header, lines)`` of its CSV (the header split, the data lines)."""
    x = _raw(system_a, 200, seed=seed)
    phys = [[ip.scale.center + ip.scale.scale * v / (1 << n) for v, ip in zip(row, plan_b.inputs)]
            for row in x.tolist()]
    names = [inp.name for inp in system_a.inputs]
    (tmp_path / "in.csv").write_text(",".join(names) + "\n" + "".join(
        ",".join(repr(v) for v in row) + "\n" for row in phys))
    res = _golden_eval("--spec", str(tmp_path / "b.toml"), "--for", str(tmp_path / "core.json"),
                       "--in", str(tmp_path / "in.csv"), "--out", "-")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.strip().splitlines()
    return lines[0].split(","), lines


def test_golden_eval_for_design(tmp_path):
    """``python -m golden eval --spec B --for DESIGN.json``: B in the core's formats, what the
    core loaded with B computes (the bench tb/tunable checks the core against it); a B of
    another structure is refused in one line (exit 2)."""
    from golden.general.spec_toml import to_toml
    from golden.general.tunable import TunableFormats
    from tb.tunable import variant

    res = _generate(tmp_path, "--design", "tsfimm", "--spec",
                    str(REPO_ROOT / "specs/two_outputs.toml"), "--n", "8", "--t", "4",
                    "--tunable", "consequents", "--name", "core")
    assert res.returncode == 0, res.stderr
    meta = json.loads((tmp_path / "core.json").read_text())
    system_a, _ = _system("specs/two_outputs.toml", 8, 4)
    system_b = variant(system_a, 3)
    (tmp_path / "b.toml").write_text(to_toml(system_b))
    fm = TunableFormats.from_dict(meta["tunable"]["formats"])
    plan_b = tunable_plan(system_b, fm)
    names = [inp.name for inp in system_a.inputs]
    header, lines = _eval_for(tmp_path, system_a, plan_b, 8)
    cols = [header.index(f"{o.name}_int") for o in system_a.outputs]
    got = np.array([[int(line.split(",")[c]) for c in cols] for line in lines[1:]])
    # the raw inputs it fed (clamped to the inputs' declared ranges first)
    xcols = [header.index(f"{nm}_int") for nm in names]
    x = np.array([[int(line.split(",")[c]) for c in xcols] for line in lines[1:]])
    want = evaluate(plan_b, x, divider="fixed")["vd"]
    np.testing.assert_array_equal(got, want)
    # B differs from A: the core's power-up outputs are not B's
    assert (want != evaluate(tunable_plan(system_a, fm), x)["vd"]).any()
    res = _golden_eval("--spec", str(REPO_ROOT / "specs/prod_tnorm.toml"), "--for",
                       str(tmp_path / "core.json"), "--in", str(tmp_path / "in.csv"),
                       "--out", "-")
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1, res.stderr
    assert "--for" in res.stderr
    none = _generate(tmp_path / "none", "--design", "tsfimm", "--n", "8", "--t", "4",
                     "--name", "plain")
    assert none.returncode == 0
    res = _golden_eval("--for", str(tmp_path / "none" / "plain.json"), "--in",
                       str(tmp_path / "in.csv"), "--out", "-")
    assert res.returncode == 2 and "not a retunable core" in res.stderr


@pytest.mark.parametrize("spec,stages", [(None, ("out",)),
                                         (None, ("in", "mfm", "om_1", "om", "wm", "sum", "out")),
                                         ("specs/approx_1in.toml", ("in", "mfm", "om", "out"))])
def test_active_untouched_equals_none_golden(spec, stages):
    """--rules active --tunable consequents: per cell the candidate rules' fields selected by
    the segments, then the multipliers; the untouched core equals the none golden."""
    from hdl_gen.general_active import ActiveGeneralTSFIM

    system, divider = _system(spec, 8, 4)
    plan = tunable_plan(system, tunable_formats(system))
    top = ActiveGeneralTSFIM(plan=plan, stages=stages, divider=divider)
    assert top.regbank.switch_interval == top.latency
    # per cell s·W; per cell and output k products Aq·x and O·Z
    assert top.multipliers == top.cells * (1 + len(plan.outputs) * (plan.k + 1))
    x = _raw(system, 120, seed=6)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


def test_rule_without_antecedents():
    """A rule of don't-cares only: O = W << (M + shift), W a field (no multiplier)."""
    import dataclasses

    from golden.general.system import Rule
    from hdl_gen.general import GeneralTSFIM

    system, divider = _system("specs/sparse_3in.toml")
    extra = Rule(antecedents=(None,) * system.k,
                 consequents=tuple((0.0,) * system.k + (1.0,) for _ in system.outputs),
                 weight=0.25)
    system = dataclasses.replace(system, rules=system.rules + (extra,))
    plan = tunable_plan(system, tunable_formats(system))
    top = GeneralTSFIM(plan=plan, stages=("in", "mfm", "om", "wm", "sum", "out"),
                       divider=divider)
    x = _raw(system, 60, seed=2)
    want = evaluate(make_general_plan(system), x, divider=divider)["vd"]
    np.testing.assert_array_equal(_simulate(top, x), want)


def test_regmap_image_and_driver(tmp_path):
    """``python -m hdl_gen regmap --for DESIGN.json --spec NEW.toml -o IMAGE.json``: every word
    of the map in order, unsigned 32-bit data, the commit last; Driver applies it through a
    write(addr, data) callable; another structure is refused in one line (exit 2)."""
    from golden.general.spec_toml import to_toml
    from golden.general.tunable import TunableFormats
    from hdl_gen.tunable import Driver, image
    from tb.tunable import variant

    res = _generate(tmp_path, "--design", "tsfimm", "--n", "8", "--t", "4", "--tunable",
                    "consequents", "--name", "core")
    assert res.returncode == 0, res.stderr
    meta = json.loads((tmp_path / "core.json").read_text())
    system_a, _ = _system(None, 8, 4)
    system_b = variant(system_a, 8)
    (tmp_path / "b.toml").write_text(to_toml(system_b))
    img = _regmap_image(tmp_path)
    fm = TunableFormats.from_dict(meta["tunable"]["formats"])
    want = image(meta, tunable_plan(system_b, fm))
    assert [(w["addr"], w["data"]) for w in img["writes"]] == want
    assert want[-1] == (meta["regmap"]["commit_addr"], 1)
    assert [a for a, _ in want[:-1]] == [r["addr"] for r in meta["regmap"]["registers"]]
    assert all(0 <= d < 1 << 32 for _, d in want)
    # a negative coefficient: its two's complement in the field's low bits
    regs = {r["addr"]: r for r in meta["regmap"]["registers"]}
    fields = {f["name"]: f for f in meta["tunable"]["fields"]}
    negative = [(a, d) for a, d in want[:-1] if fields[regs[a]["field"]]["signed"]
                and d >> (regs[a]["bits"] - 1)]
    assert negative and all(d < 1 << regs[a]["bits"] for a, d in negative)
    seen = []
    assert Driver(lambda a, d: seen.append((a, d)), base=0x4000).apply(
        str(tmp_path / "image.json")) == len(want)
    assert seen == [(0x4000 + a, d) for a, d in want]
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "regmap", "--for",
                          str(tmp_path / "core.json"), "--spec",
                          str(REPO_ROOT / "specs/prod_tnorm.toml")], capture_output=True,
                         text=True, cwd=REPO_ROOT)
    assert res.returncode == 2 and "error:" in res.stderr
    assert len([ln for ln in res.stderr.splitlines() if "error:" in ln]) == 1


def test_fuzzypi_sidecar_and_eval_for(tmp_path):
    """A Fuzzy-PI with a retunable TS-FIM: the AXI4-Lite ports on the controller's top, the
    bank's switch interval the IPM's latency plus the TS-FIM's, the core's divider read by
    ``golden eval --for`` (binary32 here, not the TS-FIM's default)."""
    import json

    from hdl_gen.generate import build

    gen = build("fuzzypi", n=8, t=4, tunable="consequents",
                stages=("ipm_e", "ipm_p", "in", "mfm", "om", "sum", "out"))
    # IPM 2 + TS-FIM 5 edges read the bank; the IM's register does not
    assert gen.meta["tunable"]["switch_interval"] == 7 == gen.meta["latency"] - 1
    assert {"s_axil_awaddr", "s_axil_rdata"} <= {p["name"] for p in gen.meta["ports"]}
    assert gen.meta["parameters"]["divider"] == "binary32"
    path = tmp_path / "core.json"
    path.write_text(json.dumps(gen.meta))
    pts = tmp_path / "in.csv"
    pts.write_text("x0,x1\n0.25,-0.5\n1,1\n")
    res = subprocess.run([sys.executable, "-m", "golden", "eval", "--for", str(path), "--in",
                          str(pts), "--out", "-"], capture_output=True, text=True,
                         cwd=REPO_ROOT)
    assert res.returncode == 0, res.stderr
    bad = subprocess.run([sys.executable, "-m", "golden", "eval", "--for", str(path),
                          "--divider", "fixed", "--in", str(pts), "--out", "-"],
                         capture_output=True, text=True, cwd=REPO_ROOT)
    assert bad.returncode == 2 and "divides with binary32" in bad.stderr, bad.stderr


def test_fuzzypi_all_has_pi_fields(tmp_path):
    """``--design fuzzypi --tunable all`` (one channel): kp, ki, vmin, vmax are the last four
    fields, their power-up values the spec's, the switch interval the IPM's and TS-FIM's
    latency plus one
    (the IM reads the bank); ``hdl_gen regmap --for`` writes B's quantised constants and
    refuses, in one line, a gain beyond its field, vmin > vmax and a wider ymax."""
    import dataclasses
    import json

    from golden.general.convert import load_controller
    from golden.general.plan import make_system_plan
    from golden.general.tunable import PIFormats, pi_values
    from hdl_gen.generate import build
    from hdl_gen.tunable import image_for

    gen = build("fuzzypi", n=8, t=4, tunable="all", divider="fixed",
                stages=("ipm_e", "ipm_m1", "ipm_p", "in", "mfm", "om", "sum", "out"))
    meta = gen.meta
    # the IPM's 3 and the TS-FIM's 5 edges, then the IM's input register (it reads the limit
    # fields there, with the sample's VD) and R
    assert meta["latency"] == 3 + 5 + 2
    assert meta["tunable"]["switch_interval"] == 3 + 5 + 1
    fields = meta["tunable"]["fields"]
    plan = make_system_plan(load_controller(None, n=8, t=4).system)
    assert [(f["name"], f["width"], f["signed"], f["init"]) for f in fields[-4:]] == [
        ("pi_kp", 20, False, plan.ipm.kp_q), ("pi_ki", 20, False, plan.ipm.ki_q),
        ("pi_vmin", 9, True, plan.im.vmin_q), ("pi_vmax", 9, True, plan.im.vmax_q)]
    # kp = 2000 needs 11 integer bits; the field holds twice: 12, at 2^-8
    pf = PIFormats.from_dict(meta["tunable"]["pi"])
    assert (pf.gain_bits, pf.r_bits, pf.r_frac, pf.y_bits) == (20, 9, 8, 17)
    system = load_controller(None, n=8, t=4).system
    b = dataclasses.replace(system, fuzzypi=dict(system.fuzzypi, kp=1000.0, ki=0.25,
                                                 vmin=-0.5, vmax=0.125))
    words = {w["addr"]: w["data"] for w in image_for(meta, b)["writes"]}
    addr = {r["field"]: r["addr"] for r in meta["regmap"]["registers"]}
    assert words[addr["pi_kp"]] == 1000 << 8 and words[addr["pi_ki"]] == 64
    assert words[addr["pi_vmin"]] == (-128) & 0x1FF and words[addr["pi_vmax"]] == 32
    assert pi_values(pf, b) == {"pi_kp": 256000, "pi_ki": 64, "pi_vmin": -128, "pi_vmax": 32}
    for change, word in ((dict(kp=4096.0), "pi_kp field holds 0 .. 4095.99609375 (20 bits at 2^-8)"),
                         (dict(vmin=0.2, vmax=-0.2), "vmin 0.2 > vmax -0.2"),
                         (dict(vmax=1.5), "pi_vmax field holds [-1, 0.99609375]"),
                         (dict(ymax=300.0), "ymax 300 needs y ports of 18 bits")):
        bad = dataclasses.replace(system, fuzzypi=dict(system.fuzzypi, **change))
        with pytest.raises(ValueError, match=re.escape(word)):
            image_for(meta, bad)
    # the CLI: the same image, and the refusal in one line (exit 2)
    path = tmp_path / "core.json"
    path.write_text(json.dumps(meta))
    spec = tmp_path / "b.toml"
    from golden.general.spec_toml import to_toml

    spec.write_text(to_toml(dataclasses.replace(system, fuzzypi=dict(system.fuzzypi,
                                                                     kp=4096.0))))
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "regmap", "--for", str(path),
                          "--spec", str(spec)], capture_output=True, text=True, cwd=REPO_ROOT)
    assert res.returncode == 2 and "pi_kp field holds" in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1, res.stderr
    # with --tunable consequents, and on a channel core, they stay constants
    tc = build("fuzzypi", n=8, t=4, tunable="consequents")
    assert "pi" not in tc.meta["tunable"]
    assert not any(f["name"].startswith("pi_") for f in tc.meta["tunable"]["fields"])


def test_channel_core_all_has_gain_fields():
    """``--tunable all`` on a channel core: a kp, ki field pair per channel when the spec has
    [[fuzzypi.channels]] entries (one pair for all without), no limit fields; a B with other
    limits, entries that do not match the core's sets, or more than 16 channels with entries
    are refused in one line."""
    import dataclasses

    from golden.general.convert import load_controller
    from golden.general.plan import make_channel_plans
    from golden.general.tunable import PI_MAX_SETS, PIFormats, pi_formats, pi_values
    from golden.plan import channel_im_plan
    from hdl_gen.generate import build
    from hdl_gen.tunable import image_for

    spec = str(REPO_ROOT / "specs/pi_channels.toml")
    gen = build("fuzzypi", spec=spec, arch="pipeline", tunable="all")
    meta = gen.meta
    system = load_controller(spec).system
    plans = make_channel_plans(system)
    names = [f["name"] for f in meta["tunable"]["fields"]]
    assert names[-8:] == [f"pi_c{c}_{g}" for c in range(4) for g in ("kp", "ki")]
    assert not any(n in names for n in ("pi_vmin", "pi_vmax"))
    init = {f["name"]: f["init"] for f in meta["tunable"]["fields"]}
    assert [init[f"pi_c{c}_kp"] for c in range(4)] == [p.ipm.kp_q for p in plans]
    pf = PIFormats.from_dict(meta["tunable"]["pi"])
    assert pf.sets == 4 and not pf.limits
    # B: channel 2's kp doubled; the image writes it, the others as they were
    entries = list(system.fuzzypi["channels"])
    entries[2] = dict(entries[2], kp=6.0)
    b = dataclasses.replace(system, fuzzypi=dict(system.fuzzypi, channels=tuple(entries)))
    vals = pi_values(pf, b)
    assert vals["pi_c2_kp"] == 2 * init["pi_c2_kp"] and vals["pi_c0_kp"] == init["pi_c0_kp"]
    words = {w["addr"]: w["data"] for w in image_for(meta, b)["writes"]}
    addr = {r["field"]: r["addr"] for r in meta["regmap"]["registers"]}
    assert words[addr["pi_c2_kp"]] == vals["pi_c2_kp"]
    entries[1] = dict(entries[1], vmax=0.25)
    other = dataclasses.replace(system, fuzzypi=dict(system.fuzzypi, channels=tuple(entries)))
    with pytest.raises(ValueError, match="a channel core's limits are not fields"):
        image_for(meta, other)
    flat = dataclasses.replace(system, fuzzypi={k: v for k, v in system.fuzzypi.items()
                                                if k != "channels"})
    with pytest.raises(ValueError, match="give this controller 4 \\[\\[fuzzypi.channels\\]\\] entries"):
        image_for(meta, flat)
    # one pair for all channels without entries
    shared = build("fuzzypi", n=8, t=4, channels=5, arch="oneshot", tunable="all")
    assert [f["name"] for f in shared.meta["tunable"]["fields"]][-2:] == ["pi_kp", "pi_ki"]
    # more than PI_MAX_SETS channels with entries
    many = dataclasses.replace(system, fuzzypi=dict(system.fuzzypi,
                                                    channels=({},) * (PI_MAX_SETS + 1)))
    mplans = make_channel_plans(many)
    with pytest.raises(ValueError, match=f"at most {PI_MAX_SETS} channels, not 17"):
        pi_formats(mplans, channel_im_plan(p.im for p in mplans))


def test_regmap_for_fuzzypi3_and_an_imported_b(tmp_path):
    """``hdl_gen regmap --for`` a ``fuzzypi3 --tunable all`` core takes the spec it was
    generated from (the joints made as the generator makes them: each joint's gains and
    torque limits); a B without a [fuzzypi] table (an imported .fis) loads a Fuzzy-PI core's
    TS-FIM and writes its power-up PI values."""
    import json

    import dataclasses

    from golden.general.importers import load_imported
    from golden.general.spec_toml import to_toml
    from hdl_gen.generate import build

    spec = tmp_path / "a.toml"
    spec.write_text(to_toml(load_controller(None, n=8, t=4).system))
    fis = REPO_ROOT / "tests/data/ctl_2in1out.fis"
    for gen, arg in ((build("fuzzypi3", n=8, t=4, arch="oneshot", tunable="all"),
                      ["--spec", str(spec)]),
                     (build("fuzzypi", spec=dataclasses.replace(
                         load_imported(fis, "fis", snap=True),
                         fuzzypi={"kp": 3.0, "ki": 0.5, "ymax": 10.0, "vmin": -0.5,
                                  "vmax": 0.5}), arch="oneshot", tunable="all"),
                      ["--fis", str(fis)])):
        path = tmp_path / f"{gen.name}.json"
        path.write_text(json.dumps(gen.meta))
        res = subprocess.run([sys.executable, "-m", "hdl_gen", "regmap", "--for", str(path),
                              *arg], capture_output=True, text=True, cwd=REPO_ROOT)
        assert res.returncode == 0, res.stderr
        words = {w["addr"]: w["data"] for w in json.loads(res.stdout)["writes"]}
        addr = {r["field"]: r["addr"] for r in gen.meta["regmap"]["registers"]}
        pis = [f for f in gen.meta["tunable"]["fields"] if f["name"].startswith("pi_")]
        assert len(pis) == (6 if gen.meta["design"] == "fuzzypi3" else 4)
        for f in pis:
            assert words[addr[f["name"]]] == f["init"] & ((1 << f["width"]) - 1), f


def test_axis_top_passes_the_bus_through(tmp_path):
    """``--interface axis --tunable consequents``: the AXI4-Lite ports beside the AXI4-Stream
    ones (not packed into tdata), the register map in the sidecar, and the generated
    testbench (its slave idle) passes on Icarus."""
    import json

    res = _generate(tmp_path, "--design", "tsfimm", "--arch", "pipeline", "--n", "8", "--t",
                    "4", "--tunable", "consequents", "--interface", "axis")
    assert res.returncode == 0, res.stderr
    meta = json.loads((tmp_path / "tsfimm_p_n8_t4_tc_axis.json").read_text())
    names = [p["name"] for p in meta["ports"]]
    assert "s_axis_tdata" in names and "s_axil_awaddr" in names and "regmap" in meta
    assert [f["name"] for f in meta["axis"]["s_axis_tdata"]] == ["x0", "x1"]
    tb = (tmp_path / "tsfimm_p_n8_t4_tc_axis_tb.v").read_text()
    assert ".s_axil_awvalid(1'd0)" in tb
    vvp = tmp_path / "tb.vvp"
    subprocess.run(["iverilog", "-g2012", "-o", str(vvp), str(tmp_path / "tsfimm_p_n8_t4_tc_axis_tb.v"),
                    str(tmp_path / "tsfimm_p_n8_t4_tc_axis.v")], check=True, cwd=tmp_path)
    run = subprocess.run(["vvp", "-n", str(vvp)], capture_output=True, text=True, cwd=tmp_path,
                         timeout=300)
    assert "PASS" in run.stdout, run.stdout + run.stderr


# -- a loaded controller's accuracy: MSE within 1.05 x the ideal quantiser ---------------------

# CI: the paper's controller and a 3-input system; the other three structures are slow
@pytest.mark.parametrize("spec,kind", [
    (None, "all"), pytest.param("specs/two_outputs.toml", "all", marks=pytest.mark.slow),
    pytest.param("specs/pi_general.toml", "all", marks=pytest.mark.slow),
    ("specs/prod_3in.toml", "consequents"),
    pytest.param("specs/sparse_3in.toml", "all", marks=pytest.mark.slow)])
def test_loaded_controller_mse_within_the_ideal_quantiser(spec, kind):
    """Controllers B of A's structure (tb.tunable.variant: new consequents and weights, with
    ``all`` moved breakpoints) in the formats of A's retunable core: golden MSE against
    float64 at most 1.05 x the ideal quantiser's on the core's output grid, every output.
    Where B drives an output past the core's port range both saturate (ratio 1)."""
    from golden.general.convert import load_controller
    from golden.general.mse import RATIO_LIMIT, mse_system
    from golden.general.tunable import core_plan
    from hdl_gen.generate import build
    from tb.tunable import variant

    path = None if spec is None else str(REPO_ROOT / spec)
    nt = dict(n=8, t=4) if spec is None else {}
    meta = build("tsfimm", arch="pipeline", spec=path, tunable=kind, **nt).meta
    a = load_controller(path, **nt).system
    for seed in (11, 12):
        b = variant(a, seed, mfs=kind == "all")
        r = mse_system(b, plan=core_plan(meta, b), divider="fixed")
        ratios = [o["ratio"] for o in r["outputs"]]
        assert max(ratios) <= RATIO_LIMIT and min(ratios) > 0.5, (spec, seed, ratios)


def test_cli_mse_for_a_core(tmp_path):
    """``python -m golden mse --spec B --for DESIGN.json``: B's MSE in the core's formats."""
    import json

    from hdl_gen.generate import build

    path = tmp_path / "core.json"
    path.write_text(json.dumps(build("tsfimm", arch="pipeline", n=8, t=4,
                                     tunable="consequents").meta))
    res = subprocess.run([sys.executable, "-m", "golden", "mse", "--for", str(path), "--json"],
                         capture_output=True, text=True, cwd=REPO_ROOT)
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["n"] == 8 and out["pass"] and out["outputs"][0]["ratio"] <= 1.05


# -- --tunable all with smooth MFs: the tables' samples are fields ---------------------------

def _smooth(name):
    from tb.tunable import smooth_system

    if name == "imp_smooth3":
        return _system("tests/data/imp_smooth3.fis", 8, 4)[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        return smooth_system(active=name == "smooth_2in_active")


SMOOTH = ["smooth_2in", "smooth_2in_active", "imp_smooth3"]


@pytest.mark.parametrize("name", SMOOTH)
def test_all_smooth_untouched_plan_equals_none(name):
    """--tunable all with smooth MFs: the generating spec's samples as the fields' power-up
    values give the none machine's outputs bit for bit; every used table has its 2^b + 1
    sample fields (unsigned M + 1 bits) after the piecewise MFs' fields of the MFs before it;
    a B with moved smooth MFs keeps the structure and changes the samples."""
    from hdl_gen.tunable import consequent_fields
    from tb.tunable import variant

    system = _smooth(name)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        fm = tunable_formats(system, "all")
        plan = tunable_plan(system, fm)
        base = make_general_plan(system)
    assert plan.m == base.m == system.n + 4 == fm.m
    x = _raw(system, 20000)
    np.testing.assert_array_equal(evaluate(plan, x)["vd"], evaluate(base, x)["vd"])
    names = field_names(plan)
    used = sorted({(i, j) for r in plan.rules for i, j, _ in r.antecedents})
    want = []
    for i, j in used:
        mf = plan.inputs[i].mfs[j]
        if mf.table is not None:
            want += [f"i{i}_m{j}_s{q}" for q in range(mf.table.size)]
        else:
            want += [f"i{i}_m{j}_p{q}" for q in range(len(mf.points))]
            want += [f"i{i}_m{j}_k_{sp.direction}" for sp in mf.sides if sp.lo != sp.hi]
    assert [f[0] for f in names[:len(want)]] == want
    assert all(f[1] in "wac" for f in names[len(want):])
    fields = {f.name: f for f in consequent_fields(plan)}
    for i, j in used:
        tp = plan.inputs[i].mfs[j].table
        if tp is None:
            continue
        got = [fields[f"i{i}_m{j}_s{q}"] for q in range(tp.size)]
        assert [f.init for f in got] == list(tp.samples)
        assert {(f.width, f.signed) for f in got} == {(fm.m + 1, False)}
    assert structure(plan)["inputs"][used[0][0]]["mfs"][used[0][1]][1][0] in ("table", "ramp",
                                                                               "step")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        b = variant(system, 4, mfs=True, ordered=name.endswith("active"))
        plan_b = tunable_plan(b, fm)
    assert structure_violation(structure(plan), plan_b) is None
    assert [mf.table.samples for ip in plan_b.inputs for mf in ip.mfs if mf.table] != \
        [mf.table.samples for ip in plan.inputs for mf in ip.mfs if mf.table]


def test_all_smooth_structure_keeps_kind_and_b():
    """A B whose smooth MF needs another table size b, or is of another kind, is another
    structure: one line naming the MF and b."""
    import dataclasses

    from golden.general.system import MF

    system = _smooth("smooth_2in")
    fm = tunable_formats(system, "all")
    core = structure(tunable_plan(system, fm))
    inp = system.inputs[0]
    for mf, words in ((MF("n", "gauss", (0.03, -0.5)), ("input 0, MF 0", "b = 6", "b = ")),
                      (MF("n", "gbell", (0.3, 2.0, -0.5)), ("input 0, MF 0", "gbell",
                                                             "gauss"))):
        b = dataclasses.replace(system, inputs=(dataclasses.replace(
            inp, mfs=(mf,) + inp.mfs[1:]),) + system.inputs[1:])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpecWarning)
            why = structure_violation(core, tunable_plan(b, fm))
        assert why and "\n" not in why and all(w in why for w in words), why
    assert "b = 6" in why or "gbell" in why


@pytest.mark.parametrize("name,stages,active", [
    ("smooth_2in", ("out",), False),
    ("smooth_2in", ("in", "mfm_1", "mfm_2", "mfm_3", "mfm", "om", "wm", "sum", "out"), False),
    ("smooth_2in_active", ("in", "mfm_1", "mfm", "om_1", "om", "out"), True),
])
def test_all_smooth_hardware_equals_golden(name, stages, active):
    """The --tunable all core of a system with smooth MFs in amaranth.sim, its slave idle:
    the none golden model; and the core whose power-up fields are a B's (other samples,
    the same structure and formats): B's golden model in the core's formats."""
    from hdl_gen.general import GeneralTSFIM
    from hdl_gen.general_active import ActiveGeneralTSFIM
    from tb.tunable import variant

    cls = ActiveGeneralTSFIM if active else GeneralTSFIM
    system = _smooth(name)
    fm = tunable_formats(system, "all")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = tunable_plan(system, fm)
        plan_b = tunable_plan(variant(system, 2, mfs=True, ordered=active), fm)
    x = _raw(system, 120, seed=7)
    top = cls(plan=plan, stages=stages)
    assert top.regbank.switch_interval == top.latency
    np.testing.assert_array_equal(_simulate(top, x), evaluate(make_general_plan(system),
                                                               x)["vd"])
    want_b = evaluate(plan_b, x)["vd"]
    assert (want_b != evaluate(plan, x)["vd"]).any()
    np.testing.assert_array_equal(_simulate(cls(plan=plan_b, stages=stages), x), want_b)


@pytest.mark.parametrize("rules", ["all", "active"])
def test_all_smooth_placed_untouched_equals_none_golden(rules):
    """Placed for 100 MHz on ECP5: the sample multiplexers, D = S_(i+1) − S_i and the
    levels of D·r are steps the placer sees (cuts inside the table MF's lane); the untouched
    core equals the none golden."""
    from hdl_gen.general import GeneralTSFIM
    from hdl_gen.general_active import ActiveGeneralTSFIM
    from hdl_gen.generate import _placement

    system = _smooth("smooth_2in_active")
    plan = tunable_plan(system, tunable_formats(system, "all"))
    placement = _placement(plan, None, rules, "ecp5", 100.0, "fixed")
    assert {"mfm_1", "mfm_2"} <= set(placement.stages)
    cls = ActiveGeneralTSFIM if rules == "active" else GeneralTSFIM
    top = cls(plan=plan, stages=placement.stages, target="ecp5", reset="control")
    x = _raw(system, 80, seed=4)
    np.testing.assert_array_equal(_simulate(top, x),
                                  evaluate(make_general_plan(system), x)["vd"])


# the slowest of the file (the smooth tables' fields through regmap and eval --for); the
# smooth cores' banks are checked by tb/tunable's smooth_2in_all in CI
@pytest.mark.slow
def test_all_smooth_regmap_and_eval_for_design(tmp_path):
    """generate --tunable all of a system with smooth MFs; regmap --for and golden eval --for
    with a B of moved smooth MFs: the image holds B's samples (table_plan at the core's M,
    the core's b); a B whose table needs another b is one line, exit 2."""
    import dataclasses

    from golden.general.spec_toml import to_toml
    from golden.general.system import MF
    from golden.general.tunable import core_plan
    from hdl_gen.tunable import image
    from tb.tunable import variant

    system_a = _smooth("smooth_2in")
    (tmp_path / "a.toml").write_text(to_toml(system_a))
    res = _generate(tmp_path, "--design", "tsfimm", "--spec", str(tmp_path / "a.toml"),
                    "--tunable", "all", "--name", "core")
    assert res.returncode == 0, res.stderr
    meta = json.loads((tmp_path / "core.json").read_text())
    fields = meta["tunable"]["fields"]
    assert fields[0]["name"] == "i0_m0_s0" and fields[0]["width"] == 13
    assert meta["tunable"]["structure"]["inputs"][0]["mfs"][0] == ["gauss", ["table", 6]]
    system_b = variant(system_a, 3, mfs=True)
    (tmp_path / "b.toml").write_text(to_toml(system_b))
    plan_b = core_plan(meta, system_b)
    img = _regmap_image(tmp_path)
    assert [(w["addr"], w["data"]) for w in img["writes"]] == image(meta, plan_b)
    regs = {r["field"]: r["addr"] for r in meta["regmap"]["registers"]}
    data = {w["addr"]: w["data"] for w in img["writes"]}
    tp = plan_b.inputs[0].mfs[0].table
    assert [data[regs[f"i0_m0_s{q}"]] for q in range(tp.size)] == list(tp.samples)
    from golden.general.smooth import table_plan

    assert tp.samples == table_plan(system_b.inputs[0].mfs[0], plan_b.inputs[0].scale, n=8,
                                    m=12).samples
    names = [inp.name for inp in system_a.inputs]
    header, lines = _eval_for(tmp_path, system_a, plan_b, 8)
    got = np.array([int(ln.split(",")[header.index("u_int")]) for ln in lines[1:]])
    xs = np.array([[int(ln.split(",")[header.index(f"{nm}_int")]) for nm in names]
                   for ln in lines[1:]])
    want = evaluate(plan_b, xs)["vd"][:, 0]
    np.testing.assert_array_equal(got, want)
    assert (want != evaluate(core_plan(meta, system_a), xs)["vd"][:, 0]).any()
    inp = system_a.inputs[0]
    narrow = dataclasses.replace(system_a, inputs=(dataclasses.replace(
        inp, mfs=(MF("n", "gauss", (0.03, -0.5)),) + inp.mfs[1:]),) + system_a.inputs[1:])
    (tmp_path / "c.toml").write_text(to_toml(narrow))
    for cmd in (["hdl_gen", "regmap"], ["golden", "eval", "--in", str(tmp_path / "in.csv"),
                                        "--out", "-"]):
        res = subprocess.run([sys.executable, "-m", *cmd, "--for", str(tmp_path / "core.json"),
                              "--spec", str(tmp_path / "c.toml")], capture_output=True,
                             text=True, cwd=REPO_ROOT)
        assert res.returncode == 2, (cmd, res.stderr)
        assert len(res.stderr.strip().splitlines()) == 1 and "b = 6" in res.stderr, res.stderr
