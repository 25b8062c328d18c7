"""Spec v2 (golden.general.spec_toml), v1 <-> v2 conversion (convert) and random general
systems (random_system)."""

from __future__ import annotations

import dataclasses

import json
import math
import subprocess
import sys
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

from golden.general.convert import load_controller
from golden.general.random_system import random_grid_system, random_system
from golden.general.scaling import output_scales
from golden.general.spec_toml import is_v2, load_system, loads_system, rule_scale, to_toml
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.spec import as_v1, load_spec, paper_controller, paper_v1

ROOT = Path(__file__).resolve().parent.parent
SPECS = ROOT / "specs"
EXAMPLES = ("approx_1in", "sparse_3in", "two_outputs", "prod_tnorm", "paper_v2")

BASE = """\
version = 2
name = "tipper"
n = 10
t = 4
tnorm = "min"
defuzz = "wtaver"

[[inputs]]
name = "service"
range = [0.0, 10.0]

[[inputs.mfs]]
name = "poor"
kind = "trap"
points = [0.0, 0.0, 2.0, 4.0]

[[inputs.mfs]]
name = "good"
kind = "tri"
points = [2.0, 5.0, 8.0]

[[inputs.mfs]]
name = "excellent"
kind = "lt"
points = [6.0, 8.0]

[[inputs]]
name = "food"
range = [-3.0, 5.0]

[[inputs.mfs]]
name = "bad"
kind = "rt"
points = [-1.0, 1.0]

[[inputs]]
name = "bill"
range = [100.0, 120.0]

[[outputs]]
name = "tip"
range = [0.0, 30.0]

[[outputs]]
name = "smile"
range = [-1.5, 2.0]

[[rules]]
if = ["poor", "bad", "*"]
then = { tip = 5.0 }

[[rules]]
if = ["good", "*", "*"]
connective = "or"
weight = 0.5
then = { tip = [1.0, 0.5, 0.125, -10.0], smile = 1.0 }

[[rules]]
if = ["not excellent", "bad", "*"]
then = { smile = -1.0 }

[fuzzypi]
kp = 2000.0
ki = 0.1
ymax = 180.0
vmin = -0.2
vmax = 0.2
"""


def test_base_loads_as_written():
    s = loads_system(BASE)
    assert (s.n, s.t, s.tnorm, s.defuzz, s.name) == (10, 4, "min", "wtaver", "tipper")
    assert [i.name for i in s.inputs] == ["service", "food", "bill"]
    assert s.inputs[0].mfs[0] == MF("poor", "trap", (0.0, 0.0, 2.0, 4.0))
    assert s.inputs[2].mfs == ()
    assert (s.outputs[1].lo, s.outputs[1].hi) == (-1.5, 2.0)
    r0, r1, r2 = s.rules
    assert r0.antecedents == (0, 0, None) and r0.negated == (False, False, False)
    assert r0.consequents == ((0.0, 0.0, 0.0, 5.0), None)
    assert r1.connective == "or" and r1.weight == 0.5
    assert r1.consequents == ((1.0, 0.5, 0.125, -10.0), (0.0, 0.0, 0.0, 1.0))
    assert r2.antecedents == (2, 0, None) and r2.negated == (True, False, False)
    assert r2.consequents == (None, (0.0, 0.0, 0.0, -1.0))
    assert s.fuzzypi == {"kp": 2000.0, "ki": 0.1, "ymax": 180.0, "vmin": -0.2, "vmax": 0.2}
    assert s.rules_of(0) == (0, 1) and s.rules_of(1) == (1, 2)


def test_round_trip_and_deterministic():
    s = loads_system(BASE)
    text = to_toml(s)
    back = loads_system(text)
    assert back == s and back.fuzzypi == s.fuzzypi
    assert to_toml(back) == text
    assert "version = 2\n" in text and "/" not in text      # no paths in the text


def test_defaults_and_overrides(tmp_path):
    text = BASE.replace('tnorm = "min"\n', "").replace('defuzz = "wtaver"\n', "")
    text = text.replace('name = "tipper"\n', "")
    s = loads_system(text)
    assert (s.tnorm, s.defuzz, s.name) == ("min", "wtaver", "")
    assert all(r.weight == 1.0 for r in s.rules[::2])
    path = tmp_path / "s.toml"
    path.write_text(BASE.replace("n = 10\n", "").replace("t = 4\n", ""))
    assert load_system(path, n=12, t=6).n == 12
    assert load_system(path, n=12, t=6).t == 6
    assert is_v2(path)
    assert not is_v2(SPECS / "paper.toml")


def test_input_names_are_csv_columns():
    s = loads_system(BASE.replace('name = "service"', 'name = "service quality"'))
    assert s.inputs[0].name == "service quality"
    assert loads_system(to_toml(s)) == s


def test_center_scale_override():
    text = BASE.replace('range = [-3.0, 5.0]\n', 'range = [-3.0, 5.0]\ncenter = 0.0\nscale = 8.0\n')
    s = loads_system(text)
    assert (s.inputs[1].center, s.inputs[1].scale) == (0.0, 8.0)
    assert loads_system(to_toml(s)) == s


# Each case: (text replaced, replacement, fragments the one-line message must hold).
ERRORS = [
    ("version = 2", "version = 3", ["version: must be 2"]),
    ("version = 2", 'version = "2"', ["version: must be 2"]),
    ("n = 10", "n = 3", ["n: must be in [4, 20], not 3"]),
    ("n = 10", "n = 21", ["n: must be in [4, 20], not 21"]),
    ("n = 10", 'n = "10"', ["n: must be an integer in [4, 20]", "without quotes"]),
    ("t = 4", "t = 13", ["t: must be in [2, 12], not 13"]),
    ("t = 4", "t = 1.5", ["t: must be an integer in [2, 12]"]),
    ("n = 10\n", "", ["n: missing", "--n"]),
    ('tnorm = "min"', 'tnorm = "max"', ["tnorm: must be one of min, prod, not the string 'max'"]),
    ('defuzz = "wtaver"', 'defuzz = "centroid"', ["defuzz: must be one of wtaver, wtsum"]),
    ('name = "tipper"', "name = 3", ["name: must be a string"]),
    ('name = "tipper"', 'nmae = "tipper"', ["unknown key 'nmae'", "allowed: version, name"]),
    ('name = "service"', 'name = "serv,ice"', ["inputs[0].name: must be a non-empty name "
                                               "without leading or trailing blanks, commas"]),
    ('name = "service"', 'name = " service"', ["inputs[0].name: must be a non-empty name"]),
    ('name = "tip"', 'name = "2tip"', ["outputs[0].name: must be a name of letters, digits "
                                       "and _", "vd_<name>"]),
    ('name = "tip"', 'name = "tip amount"', ["outputs[0].name: must be a name of letters"]),
    ('name = "service"\nrange = [0.0, 10.0]', 'name = "service"',
     ["inputs[0]: input 'service' needs range = [lo, hi]"]),
    ("range = [0.0, 10.0]", "range = [10.0, 0.0]", ["inputs[0].range: must have lo < hi"]),
    ("range = [0.0, 10.0]", "range = [0.0]", ["inputs[0].range: must be [lo, hi]"]),
    ("range = [0.0, 10.0]", 'range = [0.0, "10"]', ["inputs[0].range[1]: must be a number"]),
    ("range = [0.0, 10.0]", "range = [0.0, inf]", ["inputs[0].range[1]: must be a finite number"]),
    ("range = [0.0, 10.0]", "range = [0.0, 10.0]\nscale = 3.0",
     ["inputs[0].scale: must be a positive power of two"]),
    ("range = [0.0, 10.0]", "range = [0.0, 10.0]\nscale = 4.0",
     ["inputs[0]: center 8.0 and scale 4.0 cover [4.0, 12.0], which must contain the range"]),
    ("range = [0.0, 10.0]", "range = [0.0, 10.0]\nunits = \"m\"",
     ["inputs[0]: unknown key 'units'; allowed: name, range, center, scale, mfs"]),
    ('kind = "trap"', 'kind = "bell"', ["inputs[0].mfs[0].kind: must be one of rt, lt, tri, trap"]),
    ('kind = "trap"', 'kind = "tri"', ["inputs[0].mfs[0].points: kind 'tri' takes 3 numbers "
                                       "[a, m, b], not 4"]),
    ('kind = "trap"', 'kind = "gauss"', ["inputs[0].mfs[0].points: kind 'gauss' takes params = "
                                         "[sigma, c], not points"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "params = [0.0, 0.0, 2.0, 4.0]",
     ["inputs[0].mfs[0].params: kind 'trap' takes points = [a, b, c, d], not params"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "",
     ["inputs[0].mfs[0]: kind 'trap' needs points = [a, b, c, d]"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "points = [0.0, 3.0, 2.0, 4.0]",
     ["inputs[0].mfs[0].points: must be non-decreasing"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "points = [1.0, 1.0, 1.0, 1.0]",
     ["inputs[0].mfs[0].points: the feet of a trap must differ"]),
    ("points = [6.0, 8.0]", "points = [6.0, 6.0]",
     ["inputs[0].mfs[2].points: a shoulder (lt) needs two different points"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "points = [0.0, 0.0, 2.0, 4.1]",
     ["inputs[0].mfs[0].points[3]: breakpoint 4.1", "not a multiple of 2^-4 (T = 4)",
      "center 8.0, scale 8.0"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "points = [0.0, 0.0, 2.0, 4.25]",
     ["inputs[0].mfs[0].points[3]: breakpoint 4.25", "it needs T = 5"]),
    ("points = [0.0, 0.0, 2.0, 4.0]", "points = [0.0, 0.0, 2.0, 200.0]",
     ["inputs[0].mfs[0].points[3]: breakpoint 200.0 is outside", "[s9.4]"]),
    ('name = "good"', 'name = "poor"', ["inputs[0].mfs[1].name: input 'service' already has an "
                                        "MF 'poor' (mfs[0])"]),
    ('name = "good"', 'name = "not good"', ["inputs[0].mfs[1].name: must be a non-empty name"]),
    ('name = "good"', 'name = "*"', ["inputs[0].mfs[1].name: must be a non-empty name"]),
    ('name = "good"', 'nmae = "good"', ["inputs[0].mfs[1]: unknown key 'nmae'"]),
    ('name = "tip"', 'name = "service"', ["outputs[0].name: the name 'service' is already used "
                                          "(inputs[0].name)"]),
    ('name = "tip"', 'name = "service_int"', ["outputs[0].name: 'service_int' would clash"]),
    ("range = [0.0, 30.0]", "range = [30.0, 30.0]", ["outputs[0].range: must have lo < hi"]),
    ('if = ["poor", "bad", "*"]', 'if = ["great", "bad", "*"]',
     ["rules[0].if[0]: input 'service' has no MF 'great'; it has poor, good, excellent"]),
    ('if = ["poor", "bad", "*"]', 'if = ["poor", "bad", "low"]',
     ["rules[0].if[2]: input 'bill' has no MF 'low'; it has none (only '*' is allowed)"]),
    ('if = ["poor", "bad", "*"]', 'if = ["poor", "bad"]',
     ["rules[0].if: needs one entry per input (3: service, food, bill), not 2"]),
    ('if = ["poor", "bad", "*"]', 'if = ["poor", 1, "*"]', ["rules[0].if[1]: must be a string"]),
    ('if = ["poor", "bad", "*"]', 'if = "poor"', ["rules[0].if: must be an array"]),
    ('if = ["poor", "bad", "*"]\n', "", ["rules[0]: needs if = [...]"]),
    ('connective = "or"', 'connective = "xor"', ["rules[1].connective: must be one of and, or"]),
    ("weight = 0.5", "weight = 0.0", ["rules[1].weight: must be in (0, 1], not 0.0"]),
    ("weight = 0.5", "weight = 1.5", ["rules[1].weight: must be in (0, 1], not 1.5"]),
    ("weight = 0.5", 'weight = "0.5"', ["rules[1].weight: must be a number", "without quotes"]),
    ("then = { tip = 5.0 }", "then = { tips = 5.0 }",
     ["rules[0].then.tips: there is no output 'tips'; the outputs are tip, smile"]),
    ("then = { tip = 5.0 }", "then = { tip = [1.0, 5.0] }",
     ["rules[0].then.tip: a linear consequent has k + 1 = 4 numbers"]),
    ("then = { tip = 5.0 }", 'then = { tip = "5" }', ["rules[0].then.tip: must be a number"]),
    ("then = { tip = 5.0 }", "then = { tip = [1.0, 5.0, nan, 0.0] }",
     ["rules[0].then.tip[2]: must be a finite number"]),
    ("then = { tip = 5.0 }", "then = {}", ["rules[0].then: must drive at least one output"]),
    ("then = { tip = 5.0 }", "then = 5.0", ["rules[0].then: must be a table"]),
    ("then = { tip = 5.0 }\n", "", ["rules[0]: needs then"]),
    ("then = { tip = 5.0 }", "then = { tip = 5.0 }\nelse = 1", ["rules[0]: unknown key 'else'"]),
    ("kp = 2000.0", "kp = -1.0", ["fuzzypi.kp: must be in [0, 65536), not -1.0"]),
    ("vmin = -0.2", "vmin = 0.5", ["fuzzypi.vmin: must be in (-1024, 0], not 0.5"]),
    ("vmin = -0.2\nvmax = 0.2", "vmin = 0.0\nvmax = 0.0", ["fuzzypi: vmin must be below vmax"]),
    ("ymax = 180.0\n", "", ["fuzzypi: needs all of kp, ki, ymax, vmin, vmax; missing ymax"]),
    ("ymax = 180.0", "ymax = 180.0\nkd = 1.0", ["fuzzypi: unknown key 'kd'"]),
]


@pytest.mark.parametrize("old, new, fragments", ERRORS)
def test_error_names_the_field(old, new, fragments):
    assert old in BASE, old
    with pytest.raises(ValueError) as info:
        loads_system(BASE.replace(old, new, 1), source="tip.toml")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("tip.toml: "), msg
    for f in fragments:
        assert f in msg, (f, msg)


def test_error_output_not_driven():
    text = BASE.replace(", smile = 1.0 }", " }").replace("then = { smile = -1.0 }",
                                                        "then = { tip = 1.0 }")
    with pytest.raises(ValueError, match=r"outputs\[1\]: no rule drives output 'smile'"):
        loads_system(text)


@pytest.mark.parametrize("table, fragment", [
    ("inputs", "inputs: missing"), ("outputs", "outputs: missing"), ("rules", "rules: missing")])
def test_error_missing_tables(table, fragment):
    lines = BASE.split("\n\n")
    kept = [b for b in lines if not b.startswith(f"[[{table}")]
    with pytest.raises(ValueError, match=fragment):
        loads_system("\n\n".join(kept))


def test_error_counts_and_files(tmp_path):
    with pytest.raises(ValueError, match=r"inputs: a system has 1\.\.8 inputs, not 9"):
        many = BASE.split("[[outputs]]")[0] + "".join(
            f'[[inputs]]\nname = "e{j}"\nrange = [0.0, 1.0]\n\n' for j in range(6))
        loads_system(many + "[[outputs]]" + BASE.split("[[outputs]]", 1)[1])
    with pytest.raises(ValueError, match="version: missing"):
        loads_system(BASE.replace("version = 2\n", ""))
    with pytest.raises(ValueError, match="inputs: must be an array of tables"):
        loads_system(BASE.split("[[inputs]]")[0] + "inputs = 3\n")
    with pytest.raises(ValueError, match="does not exist"):
        load_system(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("version = = 2\n")
    with pytest.raises(ValueError, match="is not valid TOML"):
        load_system(bad)
    with pytest.raises(ValueError, match="is not valid TOML"):
        is_v2(bad)
    good = tmp_path / "good.toml"
    good.write_text(BASE.replace('name = "good"', 'name = "great"'))
    with pytest.raises(ValueError, match=r"^.*good\.toml: rules\[1\]\.if\[0\]: input 'service' "
                                         r"has no MF 'good'; it has poor, great, excellent$"):
        load_system(good)


def test_rule_scale_hand_values():
    # docs/numerics.md §1, worked by hand
    assert rule_scale(-1.0, 1.0) == (0, 1)
    assert rule_scale(0.0, 10.0) == (8, 8)          # s = 8, c in [2, 8], multiple of 8
    assert rule_scale(-3.0, 5.0) == (1, 4)          # s = 4, c in [1, 1]
    assert rule_scale(100.0, 120.0) == (112, 16)    # s = 16, c in [104, 116]
    assert rule_scale(-30.0, 30.0) == (0, 32)
    assert rule_scale(15.0, 35.0) == (24, 16)       # no multiple of 16 in [19, 31]; 8: 24
    assert rule_scale(0.0, 1.0) == (Fraction(1, 2), Fraction(1, 2))
    assert rule_scale(0.0, 3.0) == (2, 2)           # s = 2, c in [1, 2]: 2 (coarsest)
    assert rule_scale(-0.5, 0.5) == (0, Fraction(1, 2))


@pytest.mark.parametrize("name", EXAMPLES)
def test_examples_load_and_round_trip(name):
    s = load_system(SPECS / f"{name}.toml")
    assert is_v2(SPECS / f"{name}.toml")
    assert loads_system(to_toml(s)) == s
    loaded = load_controller(SPECS / f"{name}.toml")
    assert loaded.system == s and loaded.divider == "fixed" and loaded.v1 is None
    assert load_controller(SPECS / f"{name}.toml", n=16).system.n == 16
    for inp in s.inputs:                # physical ranges, not the v1 [-1, 1]
        if name != "paper_v2":
            assert (inp.lo, inp.hi) != (-1.0, 1.0)


def test_examples_cover_the_features():
    approx = load_system(SPECS / "approx_1in.toml")
    assert approx.k == 1
    sparse = load_system(SPECS / "sparse_3in.toml")
    assert sparse.k == 3
    assert len(sparse.rules) < math.prod(len(i.mfs) for i in sparse.inputs)
    assert any(None in r.antecedents for r in sparse.rules)
    assert len(load_system(SPECS / "two_outputs.toml").outputs) == 2
    prod = load_system(SPECS / "prod_tnorm.toml")
    assert prod.tnorm == "prod"
    assert any(r.connective == "or" for r in prod.rules)
    assert any(r.weight != 1.0 for r in prod.rules)


def test_paper_v2_is_the_paper():
    paper = load_spec(SPECS / "paper.toml")
    assert paper == paper_v1()
    v2 = load_system(SPECS / "paper_v2.toml")
    # the v1 form fixes its output's scale (1, centre 0: values beyond saturate, as in v1);
    # the v2 file leaves it to the scaling rule, which gives the same scale here
    v1_form = paper.system
    assert v1_form.outputs[0].scale == 1.0 and v1_form.outputs[0].center == 0.0
    free = dataclasses.replace(v1_form, outputs=(dataclasses.replace(v1_form.outputs[0],
                                                                     center=None, scale=None),))
    assert v2 == free
    assert output_scales(v2) == output_scales(v1_form)
    assert as_v1(v2) == paper
    assert as_v1(paper.system) == paper
    # the generated file is what to_toml writes of the v1 form today
    body = (SPECS / "paper_v2.toml").read_text()
    assert body.endswith(to_toml(free))
    assert v2.fuzzypi == {"kp": 2000.0, "ki": 0.1, "ymax": 180.0, "vmin": -0.2, "vmax": 0.2}
    r = v2.rules[1 * 7 + 3]          # MN x ZZ: C = (-0.5 + 0) / 2
    assert r.antecedents == (1, 3) and r.consequents == ((0.0625, 0.0625, -0.25),)


def test_load_controller_reads_a_v1_file_into_its_system():
    for name in ("paper", "example_5x3"):
        got = load_controller(SPECS / f"{name}.toml")
        v1 = load_spec(SPECS / f"{name}.toml")
        assert got.system == v1.system and got.divider == "binary32"
    assert load_controller(SPECS / "paper.toml", n=12).system.n == 12


@pytest.mark.parametrize("seed", range(10))
def test_as_v1_random(seed):
    system = random_grid_system(seed)
    spec = as_v1(system)
    assert spec is not None and spec.system == system
    assert as_v1(spec.system) == spec


def _paper_system():
    return paper_v1().system


@pytest.mark.parametrize("change", [
    lambda s: s.__class__(**{**_fields(s), "tnorm": "prod"}),
    lambda s: s.__class__(**{**_fields(s), "defuzz": "wtsum"}),
    lambda s: s.__class__(**{**_fields(s), "rules": s.rules[:-1]}),
    lambda s: s.__class__(**{**_fields(s), "rules": s.rules[1:] + s.rules[:1]}),
    lambda s: s.__class__(**{**_fields(s), "rules": (Rule((0, None), ((0.0, 0.0, 0.0),)),)
                             + s.rules[1:]}),
    lambda s: s.__class__(**{**_fields(s), "rules": (Rule((0, 0), ((0.0, 0.0, 0.0),),
                                                          negated=(True, False)),)
                             + s.rules[1:]}),
    lambda s: s.__class__(**{**_fields(s), "rules": (Rule((0, 0), ((0.0, 0.0, 0.0),),
                                                          connective="or"),) + s.rules[1:]}),
    lambda s: s.__class__(**{**_fields(s), "rules": (Rule((0, 0), ((0.0, 0.0, 0.0),),
                                                          weight=0.5),) + s.rules[1:]}),
    lambda s: s.__class__(**{**_fields(s), "outputs": (Output("vd", -2.0, 2.0),)}),
    lambda s: s.__class__(**{**_fields(s), "inputs": (Input("x0", -1.0, 2.0, s.inputs[0].mfs),
                                                      s.inputs[1])}),
    lambda s: s.__class__(**{**_fields(s), "inputs": (Input("x0", -1.0, 1.0, s.inputs[0].mfs,
                                                            scale=2.0), s.inputs[1])}),
    lambda s: s.__class__(**{**_fields(s), "inputs": (
        Input("x0", -1.0, 1.0, (MF("a", "trap", (-1.0, -0.5, 0.0, 0.5)),)
              + s.inputs[0].mfs[1:]), s.inputs[1])}),
    lambda s: s.__class__(**{**_fields(s), "inputs": (
        Input("x0", -1.0, 1.0, (MF("a", "tri", (-1.0, -1.0, 0.0)),)
              + s.inputs[0].mfs[1:]), s.inputs[1])}),
    lambda s: s.__class__(**{**_fields(s), "rules": (Rule((0, 0), ((1.0, 0.0, 0.0),)),)
                             + s.rules[1:]}),
])
def test_as_v1_refuses_what_v1_cannot_say(change):
    assert as_v1(change(_paper_system())) is None


def test_as_v1_refuses_shapes():
    one = FuzzySystem(n=8, t=4, inputs=(Input("x", -1.0, 1.0, (MF("a", "rt", (0.0, 0.5)),
                                                               MF("b", "lt", (0.0, 0.5)))),),
                      outputs=(Output("vd", -1.0, 1.0),),
                      rules=(Rule((0,), ((0.0, 0.0),)), Rule((1,), ((0.0, 0.5),))))
    assert as_v1(one) is None
    s = _paper_system()
    two_out = FuzzySystem(n=s.n, t=s.t, inputs=s.inputs,
                          outputs=(Output("vd", -1.0, 1.0), Output("w", -1.0, 1.0)),
                          rules=tuple(Rule(r.antecedents, r.consequents * 2) for r in s.rules))
    assert as_v1(two_out) is None


def _fields(s):
    return {"n": s.n, "t": s.t, "inputs": s.inputs, "outputs": s.outputs, "rules": s.rules,
            "tnorm": s.tnorm, "defuzz": s.defuzz, "name": s.name, "fuzzypi": s.fuzzypi}


def test_v1_unnamed_mfs():
    p = paper_v1()
    unnamed = p.replace(mfs0=tuple(m._replace(name="") for m in p.mfs0))
    s = unnamed.system
    assert [m.name for m in s.inputs[0].mfs] == [f"MF{j}" for j in range(7)]
    assert [m.name for m in s.inputs[1].mfs] == ["LN", "MN", "SN", "ZZ", "SP", "MP", "LP"]
    assert loads_system(to_toml(s)) == s
    back = as_v1(s)
    assert back is not None and back.a == p.a and back.mfs1 == p.mfs1


def test_v1_missing_pi(tmp_path):
    text = (SPECS / "paper.toml").read_text()
    for key in ("kp", "ki", "ymax", "vmin", "vmax"):
        text = "\n".join(line for line in text.split("\n") if not line.startswith(f"{key} ="))
    path = tmp_path / "nopi.toml"
    path.write_text(text)
    spec = load_spec(path)
    s = spec.system
    assert s.fuzzypi is None and "[fuzzypi]" not in to_toml(s)
    back = as_v1(s)
    assert back == spec and set(back.missing_pi) == {"kp", "ki", "ymax", "vmin", "vmax"}


def _on_grid(mf, inp, t):
    """Independent check of docs/numerics.md §2 with the hand-derived rule of §1."""
    c, s = rule_scale(inp.lo, inp.hi)
    for p in mf.params:
        raw = (Fraction(p) - c) / s * (1 << t)
        if raw.denominator != 1 or not abs(raw) < (1 << (2 * t)):
            return False
    return True


def test_random_system_deterministic():
    for seed in range(20):
        a, b = random_system(seed), random_system(seed)
        assert a == b and to_toml(a) == to_toml(b)
    assert len({to_toml(random_system(seed)) for seed in range(20)}) == 20


def test_random_system_valid_over_many_seeds():
    seen = {"k": set(), "kinds": set(), "tnorm": set(), "defuzz": set(), "outputs": set()}
    from golden.general.plan import make_general_plan

    flags = dict.fromkeys(("dontcare", "negation", "or", "dyadic_w", "other_w", "no_mfs",
                           "vertical", "linear", "constant", "undriven", "asym", "sparse",
                           "grid", "override"), False)
    for seed in range(300):
        s = random_system(seed)
        assert 1 <= s.k <= 4 and 1 <= len(s.outputs) <= 3
        back = loads_system(to_toml(s), source=f"seed {seed}")      # the loader's checks
        assert back == s
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # rounding of non-dyadic weights/coefficients
            make_general_plan(s)                # the plan takes it (no error)
        seen["k"].add(s.k)
        seen["tnorm"].add(s.tnorm)
        seen["defuzz"].add(s.defuzz)
        seen["outputs"].add(len(s.outputs))
        for inp in s.inputs:
            flags["no_mfs"] |= not inp.mfs
            flags["override"] |= inp.scale is not None
            flags["asym"] |= inp.lo != -inp.hi
            for mf in inp.mfs:
                assert _on_grid(mf, inp, s.t), (seed, inp.name, mf)
                seen["kinds"].add(mf.kind)
                flags["vertical"] |= any(a == b for a, b in zip(mf.params, mf.params[1:]))
        for o in range(len(s.outputs)):
            assert s.rules_of(o), (seed, o)
        full = math.prod(len(i.mfs) for i in s.inputs if i.mfs)
        for r in s.rules:
            assert any(c is not None for c in r.consequents)
            for i, a in enumerate(r.antecedents):
                if not s.inputs[i].mfs:
                    assert a is None
            flags["dontcare"] |= any(a is None and s.inputs[i].mfs
                                     for i, a in enumerate(r.antecedents))
            flags["negation"] |= any(r.negated)
            flags["or"] |= r.connective == "or"
            w = Fraction(r.weight)
            flags["dyadic_w"] |= r.weight < 1 and w.denominator <= 16
            flags["other_w"] |= w.denominator > 1 << 20
            for c in r.consequents:
                if c is None:
                    flags["undriven"] = True
                elif any(c[:-1]):
                    flags["linear"] = True
                else:
                    flags["constant"] = True
        flags["grid"] |= len(s.rules) == full and all(
            all(a is not None for i, a in enumerate(r.antecedents) if s.inputs[i].mfs)
            for r in s.rules) and full > 1
        flags["sparse"] |= len(s.rules) < full
    assert seen["k"] == {1, 2, 3, 4}
    assert seen["kinds"] == {"rt", "lt", "tri", "trap"}
    assert seen["tnorm"] == {"min", "prod"} and seen["defuzz"] == {"wtaver", "wtsum"}
    assert seen["outputs"] == {1, 2, 3}
    assert all(flags.values()), [k for k, v in flags.items() if not v]


def test_random_system_options():
    for seed in range(30):
        s = random_system(seed, k=3, outputs=2, n=10, t=5, sparse=True, tnorm="prod",
                          defuzz="wtsum")
        assert (s.k, len(s.outputs), s.n, s.t, s.tnorm, s.defuzz) == (3, 2, 10, 5, "prod",
                                                                      "wtsum")
        g = random_system(seed, k=2, sparse=False)
        full = math.prod(len(i.mfs) for i in g.inputs if i.mfs)
        assert len(g.rules) == full
        assert all(r.connective == "and" and r.weight == 1.0 and not any(r.negated)
                   for r in g.rules)
    for bad in ({"k": 9}, {"k": 0}, {"n": 3}, {"t": 13}, {"outputs": 0}):
        with pytest.raises(ValueError):
            random_system(0, **bad)


# -- the general model of the v1 controller, eval and mse of v2 specs -----------------------

def test_paper_v2_model_is_the_ideal_quantiser():
    """The general model of specs/paper_v2.toml (fixed divider) equals the ideal quantiser of
    the paper's controller (golden.general.reference: the exact TS-FIM at the quantised inputs rounded
    once) on every input pair at N = 8: the conversion means the same, and the paper's
    constants are exact."""
    from golden.general.model import evaluate
    from golden.general.plan import make_general_plan
    from golden.general.reference import ideal_quantiser

    n = 8
    r = np.arange(-(1 << n), 1 << n)
    a, b = (m.ravel() for m in np.meshgrid(r, r, indexing="ij"))
    v2 = evaluate(make_general_plan(load_system(SPECS / "paper_v2.toml")),
                  np.column_stack([a, b]))["vd"][:, 0]
    ideal = ideal_quantiser(paper_v1(n=n, t=4).system, np.column_stack([a, b]))
    assert np.array_equal(ideal[:, 0], v2)


def _golden(*args, stdin=None):
    return subprocess.run([sys.executable, "-m", "golden", *args], capture_output=True,
                          text=True, timeout=120, input=stdin, cwd=ROOT)


def test_eval_v2_columns_and_values(tmp_path):
    src = tmp_path / "in.csv"
    src.write_text("temp,level,rate,note\n100,0,0,a\n120,10,4.999,b\n99,12,-4,c\n")
    out = tmp_path / "out.csv"
    res = _golden("eval", "--spec", "specs/sparse_3in.toml", "--in", str(src), "--out", str(out))
    assert res.returncode == 0, res.stderr
    assert "column 'note' ignored (only level, rate and temp are read)" in res.stderr
    assert "3 of 9 inputs" in res.stderr and "clamped" in res.stderr
    lines = out.read_text().splitlines()
    assert lines[0] == "level_int,rate_int,temp_int,valve_int,valve"
    # by hand (docs/numerics.md §1): level = 8 + 8 u, rate = 1 + 4 u, temp = 112 + 16 u,
    # valve = 64 + 64 u at N = 12. Row 1: only "low" (and "cold") fire: 90. Row 2: high, hot:
    # (5 + 20) / 2. Row 3 (clamped to 10, -3, 100): high alone: 5.
    assert lines[1] == "-4096,-1024,-3072,1664,90.0"
    assert lines[2] == "1024,4095,2048,-3296,12.5"      # rate (4.999 - 1)/4·4096 -> 4095
    assert lines[3] == "1024,-4096,-3072,-3776,5.0"


def test_eval_v2_two_outputs_and_stdin():
    res = _golden("eval", "--spec", "specs/two_outputs.toml", "--in", "-", "--out", "-",
                  stdin="angle,speed\n0,20\n-30,100\n")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert lines[0] == "angle_int,speed_int,torque_int,torque,brake_int,brake"
    # angle 0, speed 20: centre and slow alone; torque 0.1·0 = 0, brake not driven by that
    # rule and no other fires: the middle of [0, 1]
    row = lines[1].split(",")
    assert row[:2] == ["0", "-2816"]                    # speed = 64 + 64 u: (20 - 64)/64·4096
    # brake declared [0, 1] (it fits as an input's range), its consequents in [0, 0.5]: by
    # docs/numerics.md §1 c = 0.5, s = 0.5, so the middle 0.5 is raw 0
    assert row[2:] == ["0", "0.0", "0", "0.5"]


def test_eval_v2_paper_is_v1_eval_fixed(tmp_path):
    rng = np.random.default_rng(5)
    rows = "\n".join(f"{a!r},{b!r}" for a, b in rng.uniform(-1.1, 1.1, size=(300, 2)))
    src = tmp_path / "pts.csv"
    src.write_text("x0,x1\n" + rows + "\n")
    v1 = _golden("eval", "--spec", "specs/paper.toml", "--divider", "fixed", "--in", str(src),
                 "--out", "-")
    v2 = _golden("eval", "--spec", "specs/paper_v2.toml", "--in", str(src), "--out", "-")
    assert v1.returncode == 0 and v2.returncode == 0, (v1.stderr, v2.stderr)
    assert v1.stdout.splitlines()[0] == "x0_int,x1_int,vd_int,vd"
    assert v2.stdout == v1.stdout


def test_mse_v2_per_output():
    res = _golden("mse", "--spec", "specs/two_outputs.toml", "--json")
    assert res.returncode == 0, res.stderr
    data = json.loads(res.stdout)
    assert [o["output"] for o in data["outputs"]] == ["torque", "brake"]
    assert data["samples"] == 10000 and data["per_input"] == 100 and data["k"] == 2
    for o in data["outputs"]:
        assert o["ratio"] == pytest.approx(o["mse"] / o["ideal_mse"])
        assert o["pass"] and o["max_lsb"] <= 1.0 and o["rms_lsb"] <= o["max_lsb"]
    text = _golden("mse", "--spec", "specs/two_outputs.toml")
    assert text.returncode == 0
    lines = text.stdout.splitlines()
    assert len(lines) == 2
    assert lines[0].startswith("two_outputs: torque and brake N=12 T=5 output torque: golden MSE ")
    assert "ratio" in lines[1] and "(pass, limit ratio <= 1.05, max <= 1 LSB)" in lines[1]


def test_mse_v2_paper_equals_v1_fixed():
    from golden.general.mse import mse_system
    from golden.mse import mse_point

    v1 = mse_point(paper_controller(), divider="fixed")
    v2 = mse_system(load_system(SPECS / "paper_v2.toml"))["outputs"][0]
    assert v2["mse"] == pytest.approx(v1["mse"], rel=1e-12)
    assert v2["ideal_mse"] == pytest.approx(v1["ideal_mse"], rel=1e-12)
    assert v2["max_lsb_from_ideal"] == v1["max_lsb_from_ideal"]


def test_mse_v2_paper_binary32_equals_v1():
    """``golden mse --divider binary32`` of a v2 spec: the general model's binary32 quotient;
    for specs/paper_v2.toml at N = 16 the v1 machine's figures (which differ from the fixed
    divider's there)."""
    from golden.general.mse import mse_system
    from golden.mse import mse_point

    spec = paper_controller(n=16, t=10)
    v1 = mse_point(spec, divider="binary32")
    assert v1["mse"] != mse_point(spec, divider="fixed")["mse"]
    v2 = mse_system(load_system(SPECS / "paper_v2.toml", n=16, t=10),
                    divider="binary32")["outputs"][0]
    assert v2["mse"] == pytest.approx(v1["mse"], rel=1e-12)
    res = _golden("mse", "--spec", "specs/paper_v2.toml", "--divider", "binary32", "--json")
    assert res.returncode == 0, res.stderr
    fixed = _golden("mse", "--spec", "specs/paper_v2.toml", "--json")
    assert json.loads(res.stdout)["outputs"][0]["mse"] == \
        mse_system(load_system(SPECS / "paper_v2.toml"), divider="binary32")["outputs"][0]["mse"]
    assert fixed.returncode == 0


@pytest.mark.parametrize("args, message", [
    (("mse", "--spec", "specs/prod_tnorm.toml", "--rules", "active"), "--rules active"),
    (("mse", "--spec", "specs/prod_tnorm.toml", "--table"), "--table and --random are for v1"),
    (("mse", "--spec", "specs/prod_tnorm.toml", "--random", "3"), "--table and --random are"),
    (("mse", "--spec", "specs/prod_tnorm.toml", "--n", "30"), "n: must be in [4, 20], not 30 (--n)"),
    (("eval", "--spec", "specs/prod_tnorm.toml", "--in", "-", "--out", "-"),
     "input CSV must have a header with columns temp,humidity (the spec's inputs)"),
])
def test_cli_v2_errors(args, message):
    res = _golden(*args, stdin="x0,x1\n0,0\n")
    assert res.returncode == 2, (res.stdout, res.stderr)
    err = res.stderr.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert "Traceback" not in res.stderr


def test_cli_v2_binary32_wtsum_refused():
    """--divider binary32 of a wtsum system (weighted sums, no quotient): exit 2, one error
    line naming why (besides the importer's rounding warnings)."""
    res = _golden("mse", "--fis", "tests/data/imp_smooth3.fis", "--divider", "binary32")
    assert res.returncode == 2 and "Traceback" not in res.stderr
    err = [x for x in res.stderr.strip().splitlines() if "warning:" not in x]
    assert len(err) == 1 and "--divider binary32 applies to a wtaver system" in err[0], err
    assert "wtsum" in err[0]


def test_cli_v2_bad_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text(BASE.replace('"poor", "bad", "*"', '"poor", "worse", "*"'))
    res = _golden("eval", "--spec", str(bad), "--in", "-", "--out", "-", stdin="a\n")
    assert res.returncode == 2
    assert res.stderr.strip().endswith("rules[0].if[1]: input 'food' has no MF 'worse'; it has "
                                       "bad")


def _grid_text(body=None, *, header=None):
    """specs/paper_v2.toml with its [[rules]] replaced by the v1 tables of specs/paper.toml."""
    v2 = (SPECS / "paper_v2.toml").read_text()
    head = v2.split("[[rules]]")[0] if header is None else header
    tables = (SPECS / "paper.toml").read_text().split("[rules]")[1]
    return head + "[grid]\n" + (tables if body is None else body) + "\n"


def test_grid_short_form():
    s = loads_system(_grid_text())
    assert s == load_system(SPECS / "paper_v2.toml")
    assert as_v1(s) == paper_v1()
    both = loads_system(_grid_text() + '[[rules]]\nif = ["*", "*"]\nweight = 0.25\n'
                                       'then = { vd = 0.5 }\n')
    assert len(both.rules) == 50 and both.rules[:49] == s.rules
    assert both.rules[49].antecedents == (None, None) and both.rules[49].weight == 0.25


def _tables(keys="ABC", rows=7, cols=7, last=None):
    """TOML text of tables A, B, C of zeros (``last`` replaces the last row's text)."""
    row = "[" + ", ".join(["0.0"] * cols) + "]"
    body = [row] * rows
    if last is not None:
        body[-1] = last
    return "\n".join(f"{k} = [{', '.join(body)}]" for k in keys)


@pytest.mark.parametrize("body, fragment", [
    ("A = [[0.0]]\nB = [[0.0]]\nC = [[0.0]]", "grid.A: must be 7 rows (one per MF of 'x0')"),
    ("A = 1\nB = 1\nC = 1", "grid.A: must be 7 rows"),
    ('output = "y"\n' + _tables(), "grid.output: there is no output 'y'"),
    (_tables("AB"), "grid: needs A, B and C; missing C"),
    (_tables(last="[0.0]"), "grid.A[6]: must be 7 numbers (one per MF of 'x1'), not 1"),
    (_tables(last='[0.0, 0.0, "x", 0.0, 0.0, 0.0, 0.0]'),
     "grid.A[6][2]: must be a number, not the string 'x'"),
    ("D = 1", "grid: unknown key 'D'; allowed: output, A, B, C"),
])
def test_grid_errors(body, fragment):
    with pytest.raises(ValueError) as info:
        loads_system(_grid_text(body), source="g.toml")
    assert fragment in str(info.value) and str(info.value).startswith("g.toml: ")


def test_grid_needs_two_inputs_and_an_output_name():
    three = BASE.split("[[rules]]")[0]
    with pytest.raises(ValueError, match=r"grid: the A/B/C grid is for two inputs that both have "
                                         r"MFs, not 3 inputs; write \[\[rules\]\]"):
        loads_system(three + "[grid]\nA = []\nB = []\nC = []\n")
    two = (SPECS / "two_outputs.toml").read_text().split("[[rules]]")[0]
    with pytest.raises(ValueError, match=r"grid: needs output = <name> \(the outputs are torque, "
                                         r"brake\)"):
        loads_system(two + "[grid]\nA = []\nB = []\nC = []\n")
    g = loads_system(two + '[grid]\noutput = "torque"\n'
                     "A = [[0.125, 0.0], [0.0, 0.0], [0.0, 0.0]]\n"
                     "B = [[0.0, 0.0], [0.0, 0.0], [0.0, 0.0]]\n"
                     "C = [[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]\n"
                     '[[rules]]\nif = ["*", "*"]\nthen = { brake = 0.5 }\n')
    assert len(g.rules) == 7
    assert g.rules[3].antecedents == (1, 1) and g.rules[3].consequents == ((0.0, 0.0, 4.0), None)
    assert g.rules[0].consequents == ((0.125, 0.0, 1.0), None)


def test_random_system_smooth():
    from golden.general.system import SMOOTH_KINDS

    kinds = set()
    for seed in range(60):
        s = random_system(seed, smooth=0.5)
        assert loads_system(to_toml(s)) == s
        kinds |= {m.kind for i in s.inputs for m in i.mfs}
    assert set(SMOOTH_KINDS) <= kinds and "tri" in kinds
    assert all(m.piecewise for seed in range(60) for i in random_system(seed).inputs
               for m in i.mfs)


def test_random_system_exact_constants():
    """exact=True: weights dyadic and every A', C' on the coefficients' grid after scaling, so
    the plan rounds nothing (it warns on any rounding)."""
    from golden.general.plan import make_general_plan

    weights = set()
    for seed in range(60):
        s = random_system(seed, exact=True)
        assert loads_system(to_toml(s)) == s
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            make_general_plan(s)
        weights |= {r.weight for r in s.rules}
        assert all(Fraction(w).denominator <= 16 for w in weights)
    assert len(weights) > 3
    assert random_system(3, exact=True) == random_system(3, exact=True)
