"""The binary32 units of golden.float32 against numpy's float32 (the oracle) and hand values."""

import numpy as np
import pytest

from golden.float32 import (NEG_INF, POS_INF, QNAN, bit_length, bits_to_float, decode, f2fp,
                            fdiv, fp2f)
from golden.formats import Q

RNG = np.random.default_rng(20261212)


def f32_bits(values):
    return np.asarray(values, dtype=np.float32).view(np.uint32)


def oracle_fp2f(v, frac_bits):
    """numpy: float64 is exact for |v| < 2^53, the cast to float32 rounds once (RNE)."""
    v = np.asarray(v, dtype=np.int64)
    assert np.all(np.abs(v) < 2**53)
    return (v.astype(np.float64) * 2.0 ** -frac_bits).astype(np.float32).view(np.uint32)


def oracle_div(a_bits, b_bits):
    with np.errstate(all="ignore"):
        return (np.asarray(a_bits, np.uint32).view(np.float32)
                / np.asarray(b_bits, np.uint32).view(np.float32))


def assert_same_float(got_bits, ref_f32):
    got = np.asarray(got_bits, dtype=np.uint32)
    ref = np.asarray(ref_f32, dtype=np.float32)
    nan = np.isnan(ref)
    assert np.array_equal(np.isnan(got.view(np.float32)), nan)
    bad = np.flatnonzero((got != ref.view(np.uint32)) & ~nan)
    assert bad.size == 0, [(hex(got[i]), hex(ref.view(np.uint32)[i])) for i in bad[:5]]


# -- helpers -------------------------------------------------------------------------------
def test_bit_length_matches_python():
    v = np.array([0, 1, 2, 3, 255, 256, 2**24 - 1, 2**24, 2**62, 2**63 - 1], dtype=np.int64)
    assert bit_length(v).tolist() == [int(x).bit_length() for x in v.tolist()]


def test_decode_hand_value():
    s, e, f = decode(np.array([0xC0490FDB], dtype=np.uint32))     # -pi
    assert (s[0], e[0], f[0]) == (1, 128, 0x490FDB)


# -- FP2F ----------------------------------------------------------------------------------
@pytest.mark.parametrize("frac_bits", [0, 8, 16, 24, 36, 48, 60])
def test_fp2f_random_vs_numpy(frac_bits):
    v = RNG.integers(-(2**52), 2**52, 20000) >> RNG.integers(0, 52, 20000)
    assert_same_float(fp2f(v, frac_bits), oracle_fp2f(v, frac_bits).view(np.float32))


def test_fp2f_exact_halves_round_to_even():
    # 2^24 + 1 is half way between 2^24 and 2^24 + 2: RNE keeps the even 2^24
    # 2^24 + 3 is half way between 2^24 + 2 and 2^24 + 4: RNE goes to 2^24 + 4
    v = np.array([2**24 + 1, 2**24 + 3, -(2**24 + 1), -(2**24 + 3), 2**25 + 2, 2**25 + 6])
    got = bits_to_float(fp2f(v, 0)).astype(np.float64)
    assert got.tolist() == [2**24, 2**24 + 4, -(2**24), -(2**24 + 4), 2**25, 2**25 + 8]
    # ties at every position: odd 24-bit significand, exactly half an ulp below
    m = (RNG.integers(2**23, 2**24, 5000) | 1).astype(np.int64)
    k = RNG.integers(1, 28, 5000)
    ties = (m << k) + (np.int64(1) << (k - 1))
    ties = np.where(RNG.integers(0, 2, 5000) == 1, -ties, ties)
    for fb in (0, 20, 48):
        assert_same_float(fp2f(ties, fb), oracle_fp2f(ties, fb).view(np.float32))


def test_fp2f_carry_into_exponent():
    # 2^25 - 1 rounds up to 2^25: the significand overflows into the exponent
    assert bits_to_float(fp2f([2**25 - 1], 0))[0] == np.float32(2.0**25)
    assert fp2f([2**25 - 1], 0)[0] == 0x4C000000


def test_fp2f_largest_numerators():
    # |v| close to 2^62: exact in float64 when the low bits are zero, plus hand ties
    w = RNG.integers(-(2**52), 2**52, 2000)
    v = w << 10
    assert_same_float(fp2f(v, 48), oracle_fp2f(w, 38).view(np.float32))
    top = np.array([2**62 - 1, -(2**62 - 1), 2**63 - 1])
    # all round to 2^62 / 2^63 (more than half an ulp above the next lower float)
    assert bits_to_float(fp2f(top, 0)).astype(np.float64).tolist() == [2.0**62, -(2.0**62),
                                                                        2.0**63]


def _exact_fp2f(v: int, frac_bits: int) -> np.float32:
    """Exact RNE to 24 bits of a Python integer (``round`` of a Fraction is half-even); the
    24-bit result times a power of two is exact in float64 and in float32."""
    from fractions import Fraction

    if v == 0:
        return np.float32(0.0)
    drop = max(0, abs(v).bit_length() - 24)
    q = round(Fraction(abs(v), 1 << drop))
    return np.float32((1 if v > 0 else -1) * float(q) * 2.0 ** (drop - frac_bits))


def test_fp2f_wide_integers():
    """An object array of Python integers up to 120 bits (the general model's wide numerators):
    the exact RNE, ties and sticky bits beyond int64 included."""
    import random

    rng = random.Random(7)
    vals = []
    for bits in (30, 62, 63, 64, 80, 100, 120):
        for _ in range(40):
            v = rng.getrandbits(bits) | (1 << (bits - 1))
            vals.append(v if rng.random() < 0.5 else -v)
        top = (1 << (bits - 1)) | (1 << (bits - 25))     # a tie: half an ulp, nothing below
        vals += [top, top | 1, top | (1 << (bits - 24)), -(top | 1)]
    vals += [0, 1, -1, (1 << 100) - 1]
    arr = np.array(vals, dtype=object)
    for frac in (0, 40, 100):
        want = np.array([_exact_fp2f(v, frac) for v in vals], dtype=np.float32)
        assert_same_float(fp2f(arr, frac), want)
    # values that fit in int64 give the same pattern through either path
    small = [v for v in vals if abs(v) < 2**62]
    assert fp2f(np.array(small, dtype=object), 30).tolist() == fp2f(np.array(small), 30).tolist()


def test_fp2f_zero_and_small():
    assert fp2f([0], 30).tolist() == [0]
    assert bits_to_float(fp2f([1], 48))[0] == np.float32(2.0**-48)
    assert bits_to_float(fp2f([-3], 2))[0] == np.float32(-0.75)


def test_fp2f_rejects_bad_parameters():
    with pytest.raises(ValueError, match="frac_bits"):
        fp2f([1], 101)
    with pytest.raises(TypeError, match="frac_bits"):
        fp2f([1], 2.0)
    with pytest.raises(TypeError, match="value"):
        fp2f([1.5], 2)
    with pytest.raises(ValueError, match="2\\^63"):
        fp2f(np.array([np.iinfo(np.int64).min]), 0)


# -- division ------------------------------------------------------------------------------
def test_fdiv_random_bit_patterns():
    a = RNG.integers(0, 2**32, 200000, dtype=np.uint32)
    b = RNG.integers(0, 2**32, 200000, dtype=np.uint32)
    assert_same_float(fdiv(a, b), oracle_div(a, b))


def _pattern(exp_lo, exp_hi, size):
    return ((RNG.integers(0, 2, size) << 31) | (RNG.integers(exp_lo, exp_hi, size) << 23)
            | RNG.integers(0, 2**23, size)).astype(np.uint32)


@pytest.mark.parametrize("ea, eb", [
    ((100, 160), (100, 160)),     # ordinary magnitudes
    ((0, 30), (120, 200)),        # subnormal and gradual-underflow results
    ((0, 2), (127, 129)),         # subnormal numerators
    ((200, 255), (0, 30)),        # overflow to infinity, tiny denominators
    ((120, 135), (0, 1)),         # subnormal denominators
])
def test_fdiv_ranges(ea, eb):
    a = _pattern(*ea, 50000)
    b = _pattern(*eb, 50000)
    assert_same_float(fdiv(a, b), oracle_div(a, b))


def test_fdiv_hand_values():
    a = f32_bits([1.0, 1.0, -1.0, 6.0, 1.0, 2.0**-149 * 3, 2.0**-149 * 5, 3.4028235e38])
    b = f32_bits([3.0, -3.0, 3.0, 3.0, 2.0**-149, 2.0, 2.0, 0.5])
    got = bits_to_float(fdiv(a, b))
    # 1/3 = 0x3EAAAAAB (round up); 3*2^-149 / 2 = 1.5 ulp of the subnormals -> tie -> 2 (even);
    # 5*2^-149 / 2 = 2.5 -> 2 (even); max/0.5 overflows
    assert f32_bits(got[:2]).tolist() == [0x3EAAAAAB, 0xBEAAAAAB]
    assert got[2] == np.float32(-1.0) / np.float32(3.0)
    assert got[3] == np.float32(2.0)
    assert np.isposinf(got[4])                  # 2^149 overflows binary32
    assert f32_bits(got[5:7]).tolist() == [2, 2]
    assert np.isposinf(got[7])


def test_fdiv_specials():
    pz, nz, one = 0x00000000, 0x80000000, 0x3F800000
    cases = [(pz, pz, QNAN), (one, pz, POS_INF), (one, nz, NEG_INF), (pz, one, pz),
             (nz, one, nz), (POS_INF, POS_INF, QNAN), (POS_INF, one, POS_INF),
             (one, POS_INF, pz), (one, NEG_INF, nz), (QNAN, one, QNAN), (one, 0x7F800001, QNAN)]
    a = np.array([c[0] for c in cases], dtype=np.uint32)
    b = np.array([c[1] for c in cases], dtype=np.uint32)
    got = fdiv(a, b)
    ref = oracle_div(a, b)
    assert_same_float(got, ref)
    assert got[0] == QNAN


def test_fdiv_rejects_floats():
    with pytest.raises(TypeError, match="a_bits"):
        fdiv(np.array([1.0], dtype=np.float32), [1])
    with pytest.raises(ValueError, match="b_bits"):
        fdiv([1], [2**32])


# -- F2FP ----------------------------------------------------------------------------------
def oracle_f2fp(bits, n):
    lo, hi = -(2**n), 2**n - 1
    with np.errstate(invalid="ignore"):       # signalling NaNs in the cast
        q = np.asarray(bits, dtype=np.uint32).view(np.float32).astype(np.float64)
        k = np.floor(np.clip(q * 2.0**n, lo - 1.0, hi + 1.0) + 0.5)
    return np.clip(np.where(np.isnan(q), 0.0, k), lo, hi).astype(np.int64)


@pytest.mark.parametrize("n", [4, 8, 12, 16, 20])
def test_f2fp_random_vs_numpy(n):
    bits = RNG.integers(0, 2**32, 50000, dtype=np.uint32)
    assert np.array_equal(f2fp(bits, n), oracle_f2fp(bits, n))
    near = _pattern(100, 128, 50000)           # |q| < 2: mostly in range
    assert np.array_equal(f2fp(near, n), oracle_f2fp(near, n))


def test_f2fp_exact_halves_round_up():
    n = 8
    lsb = 2.0**-n
    q = np.array([2.5 * lsb, -2.5 * lsb, 0.5 * lsb, -0.5 * lsb, 1.5 * lsb, -1.5 * lsb,
                  -255.5 * lsb, 254.5 * lsb], dtype=np.float32)
    # half up is towards +inf: -2.5 -> -2, -0.5 -> 0, -1.5 -> -1
    assert f2fp(f32_bits(q), n).tolist() == [3, -2, 1, 0, 2, -1, -255, 255]


def test_f2fp_saturation():
    n = 8
    q = np.array([1.0, 0.999, 1.0 - 2.0**-9, -1.0, -1.0 - 2.0**-9, -1.002, 3e38, -3e38,
                  np.inf, -np.inf, np.nan, 0.0, -0.0, 1e-40], dtype=np.float32)
    # 1 - 2^-9 = 255.5 LSB rounds to 256 and saturates to 255; -256.5 LSB rounds to -256
    assert f2fp(f32_bits(q), n).tolist() == [255, 255, 255, -256, -256, -256, 255, -256,
                                             255, -256, 0, 0, 0, 0]
    # another saturation format
    assert f2fp(f32_bits([5.0, -5.0]), 4, Q(3, 4, True)).tolist() == [63, -64]


def test_f2fp_rejects_bad_parameters():
    with pytest.raises(ValueError, match="n must be"):
        f2fp([0], 0)
    with pytest.raises(TypeError, match="fmt"):
        f2fp([0], 8, "s9.8")
