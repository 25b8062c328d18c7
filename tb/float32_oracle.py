"""numpy float32 reference values and test cases for the binary32 units (FP2F, FDiv, F2FP).

The expected values come from numpy's IEEE-754 float32 arithmetic (conversion with ties to
even, division with ties to even), not from ``golden.float32``, so the unit benches are an
independent check of both. Each ``*_cases`` function returns named groups of inputs.
"""

from __future__ import annotations

import numpy as np

__all__ = ["fp2f_expected", "fdiv_expected", "f2fp_expected", "fp2f_cases", "fdiv_cases",
           "f2fp_cases", "pack"]

_F32_MAX_EXACT = 1 << 53          # int64 -> float64 is exact below this


def pack(sign, exp_field, frac):
    """binary32 bit patterns from sign (0/1), biased exponent field and 23-bit fraction."""
    sign, exp_field, frac = (np.asarray(v, dtype=np.uint64) for v in (sign, exp_field, frac))
    return ((sign << np.uint64(31)) | (exp_field << np.uint64(23)) | frac).astype(np.uint32)


def fp2f_expected(values, frac_bits: int) -> np.ndarray:
    """``fl32(value * 2^-frac_bits)`` (RNE) as uint32 bit patterns, via float64 (exact here)."""
    v = np.asarray(values, dtype=np.int64)
    if np.any(np.abs(v) >= _F32_MAX_EXACT):
        raise ValueError("fp2f_expected needs |value| < 2^53 so that float64 holds it exactly")
    x = np.ldexp(v.astype(np.float64), -frac_bits)     # exact: a power-of-two scaling
    return x.astype(np.float32).view(np.uint32)         # one rounding, float64 -> float32 RNE


def fdiv_expected(a_bits, b_bits) -> np.ndarray:
    """IEEE binary32 quotient (numpy float32 division, RNE) as uint32 bit patterns."""
    a = np.asarray(a_bits, dtype=np.uint32).view(np.float32)
    b = np.asarray(b_bits, dtype=np.uint32).view(np.float32)
    with np.errstate(all="ignore"):
        return (a / b).astype(np.float32).view(np.uint32)


def f2fp_expected(bits, n: int) -> np.ndarray:
    """``sat(floor(f * 2^n + 1/2), -2^n, 2^n - 1)`` for binary32 ``f`` (no NaN), exactly."""
    f = np.asarray(bits, dtype=np.uint32).view(np.float32).astype(np.float64)
    if np.any(np.isnan(f)):
        raise ValueError("f2fp_expected is not defined for NaN")
    lo, hi = -(1 << n), (1 << n) - 1
    x = np.clip(np.ldexp(f, n), lo - 2.0, hi + 2.0)     # exact scaling; clip keeps ints small
    low = np.floor(x)
    k = low.astype(np.int64) + (x - low >= 0.5)         # x - low is exact
    return np.clip(k, lo, hi)


def fp2f_cases(width: int, frac_bits: int, rng, count: int) -> dict:
    """Inputs of FP2F for a ``width``-bit signed input: edges, exact halves, random."""
    lo, hi = -(1 << (width - 1)), (1 << (width - 1)) - 1
    edges = [0, 1, -1, 2, -2, 3, -3, lo, hi, lo + 1, hi - 1]
    for k in range(width - 1):
        edges += [1 << k, -(1 << k), (1 << k) - 1, -(1 << k) + 1, (1 << k) + 1, -(1 << k) - 1]
    # 25 significant bits ending in 1: exactly halfway between two binary32 numbers (ties to
    # even: m = 2^24 + 1 rounds down to 2^24, m = 2^24 + 3 rounds up to 2^24 + 4), at every
    # shift that fits, both signs; and one unit either side (just below / above the half)
    halves = []
    for k in range(max(0, width - 25)):
        for m in [(1 << 24) + 1, (1 << 24) + 3, (1 << 25) - 1] + \
                list(rng.integers(1 << 23, 1 << 24, 6) * 2 + 1):
            for v in (int(m) << k, -(int(m) << k)):
                halves.append(v)
                if k:
                    halves += [v - 1, v + 1]
    # random: uniform over the range, and with a random number of significant bits
    uniform = rng.integers(lo, hi, count, endpoint=True, dtype=np.int64)
    bits = rng.integers(1, width, count)
    mags = np.array([int(rng.integers(0, 1 << int(b), dtype=np.int64)) | (1 << (int(b) - 1))
                     for b in bits], dtype=np.int64)
    signs = np.where(rng.random(count) < 0.5, -1, 1)
    scaled = np.clip(signs * mags, lo, hi)
    clip = lambda vals: np.array([v for v in vals if lo <= v <= hi], dtype=np.int64)
    return {"edges": clip(dict.fromkeys(edges)), "halves": clip(halves),
            "random": np.concatenate([uniform, scaled])}


def _hard_midpoints(rng, count):
    """Significand pairs (A, B) whose quotient lies within 2^-48 of a rounding midpoint.

    For odd B, ``m = ±B^-1 mod 2^s`` makes ``m·B = ±1 + A·2^s``: A/B is then a midpoint
    m·2^-s (m odd, 25 significant bits) off by only 1/(B·2^s).
    """
    pairs = []
    while len(pairs) < count:
        b = int(rng.integers(1 << 23, 1 << 24)) | 1
        s = int(rng.choice([24, 25]))
        for sign in (1, -1):
            m = (sign * pow(b, -1, 1 << s)) % (1 << s)
            m += (1 << s) * int(rng.integers(0, 2))
            if not (1 << 24) <= m < (1 << 25) or m % 2 == 0:
                continue
            a, rem = divmod(m * b - sign, 1 << s)
            if rem == 0 and (1 << 23) <= a < (1 << 24):
                pairs.append((a, b))
    return pairs[:count]


def fdiv_cases(rng, count: int) -> dict:
    """Operands of FDiv in its domain (a normal or zero, b normal, normal quotient)."""
    def rand_bits(k, elo, ehi):
        return pack(rng.integers(0, 2, k), rng.integers(elo, ehi + 1, k),
                    rng.integers(0, 1 << 23, k))

    # random: exponents within 2^±55 of each other, far from overflow and underflow
    ra, rb = rand_bits(count, 72, 182), rand_bits(count, 72, 182)
    # the TS-FIM's range: |a| and b between 2^-48 and 2^60, b positive
    ta = rand_bits(count // 2, 127 - 48, 127 + 60)
    tb = pack(0, rng.integers(127 - 48, 127 + 61, count // 2), rng.integers(0, 1 << 23,
                                                                             count // 2))
    # exact quotients: A = k * B with small odd B, so q = k exactly (no rounding at all)
    ea, eb, ex = [], [], []
    for _ in range(200):
        b = int(rng.choice([1, 3, 5, 7, 9, 15, 255]))
        k = int(rng.integers(1, (1 << 24) // b))
        ea.append(float(k * b) * 2.0 ** int(rng.integers(-40, 40)))
        eb.append(float(b) * 2.0 ** int(rng.integers(-40, 40)))
    exact_a = np.array(ea, dtype=np.float32).view(np.uint32)
    exact_b = np.array(eb, dtype=np.float32).view(np.uint32)
    # quotients within 2^-48 of a midpoint: the sticky bit alone decides the rounding
    hard = _hard_midpoints(rng, 400)
    ha = np.array([a for a, _ in hard], dtype=np.uint64)
    hb = np.array([b for _, b in hard], dtype=np.uint64)
    ka = rng.integers(100, 150, len(hard))
    kb = rng.integers(100, 150, len(hard))
    hard_a = pack(rng.integers(0, 2, len(hard)), ka, ha - (1 << 23))
    hard_b = pack(rng.integers(0, 2, len(hard)), kb, hb - (1 << 23))
    # edges: zero dividends, equal operands, 1.0, the extreme significands, results that round
    # up into the next binade (q just below 2^k)
    one = 0x3F800000
    sig_max = (1 << 23) - 1
    edge_pairs = [(0, one), (0x80000000, one), (0, 0x40490FDB), (one, one), (0xBF800000, one),
                  (pack(0, 127, sig_max), one), (one, pack(0, 127, sig_max)),
                  (pack(0, 127, sig_max), pack(0, 127, sig_max - 1)),
                  (pack(0, 127, sig_max - 1), pack(0, 127, sig_max)),
                  (pack(0, 127, 1), one), (one, pack(0, 127, 1)),
                  (pack(0, 127 + 60, sig_max), pack(0, 127 - 48, 0)),
                  (pack(1, 127 - 48, 0), pack(0, 127 + 60, sig_max)),
                  (0x40400000, 0x40400000), (one, 0x40400000), (0x40000000, 0x40400000)]
    edge_a = np.array([int(a) for a, _ in edge_pairs], dtype=np.uint32)
    edge_b = np.array([int(b) for _, b in edge_pairs], dtype=np.uint32)
    return {"edges": (edge_a, edge_b), "exact": (exact_a, exact_b),
            "near_midpoint": (hard_a, hard_b),
            "random": (np.concatenate([ra, ta]), np.concatenate([rb, tb]))}


def f2fp_cases(n: int, rng, count: int) -> dict:
    """binary32 inputs of F2FP for N = ``n``: exact halves, saturation edges, random."""
    lsb = 2.0 ** -n
    # exact halves (k + 1/2) * 2^-n, both signs, including the ones at the saturation limits
    ks = np.concatenate([np.arange(-8, 8), [-(1 << n) - 1, -(1 << n), (1 << n) - 1, 1 << n],
                         rng.integers(-(1 << n), 1 << n, 200)])
    halves = ((ks + 0.5) * lsb).astype(np.float32)
    # one float32 ulp either side of each half
    below = np.nextafter(halves, np.float32(-np.inf), dtype=np.float32)
    above = np.nextafter(halves, np.float32(np.inf), dtype=np.float32)
    sat = np.array([1.0, -1.0, 1.0 - lsb, -1.0 + lsb, 1.0 - lsb / 2, -1.0 - lsb / 2,
                    -1.0 - lsb, 2.0, -2.0, 1e30, -1e30, np.inf, -np.inf, 0.0, -0.0,
                    lsb, -lsb, lsb / 2, -lsb / 2, lsb / 4, -lsb / 4], dtype=np.float32)
    specials = np.array([0x00000001, 0x80000001, 0x007FFFFF, 0x807FFFFF, 0x00800000,
                         0x80800000, 0x7F7FFFFF, 0xFF7FFFFF], dtype=np.uint32)
    # random bit patterns over every exponent (no NaN), and random values in (-1.5, 1.5)
    bits = rng.integers(0, 1 << 32, 2 * count, dtype=np.uint64).astype(np.uint32)
    bits = bits[~np.isnan(bits.view(np.float32))][:count]
    values = rng.uniform(-1.5, 1.5, count).astype(np.float32)
    return {"halves": np.concatenate([halves, below, above]).view(np.uint32),
            "saturation_and_specials": np.concatenate([sat.view(np.uint32), specials]),
            "random": np.concatenate([bits, values.view(np.uint32)])}
