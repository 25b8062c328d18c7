"""Checks every general system passes, however it was built (golden.general.checks): the
coverage warnings of the v2 loader and the importers (as v1's), an output whose consequents
reach too far beyond its declared range refused; v1's duplicate MF names refused."""

import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from golden.general.checks import check_system, coverage_gaps, mfs_outside
from golden.general.plan import make_general_plan
from golden.general.scaling import max_output_exponent, output_scales
from golden.general.spec_toml import load_system, loads_system
from golden.general.system import MF, FuzzySystem, Input, Output, Rule
from golden.spec import SpecWarning, paper_v1

ROOT = Path(__file__).resolve().parent.parent

SPEC = """\
version = 2
n = 12
t = 4

[[inputs]]
name = "level"
range = [0.0, 10.0]

[[inputs.mfs]]
name = "low"
kind = "rt"
points = [2.0, 4.0]

[[inputs.mfs]]
name = "mid"
kind = "tri"
points = [2.0, 5.0, 8.0]

[[inputs.mfs]]
name = "high"
kind = "lt"
points = [6.0, 8.0]

[[outputs]]
name = "valve"
range = [-1.0, 1.0]

[[rules]]
if = ["low"]
then = { valve = 0.5 }

[[rules]]
if = ["mid"]
then = { valve = [0.0625, -0.25] }

[[rules]]
if = ["high"]
then = { valve = -0.5 }
"""


def _load(text, source="s.toml"):
    with warnings.catch_warnings(record=True) as record:
        warnings.simplefilter("always")
        system = loads_system(text, source=source)
    return system, [str(w.message) for w in record if issubclass(w.category, SpecWarning)]


def test_covered_system_is_quiet():
    _, messages = _load(SPEC)
    assert messages == []


def test_mf_outside_the_range_warns():
    text = SPEC.replace("points = [6.0, 8.0]", "points = [12.0, 14.0]")
    system, messages = _load(text)
    assert mfs_outside(system) == [(0, 2)]
    assert messages[0] == ("s.toml: input 'level': MF 'high' is 0 on the whole range [0, 10) "
                           "of the input (it lies outside it)")
    # the same MF also leaves (8, 10] uncovered
    assert messages[1] == ("s.toml: input 'level': its MFs leave gaps in its range [0, 10) (on "
                           "[8, 10)); there every degree of the input is 0 and no rule that "
                           "needs one fires")
    assert len(messages) == 2


def test_gaps_warn_one_line_per_input():
    """An open gap and a single point where two MFs meet at 0 (every degree 0 there too)."""
    text = SPEC.replace("points = [2.0, 5.0, 8.0]", "points = [4.0, 5.0, 6.0]")
    system, messages = _load(text)
    assert coverage_gaps(system) == [(0, 4.0, 4.0, True, True), (0, 6.0, 6.0, True, True)]
    text = SPEC.replace("points = [2.0, 5.0, 8.0]", "points = [4.5, 5.0, 5.5]")
    system, messages = _load(text)
    assert coverage_gaps(system) == [(0, 4.0, 4.5, True, True), (0, 5.5, 6.0, True, True)]
    assert messages == ["s.toml: input 'level': its MFs leave gaps in its range [0, 10) (on "
                        "[4, 4.5]; [5.5, 6]); there every degree of the input is 0 and no rule "
                        "that needs one fires"]


def test_vertical_edges_and_smooth_kinds():
    """A vertical edge covers its point (trimf [4 4 6] is 1 at 4); a Gaussian covers
    everywhere its float64 value is not 0; an input without MFs has no gaps."""
    inp = Input("x", 0.0, 8.0, (MF("a", "trap", (0.0, 0.0, 2.0, 4.0)),
                                MF("b", "tri", (4.0, 4.0, 8.0))))
    bare = Input("z", -1.0, 1.0)
    s = FuzzySystem(n=8, t=4, inputs=(inp, bare), outputs=(Output("y", 0.0, 1.0),),
                    rules=(Rule((0, None), ((0.0, 0.0, 0.5),)),))
    assert coverage_gaps(s) == [] and mfs_outside(s) == []
    # gaussmf [0.1 0]: exp(-x²/0.02) is 0.0 in float64 from x ≈ 3.86 on; the probes (the
    # parameters, the ends, the midpoints) see it at 4.05, in the open interval (0.1, 8)
    g = Input("x", 0.0, 8.0, (MF("g", "gauss", (0.1, 0.0)),))
    s = FuzzySystem(n=8, t=4, inputs=(g,), outputs=(Output("y", 0.0, 1.0),),
                    rules=(Rule((0,), ((0.0, 0.5),)),))
    assert coverage_gaps(s) == [(0, 0.1, 8.0, False, False)]


def test_shipped_examples():
    """The examples are covered, except sparse_3in's temperature: cold falls to 0 at 110,
    where hot starts to rise (every temp degree is 0 at that one point)."""
    for name in ("approx_1in", "two_outputs", "prod_tnorm", "paper_v2"):
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            load_system(ROOT / "specs" / f"{name}.toml")
    with pytest.warns(SpecWarning, match=r"input 'temp': its MFs leave gaps in its range "
                                         r"\[100, 120\) \(on x = 110\)"):
        load_system(ROOT / "specs" / "sparse_3in.toml")


# -- the outputs' resolution ----------------------------------------------------------------

def test_huge_consequent_refused():
    """A consequent of 1e300 on an output declared [-1, 1]: holding it takes a scale of 2^997
    (LSB 2^985 at N = 12, 6.5e296) -- the declared range is far below one LSB. Refused in one
    line naming the output, the rule, the consequent and the bound (LSB at most hi - lo = 2:
    scale at most 2^13)."""
    text = SPEC.replace("then = { valve = -0.5 }", "then = { valve = 1e300 }")
    with pytest.raises(ValueError) as info:
        loads_system(text, source="big.toml")
    msg = str(info.value)
    assert "\n" not in msg
    assert msg.startswith("big.toml: output 'valve': rule 3's consequent 1e+300 reaches 1e+300 "
                          "over the input box; a scale holding it is at least 2^996")
    assert "the LSB may be at most its width, the scale at most 2^13" in msg
    assert max_output_exponent(Output("valve", -1.0, 1.0), 12) == 13


def test_resolution_bound_is_sharp():
    """Declared [-1, 1] (width 2) at N = 4: a consequent may reach 63 (hull [-1, 63], s >= 32 =
    2^5, LSB 2 = the width) but not 65 (s >= 64, LSB 4)."""
    def system(c):
        return FuzzySystem(n=4, t=2, inputs=(Input("x", -1.0, 1.0, (MF("a", "rt", (-1.0, 1.0)),
                                                                    MF("b", "lt", (-1.0, 1.0)))),),
                           outputs=(Output("y", -1.0, 1.0),),
                           rules=(Rule((0,), ((0.0, 0.0),)), Rule((1,), ((0.0, c),))))
    assert output_scales(system(63.0))
    with pytest.raises(ValueError, match=r"rule 2's consequent 65 reaches 65 .* scale at most "
                                         r"2\^5"):
        output_scales(system(65.0))
    with pytest.raises(ValueError, match="rule 2's consequent 65"):
        make_general_plan(system(65.0))
    # the importers' and the loader's common path: the file's name first
    with pytest.raises(ValueError, match=r"^f\.fis: output 'y'"):
        check_system(system(65.0), "f.fis")


def test_wtsum_sums_may_widen_the_scale():
    """wtsum adds the weighted consequents of every rule that fires: the sum may need a far
    wider scale than any consequent -- that is the system's function, not refused."""
    rules = tuple(Rule((None,), ((0.0, 1004.0),)) for _ in range(8))
    s = FuzzySystem(n=8, t=4, inputs=(Input("x", 0.0, 1.0),), outputs=(Output("y", 1000, 1005),),
                    rules=rules, defuzz="wtsum")
    assert output_scales(s)[0].exponent > max_output_exponent(s.outputs[0], s.n)


def test_generate_refuses_in_one_line(tmp_path):
    spec = tmp_path / "big.toml"
    spec.write_text(SPEC.replace("then = { valve = -0.5 }", "then = { valve = 1e300 }"))
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "generate", "--design", "tsfimm",
                          "--spec", str(spec), "-o", str(tmp_path / "o")], cwd=ROOT,
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "output 'valve': rule 3's consequent 1e+300" in lines[0], lines


# -- v1: MF names unique --------------------------------------------------------------------

def test_v1_duplicate_mf_names_refused():
    spec = paper_v1()
    mfs = list(spec.mfs1)
    mfs[4] = MF("ZZ", mfs[4].kind, mfs[4].points)
    with pytest.raises(ValueError) as info:
        spec.replace(mfs1=tuple(mfs))
    msg = str(info.value)
    assert msg == ("input1: membership function names must be unique (or empty); 'ZZ' names "
                   "input1[3] and input1[4]")
    # unnamed MFs stay allowed
    unnamed = tuple(m._replace(name="") for m in spec.mfs0)
    assert spec.replace(mfs0=unnamed).mfs0 == unnamed


def test_v1_duplicate_names_in_a_file(tmp_path):
    text = (ROOT / "specs" / "paper.toml").read_text()
    assert text.count('name = "MN"') == 2
    path = tmp_path / "dup.toml"
    path.write_text(text.replace('name = "MN"', 'name = "SN"', 1))
    res = subprocess.run([sys.executable, "-m", "golden", "eval", "--spec", str(path),
                          "--in", "-", "--out", "-"], cwd=ROOT, input="x0,x1\n0,0\n",
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and "Traceback" not in res.stderr
    assert "'SN' names input0[1] and input0[2]" in res.stderr


def test_import_warns_once(tmp_path):
    """``hdl_gen import`` reads its spec back to check it: the coverage warning is the
    import's, once."""
    text = (ROOT / "tests" / "data" / "imp_ramp.fis").read_text()
    path = tmp_path / "gap.fis"
    path.write_text(text.replace("MF2='fast':'rampmf',[30 90]", "MF2='fast':'rampmf',[70 90]"))
    res = subprocess.run([sys.executable, "-m", "hdl_gen", "import", str(path), "-o",
                          str(tmp_path / "gap.toml")], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stderr.splitlines() == [
        "python -m hdl_gen: warning: gap.fis: input 'speed': its MFs leave gaps in its range "
        "[0, 100) (on [60, 70]); there every degree of the input is 0 and no rule that needs "
        "one fires"]
