# amaranth: UnusedElaboratable=no
"""Simulation tests of the binary32 units in :mod:`hdl_gen.float32` against numpy's float32.

The oracles are numpy's IEEE-754 arithmetic (float32 conversion and division, both RNE) and
float64 ``floor(f * 2**N + 1/2)`` for F2FP (exact for the formats tested: ``f`` has 24 significant
bits, the scaling is a power of two and the ``+ 1/2`` is exact or cannot cross an integer).
"""

from fractions import Fraction

import numpy as np
import pytest
from amaranth.sim import Simulator

from hdl_gen.float32 import F2FP, FDiv, FP2F

__all__ = []


# --- simulation helpers -------------------------------------------------------------------------

def _simulate(dut, inputs, output):
    """Drive ``inputs`` (port name -> sequence of ints) one set per clock, collect ``output``.

    A combinational unit (``latency == 0``) is evaluated after each set; a pipelined one gets a
    new input on every clock and its output is read ``dut.latency`` clocks later.
    """
    names = list(inputs)
    count = len(inputs[names[0]])
    latency = dut.latency
    result = []

    async def testbench(ctx):
        for i in range(count + latency):
            if i < count:
                for name in names:
                    ctx.set(getattr(dut, name), int(inputs[name][i]))
            if i >= latency:
                result.append(ctx.get(getattr(dut, output)))
            if latency:
                await ctx.tick()

    sim = Simulator(dut)
    if latency:
        sim.add_clock(1e-6)
    sim.add_testbench(testbench)
    sim.run()
    return result


def _bits(x):
    """binary32 bit patterns (uint32 array) of a float array."""
    return np.asarray(x, dtype=np.float32).view(np.uint32)


def _mismatches(got, want, inputs):
    got = np.asarray(got, dtype=object)
    want = np.asarray(want, dtype=object)
    bad = np.nonzero(got != want)[0]
    return [(tuple(hex(int(v[i])) if v.dtype != object else v[i] for v in inputs),
             hex(int(got[i])), hex(int(want[i]))) for i in bad[:8]]


# --- FP2F ---------------------------------------------------------------------------------------

def _fp2f_oracle(values, frac_bits):
    # exact in float64 for width <= 53, then one RNE rounding to float32
    v = np.array([float(x) for x in values], dtype=np.float64) * 2.0 ** -frac_bits
    return _bits(v.astype(np.float32))


def _fp2f_cases(width, rng, count):
    lo, hi = -(1 << (width - 1)), (1 << (width - 1)) - 1
    cases = {0, 1, -1, lo, hi, lo + 1, hi - 1}
    for k in range(width - 1):
        cases |= {1 << k, -(1 << k), (1 << (k + 1)) - 1, -((1 << (k + 1)) - 1)}
    # exactly-half ties at 24 significant bits (both directions of RNE) and their neighbours
    for base in ((1 << 24) + 1, (1 << 24) + 3, (1 << 25) + 2, (1 << 25) + 6, (1 << 25) + 1,
                 (1 << 25) + 3, (1 << 26) + 4, (1 << 26) + 12, (1 << 25) - 1, (1 << 24) - 1,
                 (1 << 26) - 2, (1 << 26) - 1):
        for s in range(0, width):
            for v in (base << s, (base << s) + 1, (base << s) - 1):
                for x in (v, -v):
                    if lo <= x <= hi:
                        cases.add(x)
    # random: uniform, and random bit length (every leading-zero count)
    uniform = [int(x) for x in rng.integers(lo, hi, size=count // 2, endpoint=True)]
    lengths = rng.integers(1, width, size=count - count // 2)
    logu = [int(rng.integers(0, 1 << int(n))) | (1 << (int(n) - 1)) for n in lengths]
    logu = [x if rng.integers(2) else -x for x in logu]
    return sorted(cases) + uniform + [x for x in logu if lo <= x <= hi]


@pytest.mark.parametrize("width, frac_bits", [(42, 36), (23, 16), (26, 20), (2, 0), (53, 60)])
def test_fp2f_matches_numpy(width, frac_bits):
    rng = np.random.default_rng(1000 * width + frac_bits)
    dut = FP2F(width=width, frac_bits=frac_bits)
    assert dut.latency == 0
    assert (len(dut.value), dut.value.shape().signed) == (width, True)
    values = _fp2f_cases(width, rng, 1500 if width > 2 else 0)
    got = _simulate(dut, {"value": values}, "result")
    want = _fp2f_oracle(values, frac_bits)
    bad = _mismatches(got, want, [np.array(values, dtype=object)])
    assert not bad, bad


@pytest.mark.parametrize("width, frac_bits, cuts", [
    (42, 36, ("abs",)), (42, 36, ("l5", "l2", "g")), (26, 20, ("g",)),
    (53, 60, ("abs", "l4", "l0", "g")),
    (42, 36, ("abs", "z5", "z4", "z3", "l2", "z0", "l0", "g")),
    (26, 20, ("z7", "z4", "l4", "z1")), (53, 60, tuple(FP2F.CUTS))])
def test_fp2f_with_cuts_matches_numpy(width, frac_bits, cuts):
    """A cut unit (the deep pipeline's FP2F): |value| in one adder, value = 0 beside it and
    applied to the packing adder's operands; the same results, ``len(cuts)`` edges later
    (``z<k>``: after a level's zero test, before its multiplexer; a level the width does not
    have is a register before the first)."""
    rng = np.random.default_rng(7 * width + len(cuts))
    dut = FP2F(width=width, frac_bits=frac_bits, cuts=cuts)
    assert dut.latency == len(cuts)
    values = _fp2f_cases(width, rng, 1500)
    got = _simulate(dut, {"value": values}, "result")
    want = _fp2f_oracle(values, frac_bits)
    bad = _mismatches(got, want, [np.array(values, dtype=object)])
    assert not bad, bad


def test_fp2f_ties_to_even_and_zero():
    # hand-checked values: 2**24 + 1 lies halfway between 2**24 and 2**24 + 2 (-> even 2**24)
    dut = FP2F(width=30, frac_bits=0)
    values = [0, (1 << 24) + 1, (1 << 24) + 3, -((1 << 24) + 1), (1 << 25) + 6, (1 << 29) - 1]
    want = [0x00000000, 0x4B800000, 0x4B800002, 0xCB800000, 0x4C000002, 0x4E000000]
    assert _simulate(dut, {"value": values}, "result") == want


def test_fp2f_rejects_bad_parameters():
    with pytest.raises(ValueError, match="frac_bits"):
        FP2F(width=42, frac_bits=127)
    with pytest.raises(ValueError, match="frac_bits"):
        FP2F(width=200, frac_bits=0)
    with pytest.raises(ValueError, match="width"):
        FP2F(width=1, frac_bits=0)
    with pytest.raises(TypeError, match="width"):
        FP2F(width=4.0, frac_bits=0)
    with pytest.raises(TypeError, match="frac_bits"):
        FP2F(width=4, frac_bits="2")
    with pytest.raises(TypeError):
        FP2F(42, 36)
    dut = FP2F(width=42, frac_bits=36)
    assert (dut.width, dut.frac_bits) == (42, 36)
    with pytest.raises(AttributeError):
        dut.width = 3


# --- FDiv ---------------------------------------------------------------------------------------

def _f32(sign, exp, frac):
    """binary32 bit patterns from fields (arrays)."""
    return ((np.asarray(sign, dtype=np.uint32) << 31) | (np.asarray(exp, dtype=np.uint32) << 23)
            | np.asarray(frac, dtype=np.uint32)).astype(np.uint32)


def _fdiv_oracle(a, b):
    with np.errstate(divide="ignore", invalid="ignore"):
        return _bits(a.view(np.float32) / b.view(np.float32))


def _random_pairs(rng, count, span):
    """Normal a (either sign) and positive normal b with exponents 127 +- span."""
    a = _f32(rng.integers(0, 2, count), rng.integers(127 - span, 127 + span + 1, count),
             rng.integers(0, 1 << 23, count))
    b = _f32(0, rng.integers(127 - span, 127 + span + 1, count), rng.integers(0, 1 << 23, count))
    return a, b


def _near_ties(rng, count):
    """Pairs whose exact quotient lies within a few 2**-24 ulp of a rounding midpoint.

    An exact midpoint is impossible (a 25-bit odd significand times a 24-bit one needs more than
    24 bits), so the cases are built from ``Ma * 2**s = K * Mb + r`` with K odd and a small
    remainder r of either sign: ``s = 24`` when Ma >= Mb (quotient in [1, 2)), ``s = 25`` when
    Ma < Mb; Ma is found from the inverse of 2**s modulo an odd Mb. r > 0 lies just above the
    midpoint (guard 1, sticky 1), r < 0 just below (guard 0).
    """
    mas, mbs = [], []
    while len(mas) < count:
        mb = int(rng.integers(1 << 23, 1 << 24)) | 1
        s = int(rng.choice([24, 25]))
        r = int(rng.choice([1, 2, 3, 5, -1, -2, -3, -7]))
        x = r * pow(1 << s, -1, mb) % mb
        for ma in (x, x + mb):
            if (1 << 23) <= ma < (1 << 24) and (ma >= mb) == (s == 24) \
                    and (ma * (1 << s) - r) // mb % 2 == 1:
                mas.append(ma - (1 << 23))
                mbs.append(mb - (1 << 23))
    a = _f32(rng.integers(0, 2, len(mas)), rng.integers(100, 155, len(mas)), mas)
    b = _f32(0, rng.integers(100, 155, len(mbs)), mbs)
    return a[:count], b[:count]


def _tie_distance(a, b):
    """Exact distance of a / b from the nearest rounding midpoint, in ulps (Fraction)."""
    q = abs(Fraction(float(a.view(np.float32))) / Fraction(float(b.view(np.float32))))
    while q >= 2:
        q /= 2
    while q < 1:
        q *= 2
    x = q * 2 ** 23
    return x - int(x) - Fraction(1, 2)


def _check_fdiv(dut, a, b):
    got = _simulate(dut, {"a": a, "b": b}, "q")
    want = _fdiv_oracle(a, b)
    bad = _mismatches(got, want, [a, b])
    assert not bad, bad


def test_fdiv_random_across_magnitudes():
    rng = np.random.default_rng(7)
    dut = FDiv()
    assert dut.latency == 0 and dut.cuts == ()
    parts = [_random_pairs(rng, 1200, 50), _random_pairs(rng, 600, 3)]
    a = np.concatenate([p[0] for p in parts])
    b = np.concatenate([p[1] for p in parts])
    _check_fdiv(dut, a, b)


#: Both forms of the divider: combinational (restoring) and with a cut after every step
#: (non-restoring, no sticky bit).
FDIV_FORMS = [(), tuple(range(FDiv.STEPS)) + (FDiv.NORM,)]


@pytest.mark.parametrize("cuts", FDIV_FORMS, ids=["restoring", "nonrestoring"])
def test_fdiv_edge_cases(cuts):
    rng = np.random.default_rng(8)
    fr = [0, 1, 0x7FFFFF, 0x400000, 0x3FFFFF, 0x7FFFFE]
    a, b = [], []
    # significand extremes (quotient just below 1, exactly 1, just above 0.5, ...)
    for fa in fr:
        for fb in fr:
            for ea, eb in ((127, 127), (140, 100), (90, 150), (127, 107), (127, 167)):
                for sa in (0, 1):
                    a.append(_f32(sa, ea, fa))
                    b.append(_f32(0, eb, fb))
    # a = +-0; b tiny (2**-20), large (2**40); a negative
    for x in (0x00000000, 0x80000000, 0x3F800000, 0xBF800000, 0xC2F6E979, 0x4B7FFFFF):
        for y in (0x35800000, 0x35FFFFFF, 0x53800000, 0x537FFFFF, 0x3F800000, 0x3F7FFFFF):
            a.append(np.uint32(x))
            b.append(np.uint32(y))
    # exact quotients (12-bit significands: a = q * b exact), sticky = guard = 0
    qs = rng.integers(1 << 11, 1 << 12, 300)
    bs = rng.integers(1 << 11, 1 << 12, 300)
    scale = 2.0 ** rng.integers(-20, 21, 300)
    aa = (qs * bs * scale).astype(np.float32)
    bb = (bs * 2.0 ** rng.integers(-20, 21, 300)).astype(np.float32)
    assert np.all(aa.astype(np.float64) == qs * bs * scale)
    a = np.concatenate([np.array(a, dtype=np.uint32), _bits(aa), _bits(-aa)])
    b = np.concatenate([np.array(b, dtype=np.uint32), _bits(bb), _bits(bb)])
    _check_fdiv(FDiv(cuts=cuts), a, b)


@pytest.mark.parametrize("cuts", FDIV_FORMS, ids=["restoring", "nonrestoring"])
def test_fdiv_near_ties(cuts):
    rng = np.random.default_rng(9)
    a, b = _near_ties(rng, 800)
    dist = [_tie_distance(x, y) for x, y in zip(a, b)]
    close = Fraction(1, 1 << 20)      # 2**-20 ulp
    above = sum(1 for d in dist if 0 < d < close)
    below = sum(1 for d in dist if -close < d < 0)
    # the set really exercises the sticky bit on both sides of the midpoint
    assert above > 200 and below > 200, (above, below)
    assert all(d != 0 for d in dist)
    _check_fdiv(FDiv(cuts=cuts), a, b)


@pytest.mark.parametrize("cuts", FDIV_FORMS, ids=["restoring", "nonrestoring"])
def test_fdiv_zero_divisor_gives_zero(cuts):
    # documented: an exponent field of 0 in b (b = 0) gives a zero with sign(a) XOR sign(b)
    a = np.array([0x3F800000, 0xC0400000, 0x00000000], dtype=np.uint32)
    b = np.array([0x00000000, 0x00000000, 0x00000000], dtype=np.uint32)
    assert _simulate(FDiv(cuts=cuts), {"a": a, "b": b}, "q") == [0x00000000, 0x80000000,
                                                                 0x00000000]


@pytest.mark.parametrize("cuts", FDIV_FORMS, ids=["restoring", "nonrestoring"])
def test_fdiv_negative_divisor_sign(cuts):
    rng = np.random.default_rng(10)
    a, b = _random_pairs(rng, 100, 20)
    _check_fdiv(FDiv(cuts=cuts), a, b | np.uint32(1 << 31))


@pytest.mark.parametrize("cuts", [(12,), (0, 8, 17, 25), (25, FDiv.NORM), (FDiv.NORM,)])
def test_fdiv_pipelined(cuts):
    rng = np.random.default_rng(11 + len(cuts))
    dut = FDiv(cuts=cuts)
    assert dut.latency == len(cuts) and dut.cuts == cuts
    a, b = _random_pairs(rng, 300, 40)
    ta, tb = _near_ties(rng, 100)
    a = np.concatenate([a, ta, np.array([0, 0x80000000], dtype=np.uint32)])
    b = np.concatenate([b, tb, np.array([0x3F800000, 0x40000000], dtype=np.uint32)])
    _check_fdiv(dut, a, b)


def test_fdiv_rejects_bad_cuts():
    with pytest.raises(ValueError, match="cuts"):
        FDiv(cuts=(27,))
    with pytest.raises(ValueError, match="cuts"):
        FDiv(cuts=(-1,))
    with pytest.raises(ValueError, match="cuts"):
        FDiv(cuts=(5, 5))
    with pytest.raises(ValueError, match="cuts"):
        FDiv(cuts=(9, 3))
    with pytest.raises(TypeError, match="cuts"):
        FDiv(cuts=3)
    with pytest.raises(TypeError, match="cuts"):
        FDiv(cuts=(1.5,))
    assert FDiv(cuts=[3, 4]).cuts == (3, 4)


# --- F2FP ---------------------------------------------------------------------------------------

def _f2fp_oracle(f, n):
    x = np.floor(f.view(np.float32).astype(np.float64) * 2.0 ** n + 0.5)
    return np.clip(x, -(2 ** n), 2 ** n - 1).astype(np.int64)


def _f2fp_cases(n, rng, count):
    kmax = 1 << min(n, 22)             # (k + 1/2) * 2**-n exact in binary32
    k = rng.integers(-kmax, kmax, 300).astype(np.float64)
    halves = ((k + 0.5) * 2.0 ** -n).astype(np.float32)
    assert np.all(halves.astype(np.float64) == (k + 0.5) * 2.0 ** -n)
    near = np.concatenate([np.nextafter(halves, np.float32(np.inf)),
                           np.nextafter(halves, np.float32(-np.inf))])
    ints = (k * 2.0 ** -n).astype(np.float32)
    one = 1 - 2.0 ** -(n + 1)          # rounds up to 2**n: saturates for f > 0, exact for f < 0
    special = np.array([0.0, 1.0, 2.0, 1.5, 1e30, np.finfo(np.float32).max, np.inf,
                        one, np.nextafter(np.float32(one), np.float32(0)),
                        np.nextafter(np.float32(1), np.float32(0)), 1 - 2.0 ** -n,
                        2.0 ** -(n + 1), 2.0 ** -(n + 2), 2.0 ** -(n + 1) * 1.5,
                        np.nextafter(np.float32(2.0 ** -(n + 1)), np.float32(0)),
                        np.nextafter(np.float32(2.0 ** -(n + 1)), np.float32(1)),
                        2.0 ** -n, 2.0 ** -126, 2.0 ** -100, 2.5 * 2.0 ** -n, 3.5 * 2.0 ** -n],
                       dtype=np.float32)
    special = np.concatenate([special, -special])
    uniform = rng.uniform(-1.2, 1.2, count // 2).astype(np.float32)
    mags = 2.0 ** rng.uniform(-n - 4, 1, count - count // 2)
    logu = (mags * rng.choice([-1.0, 1.0], mags.size)).astype(np.float32)
    return _bits(np.concatenate([special, halves, -halves, near, -near, ints, uniform, logu]))


@pytest.mark.parametrize("n,cuts", [(12, ()), (16, ()), (20, ()), (30, ()), (8, ("shift",)),
                                    (12, ("round",)), (16, ("shift", "round")),
                                    # the cuts inside the shifter: the distance, its levels
                                    (16, ("dist", "level0", "level3", "shift", "round")),
                                    (12, ("level1",)), (8, ("dist",))])
def test_f2fp_matches_floor_half_up(n, cuts):
    # with cuts the rounding and the sign are one adder (the deep pipeline's F2FP)
    rng = np.random.default_rng(n)
    dut = F2FP(n=n, cuts=cuts)
    assert dut.latency == len(cuts)
    assert (len(dut.value), dut.value.shape().signed) == (n + 1, True)
    f = _f2fp_cases(n, rng, 800)
    got = _simulate(dut, {"f": f}, "value")
    want = _f2fp_oracle(f, n)
    bad = _mismatches(got, want, [f])
    assert not bad, bad


def test_f2fp_documented_specials():
    # hand-checked: -2.5 * 2**-n -> -2, +2.5 * 2**-n -> 3, -0 -> 0, subnormal -> 0,
    # NaN and infinities saturate by sign (documented), -1 -> -2**n exactly
    n = 4
    f = _bits(np.array([-2.5 / 16, 2.5 / 16, -0.0, 1e-40, -1.0, -np.inf, 0.96875, -0.96875],
                       dtype=np.float32))
    f = np.concatenate([f, np.array([0x7FC00000, 0xFFC00000], dtype=np.uint32)])
    want = [-2, 3, 0, 0, -16, -16, 15, -15, 15, -16]
    assert _simulate(F2FP(n=n), {"f": f}, "value") == want
    assert _simulate(F2FP(n=n, cuts=("round",)), {"f": f}, "value") == want


def test_f2fp_rejects_bad_parameters():
    with pytest.raises(ValueError, match="n must"):
        F2FP(n=0)
    with pytest.raises(ValueError, match="n must"):
        F2FP(n=126)
    with pytest.raises(TypeError, match="n must"):
        F2FP(n=12.0)
    with pytest.raises(TypeError):
        F2FP(12)
    # N = 8: a 4-level shifter, cuts after its levels 0..2 (the last one is "shift")
    assert F2FP.cuts_of(8) == ("dist", "level0", "level1", "level2", "shift", "round")
    with pytest.raises(ValueError, match="cuts"):
        F2FP(n=8, cuts=("level3",))
    assert F2FP(n=12).n == 12
