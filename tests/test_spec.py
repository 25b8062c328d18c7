"""The controller spec: validation errors, the gap warning, the paper's controller, TOML I/O."""

import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from golden.general.random_system import random_grid_system
from golden.spec import V1MF, SpecWarning, as_v1, load_spec, paper_v1, v1_controller

SPECS = Path(__file__).resolve().parent.parent / "specs"
PAPER_TOML = (SPECS / "paper.toml").read_text()


def _mfs(*defs):
    return tuple(V1MF(f"M{j}", kind, points) for j, (kind, points) in enumerate(defs))


#: A small valid spec without gaps: 3 MFs on x0, 2 on x1.
MFS3 = _mfs(("rt", (-0.5, 0.0)), ("tri", (-0.5, 0.0, 0.5)), ("lt", (0.0, 0.5)))
MFS2 = _mfs(("rt", (-1.0, 1.0)), ("lt", (-1.0, 1.0)))
COEF = ((0.25, -0.5), (0.125, 0.0), (-0.75, 0.5))


def small(**changes):
    kw = dict(n=8, t=4, mfs0=MFS3, mfs1=MFS2, a=COEF, b=COEF, c=COEF)
    kw.update(changes)
    return v1_controller(**kw)


def v1mf(kind, points, name=""):
    """Validate one MF as an [[input1]] table of a small spec."""
    return small(mfs1=({"kind": kind, "points": points, "name": name}, MFS2[1])).mfs1[0]


def load_text(tmp_path, text, **kw):
    path = tmp_path / "spec.toml"
    path.write_text(text)
    return load_spec(path, **kw)


def drop_tables(text, name):
    """Remove every [[name]] table (and the comment before the next section) from TOML text."""
    return re.sub(rf"\[\[{name}\]\]\n(?:[a-z]+ = [^\n]*\n)*\n?", "", text)


# -- N and T ------------------------------------------------------------------------------------

@pytest.mark.parametrize("n", [-1, 0, 3, 21, 64])
def test_n_out_of_range(n):
    with pytest.raises(ValueError, match=r"^n must be in \[4, 20\]"):
        small(n=n)


@pytest.mark.parametrize("t", [0, 1, 13])
def test_t_out_of_range(t):
    with pytest.raises(ValueError, match=r"^t must be in \[2, 12\]"):
        small(t=t)


@pytest.mark.parametrize("n, t", [(4, 2), (20, 12), (np.int64(8), np.int32(4))])
def test_n_t_limits_accepted(n, t):
    spec = small(n=n, t=t)
    assert (spec.n, spec.t) == (int(n), int(t)) and type(spec.n) is int


@pytest.mark.parametrize("field", ["n", "t"])
@pytest.mark.parametrize("value", [8.0, "8", True, None, 2.5])
def test_n_t_wrong_type(field, value):
    with pytest.raises(TypeError, match=rf"^{field} must be an integer"):
        small(**{field: value})


def test_n_t_from_toml_are_validated(tmp_path):
    with pytest.raises(ValueError, match=r"^n must be in \[4, 20\]"):
        load_text(tmp_path, PAPER_TOML.replace("n = 8\n", "n = 30\n"))
    with pytest.raises(TypeError, match=r"^t must be an integer"):
        load_text(tmp_path, PAPER_TOML.replace("t = 4\n", "t = 4.0\n"))
    with pytest.raises(ValueError, match=r"^t must be in \[2, 12\]"):
        load_text(tmp_path, PAPER_TOML, t=1)
    with pytest.raises(TypeError, match=r"^n must be an integer"):
        load_text(tmp_path, PAPER_TOML, n="12")


# -- membership functions -----------------------------------------------------------------------

@pytest.mark.parametrize("field", ["mfs0", "mfs1"])
@pytest.mark.parametrize("value", ["abc", 5, None])
def test_mfs_wrong_type(field, value):
    # messages name the TOML key (input0, input1), not the Python field
    with pytest.raises(TypeError, match=rf"^input{field[-1]} must be a sequence"):
        small(**{field: value})


def test_mfs_item_wrong_type():
    with pytest.raises(TypeError, match=r"^input1\[1\] must be a membership function: a "
                                         r"table with kind, points and name"):
        small(mfs1=(MFS2[0], 3.0))


@pytest.mark.parametrize("count", [1, 17])
def test_mf_count_out_of_range(count):
    mfs = tuple(V1MF("", "tri", (-1.0, 0.0, 1.0)) for _ in range(count))
    table = [[0.0]] * count
    with pytest.raises(ValueError, match=r"^input0 must hold 2\.\.16 membership functions"):
        small(mfs0=mfs, a=table, b=table, c=table)


def test_mf_unknown_kind():
    with pytest.raises(ValueError, match=r"kind must be one of \['lt', 'rt', 'tri'\]"):
        v1mf("gauss", (0.0, 1.0), "")


@pytest.mark.parametrize("kind, points", [("rt", (0.0,)), ("lt", (0.0, 0.5, 1.0)),
                                          ("tri", (0.0, 0.5))])
def test_mf_number_of_points(kind, points):
    with pytest.raises(ValueError, match=rf"of kind '{kind}' needs \d points"):
        v1mf(kind, points, "X")


@pytest.mark.parametrize("kind, points", [
    ("rt", (0.5, 0.25)),                 # unsorted
    ("lt", (0.25, 0.25)),                # degenerate
    ("tri", (-0.5, 0.5, 0.25)),          # unsorted
    ("tri", (-0.5, -0.5, 0.25)),         # degenerate rise
    ("tri", (-0.5, 0.25, 0.25)),         # degenerate fall
])
def test_mf_unsorted_or_degenerate(kind, points):
    with pytest.raises(ValueError, match=r"'SP': points must be strictly increasing"):
        v1mf(kind, points, "SP")


@pytest.mark.parametrize("bad", [math.inf, -math.inf, math.nan])
def test_mf_points_finite(bad):
    with pytest.raises(ValueError, match=r"points must be finite"):
        v1mf("rt", (0.0, bad), "X")


def test_mf_errors_from_toml_name_the_table(tmp_path):
    text = PAPER_TOML.replace("points = [-0.5, -0.25, 0.0]", "points = [-0.5, 0.0, -0.25]", 1)
    with pytest.raises(ValueError, match=r"^input0\[2\]: .*strictly increasing"):
        load_text(tmp_path, text)
    text = PAPER_TOML.replace('kind = "lt"', 'kind = "trapezoid"', 2)   # both LP tables
    with pytest.raises(ValueError, match=r"^input0\[6\]: membership function kind"):
        load_text(tmp_path, text)
    text = PAPER_TOML.replace('kind = "rt"', 'kind = "rt"\ncolour = "red"', 1)
    with pytest.raises(ValueError, match=r"^input0\[0\]: unknown keys \['colour'\]"):
        load_text(tmp_path, text)
    text = PAPER_TOML.replace('kind = "rt"\n', '', 1)
    with pytest.raises(ValueError, match=r"^input0\[0\]: needs 'kind' and 'points'"):
        load_text(tmp_path, text)


@pytest.mark.parametrize("t, ok", [(2, False), (3, False), (4, True), (12, True)])
def test_breakpoint_on_the_t_grid(t, ok):
    mfs = _mfs(("rt", (-0.0625, 0.5)), ("lt", (-0.0625, 0.5)))     # -1/16 needs T >= 4
    if ok:
        assert small(mfs1=mfs, t=t).mfs1 == mfs
    else:
        with pytest.raises(ValueError, match=rf"^input1\[0\] \(M0\): breakpoint -0.0625 is not "
                                             rf"a multiple of 2\^-{t}"):
            small(mfs1=mfs, t=t)


def test_breakpoint_grid_error_for_a_non_dyadic_value():
    mfs = _mfs(("rt", (-1.0, 0.3)), ("lt", (-1.0, 0.3)))
    with pytest.raises(ValueError, match=r"^input0\[0\] \(M0\): breakpoint 0.3 .*\[s25\.12\]"):
        small(mfs0=mfs, a=COEF[:2], b=COEF[:2], c=COEF[:2], t=12)


@pytest.mark.parametrize("hi, ok", [(3.75, True), (4.0, False)])
def test_breakpoint_inside_swt(hi, ok):
    # T = 2: [s5.2] holds -4 .. 3.75
    mfs = _mfs(("rt", (-4.0, hi)), ("lt", (-4.0, hi)))
    if ok:
        small(mfs1=mfs, t=2)
    else:
        with pytest.raises(ValueError, match=rf"^input1\[0\] \(M0\): breakpoint {hi} is "
                                             rf"outside \[s5\.2\]"):
            small(mfs1=mfs, t=2)
    with pytest.raises(ValueError, match=r"breakpoint -4.25 is outside \[s5\.2\]"):
        small(mfs1=_mfs(("rt", (-4.25, 0.0)), ("lt", (-4.25, 0.0))), t=2)


# -- rule table ---------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["a", "b", "c"])
@pytest.mark.parametrize("table, shape", [
    (COEF[:2], "2 x 2"), ([[0.0, 0.0, 0.0]] * 3, "3 x 3"), (0.5, "a scalar"),
    ([0.1, 0.2, 0.3], "3"), (np.zeros((2, 3)), "2 x 3"),
])
def test_rule_table_shape(name, table, shape):
    with pytest.raises(ValueError, match=rf"^rules\.{name.upper()} must be 3 x 2 \(F0 MFs of "
                                         rf"x0 by F1 MFs of x1\), not {shape}$"):
        small(**{name: table})


@pytest.mark.parametrize("name", ["a", "b", "c"])
def test_rule_table_not_numbers(name):
    # the offending entry and row are named
    with pytest.raises(TypeError, match=rf"^rules\.{name.upper()}\[0\]\[1\] must be a number, "
                                        rf"not the string 'x'"):
        small(**{name: [[0.0, "x"], [0.0, 0.0], [0.0, 0.0]]})
    with pytest.raises(ValueError, match=rf"^rules\.{name.upper()} row 1 has 1 entry, not 2"):
        small(**{name: [[0.0, 0.0], [0.0], [0.0, 0.0]]})          # ragged


@pytest.mark.parametrize("name", ["a", "b", "c"])
@pytest.mark.parametrize("bad", [1.0, -1.0, 1.5, -7.0, math.inf, math.nan])
def test_coefficient_outside_open_unit_interval(name, bad):
    table = [list(row) for row in COEF]
    table[2][1] = bad
    with pytest.raises(ValueError, match=rf"^rules\.{name.upper()}\[2\]\[1\] must be in "
                                         rf"\(-1, 1\), not"):
        small(**{name: table})


def test_coefficient_just_inside_accepted():
    table = [[0.9999999, -0.9999999]] * 3
    assert small(a=table).a[0] == (0.9999999, -0.9999999)


# -- gains, range, limits -----------------------------------------------------------------------

@pytest.mark.parametrize("field, bad, message", [
    ("kp", -1.0, r"^kp must be in \[0.0, 65536.0\)"),
    ("kp", 65536.0, r"^kp must be in \[0.0, 65536.0\)"),
    ("kp", math.nan, r"^kp must be finite"),
    ("kp", math.inf, r"^kp must be finite"),
    ("ki", -0.001, r"^ki must be in \[0.0, 65536.0\)"),
    ("ki", 1e6, r"^ki must be in \[0.0, 65536.0\)"),
    ("ymax", 0.0, r"^ymax must be in \(0.0, 1048576.0\]"),
    ("ymax", -180.0, r"^ymax must be in \(0.0, 1048576.0\]"),
    ("ymax", 2.0 ** 20 + 1, r"^ymax must be in \(0.0, 1048576.0\]"),
    ("vmin", 0.1, r"^vmin must be in \(-1024.0, 0.0\]"),
    ("vmin", -1024.0, r"^vmin must be in \(-1024.0, 0.0\]"),
    ("vmax", -0.1, r"^vmax must be in \[0.0, 1024.0\)"),
    ("vmax", 1024.0, r"^vmax must be in \[0.0, 1024.0\)"),
])
def test_scalar_parameter_ranges(field, bad, message):
    with pytest.raises(ValueError, match=message):
        small(**{field: bad})


@pytest.mark.parametrize("field", ["kp", "ki", "ymax", "vmin", "vmax"])
@pytest.mark.parametrize("bad", ["1", None, True, [0.1]])
def test_scalar_parameter_types(field, bad):
    with pytest.raises(TypeError, match=rf"^{field} must be a real number"):
        small(**{field: bad})


@pytest.mark.parametrize("field, value", [
    ("kp", 0.0), ("kp", 65535.5), ("ki", 0), ("ymax", 2.0 ** 20), ("ymax", 1e-3),
    ("vmin", 0.0), ("vmin", -1023.5), ("vmax", 0.0), ("vmax", 1023.5),
])
def test_scalar_parameter_limits_accepted(field, value):
    assert getattr(small(**{field: value}), field) == value


def test_vmin_below_vmax():
    with pytest.raises(ValueError, match=r"^vmin must be below vmax"):
        small(vmin=0.0, vmax=0.0)


# -- TOML structure -----------------------------------------------------------------------------

def test_unknown_top_level_key(tmp_path):
    with pytest.raises(ValueError, match=r"unknown keys \['gain'\]; allowed:"):
        load_text(tmp_path, "gain = 3\n" + PAPER_TOML)


@pytest.mark.parametrize("section", ["input0", "input1"])
def test_missing_input_section(tmp_path, section):
    text = drop_tables(PAPER_TOML, section)
    assert f"[[{section}]]" not in text
    with pytest.raises(ValueError, match=rf"missing \[{section}\]"):
        load_text(tmp_path, text)


def test_missing_rules_section(tmp_path):
    text = PAPER_TOML[:PAPER_TOML.index("[rules]")]
    with pytest.raises(ValueError, match=r"missing \[rules\]"):
        load_text(tmp_path, text)


@pytest.mark.parametrize("edit", [
    lambda s: s.replace("[rules]\n", "[rules]\nD = 0\n"),
    lambda s: s[:s.index("C = [")],
    lambda s: s.replace("[rules]\n", "[rules]\na = [[0.0]]\n"),
])
def test_rules_must_hold_exactly_a_b_c(tmp_path, edit):
    with pytest.raises(ValueError, match=r"\[rules\] must hold exactly A, B and C"):
        load_text(tmp_path, edit(PAPER_TOML))


def test_rules_not_a_table(tmp_path):
    text = PAPER_TOML[:PAPER_TOML.index("[rules]")]
    with pytest.raises(ValueError, match=r"\[rules\] must hold exactly A, B and C"):
        load_text(tmp_path, "rules = 5\n" + text)


def test_rule_shape_error_from_toml(tmp_path):
    text = PAPER_TOML.replace("    [0.0625, 0.0625, 0.0625, 0.0625, 0.0625, 0.0625, 0.0625],\n",
                              "", 1)
    with pytest.raises(ValueError, match=r"^rules\.A must be 7 x 7 .* not 6 x 7$"):
        load_text(tmp_path, text)


@pytest.mark.parametrize("key", ["n", "t"])
def test_missing_n_or_t(tmp_path, key):
    text = PAPER_TOML.replace(f"\n{key} = {8 if key == 'n' else 4}\n", "\n")
    with pytest.raises(ValueError, match=rf"no {key} given"):
        load_text(tmp_path, text)
    spec = load_text(tmp_path, text, **{key: 10})
    assert getattr(spec, key) == 10


def test_overrides_win_over_the_file(tmp_path):
    spec = load_text(tmp_path, PAPER_TOML, n=14, t=6)
    assert spec == paper_v1(n=14, t=6)


def test_invalid_toml_and_missing_file(tmp_path):
    with pytest.raises(ValueError, match=r"is not valid TOML"):
        load_text(tmp_path, "n = = 8\n")
    with pytest.raises(ValueError, match=r"does not exist"):
        load_spec(tmp_path / "nope.toml")


def test_defaults_when_the_file_leaves_gains_out(tmp_path):
    text = re.sub(r"^(kp|ki|ymax|vmin|vmax) = .*\n", "", PAPER_TOML, flags=re.M)
    spec = load_text(tmp_path, text)
    assert (spec.kp, spec.ki, spec.ymax, spec.vmin, spec.vmax) == (2000.0, 0.1, 180.0, -0.2, 0.2)


# -- validation holes (found while writing these tests) -----------------------------------------

def test_input_section_not_a_list_names_the_field(tmp_path):
    text = drop_tables(PAPER_TOML, "input0")
    with pytest.raises((TypeError, ValueError), match=r"input0"):
        load_text(tmp_path, "input0 = 5\n" + text)


def test_points_must_be_numbers_not_strings(tmp_path):
    text = PAPER_TOML.replace("points = [-0.75, -0.5]", 'points = ["-0.75", "-0.5"]', 1)
    with pytest.raises((TypeError, ValueError), match=r"input0\[0\].*points"):
        load_text(tmp_path, text)


def test_points_must_be_numbers_not_booleans():
    with pytest.raises(ValueError, match=r"^input1\[0\] \(X\): points must be numbers, not the value False"):
        v1mf("lt", (False, True), "X")


def test_points_not_a_sequence_names_the_field():
    with pytest.raises(ValueError, match=r"^input1\[0\] \(X\): points must be an array of numbers"):
        v1mf("rt", 5, "X")


@pytest.mark.parametrize("name", ["a", "b", "c"])
def test_coefficients_must_be_numbers_not_booleans(name):
    table = [[False, 0.0], [0.0, 0.0], [0.0, 0.0]]
    with pytest.raises(TypeError, match=rf"rules\.{name.upper()}"):
        small(**{name: table})


def test_spec_path_that_is_a_directory(tmp_path):
    with pytest.raises(ValueError, match=r"spec file"):
        load_spec(tmp_path)


def test_to_toml_round_trip_with_quotes_in_a_name(tmp_path):
    mfs = list(MFS3)
    mfs[1] = V1MF('it\'s "zero" \\ here', "tri", (-0.5, 0.0, 0.5))
    spec = small(mfs0=tuple(mfs))
    assert load_text(tmp_path, spec.text) == spec


# -- the gap warning ----------------------------------------------------------------------------

def test_gap_warns():
    mfs = _mfs(("rt", (-1.0, -0.5)), ("lt", (0.5, 1.0)))
    with pytest.warns(SpecWarning, match=r"gaps in \[-1, 1\).*outputs 0"):
        spec = small(mfs1=mfs)
    gaps = spec.coverage_gaps()
    assert (1, -0.5, 0.5) in gaps
    assert all(i == 1 and -0.5 <= lo <= hi <= 0.5 for i, lo, hi in gaps)


def test_gap_at_a_single_point_warns():
    # the triangles' feet meet at 0, where every MF of x0 is 0
    mfs = _mfs(("rt", (-1.0, -0.5)), ("tri", (-1.0, -0.5, 0.0)), ("tri", (0.0, 0.5, 1.0)),
               ("lt", (0.5, 1.0)))
    table = [[0.0, 0.0]] * 4
    with pytest.warns(SpecWarning):
        spec = small(mfs0=mfs, a=table, b=table, c=table)
    assert spec.coverage_gaps() == [(0, 0.0, 0.0)]


def test_gap_below_minus_one_is_not_a_gap():
    mfs = _mfs(("rt", (-0.75, 1.0)), ("lt", (-0.75, 1.0)))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        small(mfs1=mfs)


def test_no_warning_for_the_paper_and_the_example_specs():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert paper_v1().coverage_gaps() == []
        load_spec(SPECS / "paper.toml")
        load_spec(SPECS / "example_5x3.toml")
    for seed in range(10):           # random grid systems cover [-1, 1] too
        assert as_v1(random_grid_system(seed)).coverage_gaps() == []


# -- the paper's controller (docs/spec.md §3, written out by hand) ----------------------------------------

PAPER_MFS = [
    ("LN", "rt", (-0.75, -0.5)),
    ("MN", "tri", (-0.75, -0.5, -0.25)),
    ("SN", "tri", (-0.5, -0.25, 0.0)),
    ("ZZ", "tri", (-0.25, 0.0, 0.25)),
    ("SP", "tri", (0.0, 0.25, 0.5)),
    ("MP", "tri", (0.25, 0.5, 0.75)),
    ("LP", "lt", (0.5, 0.75)),
]
PAPER_C = [
    [-0.75, -0.625, -0.5, -0.375, -0.25, -0.125, 0.0],
    [-0.625, -0.5, -0.375, -0.25, -0.125, 0.0, 0.125],
    [-0.5, -0.375, -0.25, -0.125, 0.0, 0.125, 0.25],
    [-0.375, -0.25, -0.125, 0.0, 0.125, 0.25, 0.375],
    [-0.25, -0.125, 0.0, 0.125, 0.25, 0.375, 0.5],
    [-0.125, 0.0, 0.125, 0.25, 0.375, 0.5, 0.625],
    [0.0, 0.125, 0.25, 0.375, 0.5, 0.625, 0.75],
]


def test_paper_controller_is_spec_section_3():
    spec = paper_v1()
    assert (spec.n, spec.t, len(spec.mfs0), len(spec.mfs1), len(spec.system.rules)) == (8, 4, 7, 7, 49)
    assert (spec.kp, spec.ki, spec.ymax, spec.vmin, spec.vmax) == (2000.0, 0.1, 180.0, -0.2, 0.2)
    for mfs in (spec.mfs0, spec.mfs1):
        assert [(mf.name, mf.kind, mf.points) for mf in mfs] == PAPER_MFS
    assert spec.a == tuple((0.0625,) * 7 for _ in range(7))
    assert spec.b == spec.a
    assert spec.c == tuple(tuple(row) for row in PAPER_C)


@pytest.mark.parametrize("t", range(2, 13))
def test_paper_controller_is_exact_from_t_2(t):
    assert paper_v1(t=t).mfs0 == paper_v1().mfs0


def test_paper_controller_keyword_only_and_overrides():
    with pytest.raises(TypeError):
        paper_v1(8, 4)
    spec = paper_v1(n=16, t=10, kp=1000.0, ki=0.5, ymax=90.0, vmin=-0.35, vmax=0.35)
    assert (spec.n, spec.t, spec.kp, spec.ki, spec.ymax, spec.vmin, spec.vmax) == \
        (16, 10, 1000.0, 0.5, 90.0, -0.35, 0.35)
    with pytest.raises(ValueError, match=r"^t must be in"):
        paper_v1(t=1)


def test_spec_is_frozen():
    spec = paper_v1()
    with pytest.raises(AttributeError):
        spec.n = 10
    assert spec.replace(n=12) == paper_v1(n=12)
    assert spec.replace(t=2).t == 2


# -- TOML files and the round trip --------------------------------------------------------------

def test_paper_toml_is_the_paper_controller():
    assert load_spec(SPECS / "paper.toml") == paper_v1()
    assert load_spec(SPECS / "paper.toml", n=12, t=8) == paper_v1(n=12, t=8)


def test_example_toml():
    spec = load_spec(SPECS / "example_5x3.toml")
    assert (len(spec.mfs0), len(spec.mfs1), spec.n, spec.t) == (5, 3, 12, 4)
    assert [mf.kind for mf in spec.mfs0] == ["rt", "tri", "tri", "tri", "lt"]
    assert spec.c[2][1] == 0.0 and spec.a[2][0] == 0.3


@pytest.mark.parametrize("seed", range(30))
def test_toml_round_trip_random(tmp_path, seed):
    spec = as_v1(random_grid_system(seed))
    assert load_text(tmp_path, spec.text) == spec


def test_toml_round_trip_paper_and_awkward_values(tmp_path):
    spec = paper_v1(n=20, t=12, kp=65535.99, ki=1e-05, ymax=2.0 ** 20, vmin=-1e-300,
                            vmax=1023.0)
    table = [[5e-05, -0.0, 1e-17, -0.9999999999999999, 0.1, 1 / 3, -2 / 3]] * 7
    spec = spec.replace(a=table, c=table)
    assert load_text(tmp_path, spec.text) == spec
    assert load_text(tmp_path, paper_v1().text) == paper_v1()


def test_random_grid_system_reproducible_and_valid():
    assert random_grid_system(3) == random_grid_system(3)
    assert random_grid_system(3) != random_grid_system(4)
    system = random_grid_system(9, n=10, t=5)
    assert (system.n, system.t) == (10, 5)
    assert as_v1(system) is not None       # a valid v1 controller
