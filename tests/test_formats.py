"""The fixed-point format type Q and bits_for_range."""

import pytest

from golden.formats import Q, bits_for_range


@pytest.mark.parametrize("fmt, width, lo, hi, name", [
    (Q(1, 8, True), 9, -256, 255, "[s9.8]"),              # [sV.N] at N = 8
    (Q(1, 8, False), 9, 0, 511, "[u9.8]"),                # mu at N = 8: 1.0 = 256 fits
    (Q(5, 4, True), 9, -256, 255, "[s9.4]"),              # [sW.T] at T = 4
    (Q(-2, 6, True), 4, -8, 7, "[s4.6]"),                 # all values inside (-1/8, 1/8)
    (Q(12, -3, False), 9, 0, 511, "[u9.-3]"),
    (Q(1, 0, True), 1, -1, 0, "[s1.0]"),
])
def test_basic_properties(fmt, width, lo, hi, name):
    assert fmt.width == width
    assert (fmt.min_int, fmt.max_int) == (lo, hi)
    assert fmt.lsb == 2.0 ** -fmt.frac_bits
    assert fmt.min_value == lo * fmt.lsb and fmt.max_value == hi * fmt.lsb
    assert fmt.paper_name == name and str(fmt) == name
    assert fmt.holds(lo) and fmt.holds(hi)
    assert not fmt.holds(lo - 1) and not fmt.holds(hi + 1)
    assert fmt.to_dict() == {"width": width, "frac_bits": fmt.frac_bits, "signed": fmt.signed,
                             "format": name}


def test_values_of_sv_n():
    x = Q(1, 12)
    assert x.signed and x.min_value == -1.0 and x.max_value == 1.0 - 2.0 ** -12


def brute_width(lo, hi, signed):
    w = 1
    while True:
        wmin, wmax = (-(1 << (w - 1)), (1 << (w - 1)) - 1) if signed else (0, (1 << w) - 1)
        if wmin <= lo and hi <= wmax:
            return w
        w += 1


@pytest.mark.parametrize("signed", [True, False])
def test_bits_for_range_brute_force(signed):
    values = range(-70 if signed else 0, 70)
    for lo in values:
        for hi in values:
            if lo <= hi:
                assert bits_for_range(lo, hi, signed=signed) == brute_width(lo, hi, signed)


def test_bits_for_range_doc_examples_and_large_values():
    assert bits_for_range(-4, 3, signed=True) == 3
    assert bits_for_range(-4, 4, signed=True) == 4
    assert bits_for_range(0, 16, signed=False) == 5
    assert bits_for_range(0, 0, signed=False) == 1
    assert bits_for_range(-(1 << 60), (1 << 60) - 1, signed=True) == 61
    assert bits_for_range(0, 1 << 70, signed=False) == 71


def test_bits_for_range_errors():
    with pytest.raises(ValueError, match="empty range"):
        bits_for_range(3, 2, signed=True)
    with pytest.raises(ValueError, match="unsigned"):
        bits_for_range(-1, 2, signed=False)
    with pytest.raises(TypeError):
        bits_for_range(0.5, 2, signed=True)


@pytest.mark.parametrize("lo, hi, frac, signed, expect", [
    (-256, 255, 8, None, Q(1, 8, True)),
    (0, 256, 8, None, Q(1, 8, False)),
    (0, 256, 8, True, Q(2, 8, True)),
    (-1, 0, 20, None, Q(-19, 20, True)),
    (0, 1, 3, False, Q(-2, 3, False)),
])
def test_for_range(lo, hi, frac, signed, expect):
    fmt = Q.for_range(lo, hi, frac, signed=signed)
    assert fmt == expect
    assert fmt.holds(lo) and fmt.holds(hi)
    narrower = Q(fmt.int_bits - 1, frac, fmt.signed) if fmt.width > 1 else None
    if narrower is not None:
        assert not (narrower.holds(lo) and narrower.holds(hi))


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(int_bits=1.0, frac_bits=8), TypeError, r"Q\.int_bits must be an int"),
    (dict(int_bits=1, frac_bits="8"), TypeError, r"Q\.frac_bits must be an int"),
    (dict(int_bits=True, frac_bits=8), TypeError, r"Q\.int_bits must be an int"),
    (dict(int_bits=1, frac_bits=8, signed=1), TypeError, r"Q\.signed must be a bool"),
    (dict(int_bits=-8, frac_bits=8), ValueError, r"width must be at least 1"),
    (dict(int_bits=-9, frac_bits=8), ValueError, r"width must be at least 1"),
])
def test_validation(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        Q(**kwargs)


def test_frozen_and_hashable():
    fmt = Q(1, 8)
    with pytest.raises(AttributeError):
        fmt.frac_bits = 4
    assert {Q(1, 8), Q(1, 8, True)} == {fmt}
    assert Q(1, 8) != Q(1, 8, False)


def test_shape_is_the_amaranth_shape():
    from amaranth.hdl import signed, unsigned

    assert Q(1, 8, True).shape() == signed(9)
    assert Q(1, 12, False).shape() == unsigned(13)
    assert Q(-2, 6, True).shape() == signed(4)


def test_golden_runs_without_amaranth():
    # Q.shape imports amaranth lazily: the golden model itself never loads it
    import subprocess
    import sys

    code = ("import sys, golden, golden.general.model, golden.fuzzypi, golden.mse, golden.plan\n"
            "from golden import paper_controller\n"
            "from golden.general.convert import controller_plan\n"
            "p = controller_plan(paper_controller(n=8, t=4))\n"
            "golden.general.model.evaluate_pair(p, [3], [-7], divider='binary32')\n"
            "assert not [m for m in sys.modules if m.startswith('amaranth')], 'amaranth'\n")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=120)
