"""MATLAB .fis import (golden.general.fis).

The float oracle is pyfuzzylite (test-only; it has no .fis importer in version 8): each .fis
test file has a twin .fll, written by hand for the same system in fuzzylite's own parameter
order (MATLAB's output index 0 written as a constant-0 term, MATLAB's semantics), and
pyfuzzylite's output at random inputs must equal the float64 reference of our import within
1e-9. The files under tests/data were written for this project.
"""

import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from golden.general.fis import load_fis, parse_fis
from golden.general.importers import load_imported
from golden.general.plan import make_general_plan
from golden.general.reference import evaluate_float, rule_strengths
from golden.spec import SpecWarning

import fuzzylite as fl  # noqa: E402 (the test-only oracle, a dev dependency)

DATA = Path(__file__).parent / "data"


def fuzzylite_eval(path, x):
    """pyfuzzylite's outputs (samples x outputs) of the .fll file at inputs x."""
    engine = fl.FllImporter().from_file(str(path))
    for i, var in enumerate(engine.input_variables):
        var.value = x[:, i]
    engine.process()
    return np.stack([np.atleast_1d(o.value).astype(float) for o in engine.output_variables],
                    axis=1)


def random_inputs(system, count, seed):
    rng = np.random.default_rng(seed)
    return np.stack([rng.uniform(i.lo, i.hi, count) for i in system.inputs], axis=1)


def check_against_fuzzylite(system, fll_path, count=3000, seed=7):
    """Our float64 reference = pyfuzzylite where a rule fires; the middle of the output range
    (our rule) where pyfuzzylite says none fired (nan). Returns how many samples fired."""
    x = random_inputs(system, count, seed)
    ours = evaluate_float(system, x)
    theirs = fuzzylite_eval(fll_path, x)
    w = rule_strengths(system, x)
    fired_total = 0
    for o, out in enumerate(system.outputs):
        fired = w[:, list(system.rules_of(o))].sum(axis=1) > 0
        assert np.array_equal(np.isfinite(theirs[:, o]), fired), out.name
        tol = 1e-9 * np.maximum(1.0, np.abs(theirs[fired, o]))
        assert np.all(np.abs(ours[fired, o] - theirs[fired, o]) <= tol), out.name
        assert np.all(ours[~fired, o] == (out.lo + out.hi) / 2)
        fired_total += int(fired.sum())
    return fired_total


@pytest.mark.parametrize("stem", ["imp_pw2", "imp_smooth3", "imp_ramp"])
def test_fis_against_fuzzylite_twin(stem):
    system = load_fis(DATA / f"{stem}.fis")
    assert check_against_fuzzylite(system, DATA / f"{stem}.fll") > 1000


def test_pw2_structure():
    """What the file says, read back field by field (every construct of the piecewise file)."""
    s = load_fis(DATA / "imp_pw2.fis", n=10, t=6)
    assert (s.n, s.t, s.name, s.tnorm, s.defuzz) == (10, 6, "imp_pw2", "min", "wtaver")
    assert [(i.name, i.lo, i.hi) for i in s.inputs] == [("level", 0, 8), ("rate", -2, 2)]
    assert [(m.name, m.kind, m.params) for m in s.inputs[0].mfs] == [
        ("low", "trap", (0, 0, 1, 3)), ("mid", "tri", (1, 4, 7)), ("high", "trap", (5, 7, 8, 8))]
    # linzmf / linsmf are the shoulders rt / lt
    assert [(m.kind, m.params) for m in s.inputs[1].mfs] == [("rt", (-1.5, 0.5)),
                                                              ("lt", (-0.5, 1.5))]
    assert [(o.name, o.lo, o.hi) for o in s.outputs] == [("valve", -1, 1), ("alarm", 0, 10)]
    r = s.rules
    assert len(r) == 6
    assert (r[0].antecedents, r[0].consequents) == ((0, 0), ((0, 0, 0.5), (0, 0, 1)))
    # output index 0: MATLAB's rule output 0 (its strength still counts in the weight sum)
    assert r[1].consequents == ((0.125, -0.25, 0), (0, 0, 0)) and r[1].weight == 0.5
    assert r[2].antecedents == (1, None)                      # don't care
    assert r[3].negated == (False, True) and r[3].weight == 0.75
    assert r[4].connective == "or"
    assert r[5].negated == (True, False) and r[5].consequents[0] == (0, 0, 0)


def test_output_index_zero_counts_in_the_weight_sum():
    """MATLAB: a rule with output index 0 adds 0·w to the numerator and w to the denominator.
    At level = 0.5 (low = 1), rate = 0.5 (neg = 0, pos = 0.5) rules 1 and 2 fire: valve =
    (0·0.5 + ...) -- computed here by hand from the file's numbers."""
    s = load_fis(DATA / "imp_pw2.fis")
    x = np.array([[0.5, 0.5]])
    # rule 2: min(low=1, pos=0.5)·0.5 = 0.25, valve z = 0.125·0.5 - 0.25·0.5 = -0.0625,
    #         alarm z = 0 (index 0); rule 6: not mid = 1, neg = 0 -> 0; others 0 or don't fire
    # rule 3: mid at 0.5 = 0 ; rule 1: min(1, neg=0) = 0; rules 4, 5: high = 0, pos = 0.5 ->
    # rule 5 (or) fires max(0, 0.5) = 0.5: valve z = -0.75, alarm z = 0.5·0.5 + 0.5 + 4 = 4.75
    w2, w5 = 0.25, 0.5
    valve = (w2 * -0.0625 + w5 * -0.75) / (w2 + w5)
    alarm = (w2 * 0.0 + w5 * 4.75) / (w2 + w5)
    assert np.allclose(evaluate_float(s, x), [[valve, alarm]], rtol=0, atol=1e-12)


def test_breakpoints_rounded_with_a_warning():
    exact = load_fis(DATA / "imp_offgrid.fis", n=10, t=4)
    with pytest.raises(ValueError, match="not on the 2\\^-T grid"):
        make_general_plan(exact)
    with pytest.warns(SpecWarning, match=r"7 breakpoint\(s\) rounded to the 2\^-4 grid.*"
                                         r"largest change is 0\.05 .*'mid', point 2\.55"):
        hw = load_imported(DATA / "imp_offgrid.fis", "fis", n=10, t=4, snap=True)
    # the grid is 2/16 = 0.125 around the centre 2 of [0, 3]: 0.3333 -> 0.375, 2.55 -> 2.5
    assert hw.inputs[0].mfs[1].params == (0.375, 1.375, 2.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        assert make_general_plan(hw) == make_general_plan(exact, round_breakpoints=True)
    # the reference of the file keeps its exact values (the reported error includes it)
    x = np.array([[2.52]])
    assert evaluate_float(exact, x)[0, 0] != evaluate_float(hw, x)[0, 0]


def test_rounding_that_collapses_a_shoulder_is_an_error(tmp_path):
    text = (DATA / "imp_offgrid.fis").read_text().replace(
        "MF1='lo':'trapmf',[0 0 0.3333 1.4]", "MF1='lo':'linzmf',[1.01 1.02]")
    path = tmp_path / "collapse.fis"
    path.write_text(text)
    with pytest.raises(ValueError, match="collapse.*larger T"):
        load_imported(path, "fis", n=8, t=2, snap=True)


def test_matlab_ignored_methods_warn(tmp_path):
    text = (DATA / "imp_pw2.fis").read_text().replace("ImpMethod='prod'", "ImpMethod='min'")
    path = tmp_path / "imp.fis"
    path.write_text(text)
    with pytest.warns(SpecWarning, match=r"imp\.fis:12: ImpMethod='min' is ignored"):
        s = load_fis(path)
    assert s == load_fis(DATA / "imp_pw2.fis")


def test_weight_zero_rule_left_out(tmp_path):
    text = (DATA / "imp_pw2.fis").read_text().replace("1 2, 2 0 (0.5) : 1", "1 2, 2 0 (0) : 1")
    path = tmp_path / "w0.fis"
    path.write_text(text)
    with pytest.warns(SpecWarning, match=r"w0\.fis:48: rule of weight 0 never fires"):
        s = load_fis(path)
    assert len(s.rules) == 5


def test_probor_unused_is_fine(tmp_path):
    """MATLAB's sugfis default OrMethod is probor: harmless when no rule uses OR."""
    text = (DATA / "imp_offgrid.fis").read_text().replace("OrMethod='max'", "OrMethod='probor'")
    path = tmp_path / "p.fis"
    path.write_text(text)
    assert load_fis(path).rules == load_fis(DATA / "imp_offgrid.fis").rules


# (replace this, by this, message fragment); the line of the error is the line of the new text
BAD = [
    ("Type='sugeno'", "Type='mamdani'", "Mamdani system cannot be built"),
    ("Type='sugeno'", "Type='sugenotype2'", "type 'sugenotype2' cannot be built"),
    ("OrMethod='max'", "OrMethod='probor'", "OrMethod='probor' (used by the rule at line 51)"),
    ("AndMethod='min'", "AndMethod='myand'", "AndMethod='myand' (used by the rule at line 47)"),
    ("ImpMethod='prod'", "ImpMethod='myimp'", "ImpMethod='myimp' is not supported"),
    ("AggMethod='sum'", "AggMethod='myagg'", "AggMethod='myagg' is not supported"),
    ("DefuzzMethod='wtaver'", "DefuzzMethod='centroid'", "DefuzzMethod='centroid'"),
    ("Version=2.0", "TypeReductionMethod='karnikmendel'", "type-2 FIS is not supported"),
    ("MF2='mid':'trimf',[1 4 7]", "MF2='mid':'mymf',[1 4 7]", "type 'mymf' is not supported"),
    ("MF2='mid':'trimf',[1 4 7]", "MF2='mid':'trimf',[7 4 1]", "non-decreasing"),
    ("MF2='mid':'trimf',[1 4 7]", "MF2='mid':'trimf',[1 4]", "needs 3 parameters"),
    ("MF2='mid':'trimf',[1 4 7]", "MF2='mid':'gaussmf',[0 4]", "sigma must be non-zero"),
    ("MF2='mid':'trimf',[1 4 7]", "MF2='mid':'trimf',[1 4 x]", "'x' is not a number"),
    ("MF2='hold':'linear',[0.125 -0.25 0]", "MF2='hold':'linear',[0.125 0]",
     "linear needs NumInputs + 1 = 3 numbers"),
    ("MF1='quiet':'constant',[1]", "MF1='quiet':'trimf',[0 1 2]",
     "not a Takagi-Sugeno output"),
    ("1 1, 3 1 (1) : 1", "1 1, -3 1 (1) : 1", "negated consequent"),
    ("1 1, 3 1 (1) : 1", "1.2 1, 3 1 (1) : 1", "linguistic hedges"),
    ("1 1, 3 1 (1) : 1", "4 1, 3 1 (1) : 1", "has 3 MFs, not MF 4"),
    ("1 1, 3 1 (1) : 1", "1 1, 4 1 (1) : 1", "has 3 MFs, not MF 4"),
    ("1 1, 3 1 (1) : 1", "1 1, 3 1 (1) : 3", "connective '3'"),
    ("1 1, 3 1 (1) : 1", "1 1, 3 1 (1.5) : 1", "weight 1.5 must be in [0, 1]"),
    ("1 1, 3 1 (1) : 1", "1 1 1, 3 1 (1) : 1", "3 antecedents for NumInputs=2"),
    ("1 1, 3 1 (1) : 1", "1 1 3 1 1 1", "expected 'i1 ... ik, o1 ... om (weight) : 1|2'"),
    ("NumRules=6", "NumRules=7", "NumRules=7 but [Rules] has 6 rules"),
    ("NumInputs=2", "NumInputs=3", "NumInputs=3 but there is no [Input3]"),
    ("[Output2]", "[Outputs2]", "section [Outputs2]"),
    ("Name='rate'", "Name='level'", "unique names"),
    ("NumMFs=2\nMF1='neg'", "NumMFs=2\nColour='red'\nMF1='neg'", "key Colour"),
]


@pytest.mark.parametrize("old,new,fragment", BAD, ids=[b[2][:30] for b in BAD])
def test_bad_fis(tmp_path, old, new, fragment):
    text = (DATA / "imp_pw2.fis").read_text()
    assert old in text
    text = text.replace(old, new, 1)
    path = tmp_path / "bad.fis"
    path.write_text(text)
    with pytest.raises(ValueError) as info:
        load_fis(path)
    msg = str(info.value)
    assert "\n" not in msg and fragment in msg, msg
    m = re.match(r"bad\.fis:(\d+): ", msg)
    assert m, msg
    lines = text.splitlines()
    line = int(m.group(1))
    # the error names the changed line, or the section/line it is about
    new_line = next(i for i, ln in enumerate(lines, 1) if new.split("\n")[-1] in ln)
    assert line in (new_line, new_line - 1) or fragment.startswith(("NumRules", "NumInputs",
                                                                  "unique")), (line, new_line)


def test_parse_fis_comments_and_blanks():
    text = (DATA / "imp_pw2.fis").read_text().replace(
        "NumMFs=3\nMF1='low'", "NumMFs=3   % three sets\n\n# a comment\nMF1='low'")
    assert parse_fis(text.splitlines(), path="x.fis") == load_fis(DATA / "imp_pw2.fis")


def test_missing_file_is_one_line():
    with pytest.raises(ValueError, match="cannot read"):
        load_fis(DATA / "no_such.fis")


def test_names_the_v2_spec_cannot_hold_are_renamed(tmp_path):
    """An output names a port: 'valve 1' -> 'valve_1', with a warning; an input's name only
    names CSV columns: 'tank level' stays, 'a,b' -> 'a_b'."""
    text = (DATA / "imp_pw2.fis").read_text().replace("Name='level'", "Name='tank level'")
    text = text.replace("Name='valve'", "Name='valve 1'").replace("Name='rate'", "Name='a,b'")
    path = tmp_path / "names.fis"
    path.write_text(text)
    with pytest.warns(SpecWarning) as record:
        s = load_fis(path)
    messages = [str(w.message) for w in record]
    assert any(m.startswith("names.fis:32: output 'valve 1' renamed 'valve_1'")
               for m in messages), messages
    assert any(m.startswith("names.fis:25: input 'a,b' renamed 'a_b'") for m in messages)
    assert [i.name for i in s.inputs] == ["tank level", "a_b"]
    assert s.outputs[0].name == "valve_1"
    assert s.rules == load_fis(DATA / "imp_pw2.fis").rules


# -- fuzzylite's rampmf, degenerate output ranges, coverage ----------------------------------

def test_rampmf_is_a_shoulder():
    """fuzzylite writes its Ramp as 'rampmf',[start end]: rising (lt) for start < end, falling
    (rt, points in increasing order) for start > end -- the piecewise kinds the hardware builds
    exactly, the same system as the .fll twin's Ramp terms."""
    s = load_fis(DATA / "imp_ramp.fis")
    assert [(m.name, m.kind, m.params) for m in s.inputs[0].mfs] == [
        ("slow", "rt", (10, 60)), ("fast", "lt", (30, 90))]
    assert [(m.kind, m.params) for m in s.inputs[1].mfs] == [
        ("rt", (-0.75, 0.25)), ("tri", (-0.75, 0, 0.75)), ("lt", (-0.25, 0.75))]
    # at the points and between them, the degrees of pyfuzzylite's Ramp
    from golden.general.smooth import exact_mf

    for mf, (start, end) in zip(s.inputs[0].mfs, ((60, 10), (30, 90))):
        x = np.array([0.0, 10.0, 25.0, 30.0, 35.5, 60.0, 77.0, 90.0, 100.0])
        ramp = fl.Ramp("r", start, end)
        assert np.array_equal(exact_mf(mf, x), np.array([float(ramp.membership(v)) for v in x]))


@pytest.mark.parametrize("start_end", ["[0.5 0.5]", "[1 2 3]"])
def test_bad_rampmf(tmp_path, start_end):
    text = (DATA / "imp_ramp.fis").read_text().replace("'rampmf',[60 10]",
                                                       f"'rampmf',{start_end}")
    path = tmp_path / "bad.fis"
    path.write_text(text)
    with pytest.raises(ValueError, match=r"bad\.fis:21: input 'speed': rampmf") as info:
        load_fis(path)
    assert "\n" not in str(info.value)


def _degenerate(tmp_path, stem, old, new, suffix="fis"):
    path = tmp_path / f"{stem}_point.{suffix}"
    path.write_text((DATA / f"{stem}.{suffix}").read_text().replace(old, new))
    return path


def test_degenerate_output_range_ignored_with_a_warning(tmp_path):
    """Range=[0 0] (MATLAB evaluates such a Sugeno file: the range does not enter evalfis):
    the output's range becomes the power-of-two interval around 0 that holds every consequent
    over the input box (alarm reaches 10: [-16, 16]), its middle -- the value when no rule
    fires -- still 0; one warning names the line and says the range was ignored."""
    path = _degenerate(tmp_path, "imp_pw2", "Range=[0 10]", "Range=[0 0]")
    with pytest.warns(SpecWarning) as record:
        s = load_fis(path)
    messages = [str(w.message) for w in record]
    assert len(messages) == 1, messages
    assert messages[0].startswith("imp_pw2_point.fis:41: output 'alarm': the declared range "
                                  "[0, 0] is empty; ignored"), messages
    assert "\n" not in messages[0]
    assert (s.outputs[1].lo, s.outputs[1].hi) == (-16.0, 16.0)
    assert s.outputs[0] == load_fis(DATA / "imp_pw2.fis").outputs[0]
    assert s.rules == load_fis(DATA / "imp_pw2.fis").rules
    # the hardware plans it; its no-rule value (MID) is the declared point 0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecWarning)
        plan = make_general_plan(load_imported(path, "fis", snap=True))
    assert plan.outputs[1].mid == 0
    # the float reference: pyfuzzylite's where a rule fires, the point 0 where none does
    fll = _degenerate(tmp_path, "imp_pw2", "range: 0 10", "range: 0 0", "fll")
    from golden.general.fll import load_fll

    with pytest.warns(SpecWarning, match=r"imp_pw2_point\.fll:\d+: output 'alarm': the "
                                         r"declared range \[0, 0\] is empty"):
        assert load_fll(fll).outputs == s.outputs
    assert check_against_fuzzylite(s, fll) > 1000


def test_degenerate_range_far_from_zero(tmp_path):
    """A point away from the consequents: the range is centred on it all the same (gain's
    consequents reach [0, 2] over the box, 5 from -3: w = 8)."""
    path = _degenerate(tmp_path, "imp_ramp", "Range=[0 2]", "Range=[-3 -3]")
    with pytest.warns(SpecWarning, match="the range is \\[-11, 5\\]"):
        s = load_fis(path)
    assert (s.outputs[0].lo + s.outputs[0].hi) / 2 == -3


def test_imported_coverage_gap_warns(tmp_path):
    """The importers share the v2 loader's coverage warnings (golden.general.checks)."""
    path = _degenerate(tmp_path, "imp_ramp", "MF2='fast':'rampmf',[30 90]",
                       "MF2='fast':'rampmf',[70 90]")
    with pytest.warns(SpecWarning, match=r"imp_ramp_point\.fis: input 'speed': its MFs leave "
                                         r"gaps in its range \[0, 100\) \(on \[60, 70\]\)"):
        load_fis(path)
    path = _degenerate(tmp_path, "imp_ramp", "MF3='heavy':'rampmf',[-0.25 0.75]",
                       "MF3='heavy':'trimf',[1.5 2 3]")
    with pytest.warns(SpecWarning) as record:
        load_fis(path)
    assert [str(w.message) for w in record] == [
        "imp_ramp_point.fis: input 'load': MF 'heavy' is 0 on the whole range [-1, 1) of the "
        "input (it lies outside it)",
        "imp_ramp_point.fis: input 'load': its MFs leave gaps in its range [-1, 1) (on "
        "[0.75, 1)); there every degree of the input is 0 and no rule that needs one fires"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for stem in ("imp_pw2", "imp_smooth3", "imp_ramp", "imp_offgrid"):
            load_fis(DATA / f"{stem}.fis")
